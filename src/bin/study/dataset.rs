//! `study dataset` (docs/design.md#13-robustness-and-real-time-alternatives): a training set for a
//! real-time controller — bump shapes × speeds with optimised schedules.

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;
use seatopt::study::dataset::{run_dataset, DatasetOptions};
use seatopt::study::definition::Shard;

/// Arguments of `study dataset`.
#[derive(Args, Debug)]
pub struct DatasetArgs {
    /// Two samples with a tiny budget (tests)
    #[arg(long)]
    quick: bool,
    /// Output folder (samples/, dataset/shard-k-of-N.csv, dataset/schema.json)
    #[arg(long, value_name = "DIR", default_value = "results/dataset")]
    out: PathBuf,
    /// Only the k-th of N slices of the samples (job arrays)
    #[arg(long, value_name = "k/N")]
    shard: Option<Shard>,
    /// Simulation-equivalents per optimisation (default 60; quick 4)
    #[arg(long)]
    budget: Option<f64>,
}

/// `study dataset`: runs this shard of the sweep and prints where its CSV went.
pub fn run(args: &DatasetArgs) -> Result<()> {
    let o = run_dataset(&DatasetOptions {
        quick: args.quick,
        out: args.out.clone(),
        shard: args.shard,
        budget: args.budget,
    })?;
    println!("dataset: {} samples in {}", o.samples, o.file.display());
    Ok(())
}
