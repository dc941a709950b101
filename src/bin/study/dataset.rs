//! `study dataset` (docs/design.md#13-robustness-and-real-time-alternatives, docs/policy.md): a
//! training set for a real-time controller — bump shapes × speeds with optimised open-loop
//! schedules (`--source open-loop`), or the preview MPC in closed loop on seeded training
//! roads, one example per control period (`--source mpc`, the learned policy's data).

use std::path::PathBuf;

use anyhow::Result;
use clap::{Args, ValueEnum};
use seatopt::study::dataset::{run_dataset, DatasetOptions};
use seatopt::study::definition::Shard;
use seatopt::study::policy::data::{run_policy_dataset, PolicyDataOptions};
use seatopt::study::policy::episodes::EpisodeCounts;

/// Where the examples come from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Source {
    /// Optimised open-loop schedules per bump shape and speed
    OpenLoop,
    /// The preview MPC in closed loop, every control period an example
    Mpc,
}

/// Arguments of `study dataset`.
#[derive(Args, Debug)]
pub struct DatasetArgs {
    /// What the examples are
    #[arg(long, value_enum, default_value = "open-loop")]
    source: Source,
    /// A small set (tests): open-loop two samples with a tiny budget; mpc 2 bumps + 1 road
    /// per criterion with the quick control study's designs
    #[arg(long)]
    quick: bool,
    /// Output folder (open-loop: samples/, dataset/shard-k-of-N.csv, dataset/schema.json;
    /// mpc: designs/, episodes/, dataset/policy-shard-k-of-N.csv, dataset/policy-schema.json)
    #[arg(long, value_name = "DIR", default_value = "results/dataset")]
    out: PathBuf,
    /// Only the k-th of N slices of the samples or episodes (job arrays)
    #[arg(long, value_name = "k/N")]
    shard: Option<Shard>,
    /// open-loop: simulation-equivalents per optimisation (default 60; quick 4)
    #[arg(long)]
    budget: Option<f64>,
    /// mpc: seed of the training roads
    #[arg(long, default_value_t = 2025)]
    seed: u64,
    /// mpc: bumps and potholes per criterion (default 60; quick 2)
    #[arg(long)]
    bumps: Option<usize>,
    /// mpc: ISO 8608 roads per criterion (default 15; quick 1)
    #[arg(long)]
    roads: Option<usize>,
    /// mpc: a policy file that drives while the MPC labels (dataset aggregation)
    #[arg(long, value_name = "POLICY.json")]
    driver: Option<PathBuf>,
}

/// `study dataset`: runs this shard and prints where its CSV went.
pub fn run(args: &DatasetArgs) -> Result<()> {
    if args.source == Source::Mpc {
        let defaults = seatopt::study::policy::data::default_counts(args.quick);
        let o = run_policy_dataset(&PolicyDataOptions {
            quick: args.quick,
            out: args.out.clone(),
            shard: args.shard,
            seed: args.seed,
            counts: Some(EpisodeCounts {
                bumps: args.bumps.unwrap_or(defaults.bumps),
                roads: args.roads.unwrap_or(defaults.roads),
            }),
            driver: args.driver.clone(),
        })?;
        println!(
            "dataset: {} episodes run, {} reused; {} examples in {} (SHA-256 {}); wall time {:.1} s",
            o.finished,
            o.reused,
            o.examples,
            o.file.display(),
            o.checksum,
            o.wall_seconds
        );
        return Ok(());
    }
    let o = run_dataset(&DatasetOptions {
        quick: args.quick,
        out: args.out.clone(),
        shard: args.shard,
        budget: args.budget,
    })?;
    println!("dataset: {} samples in {}", o.samples, o.file.display());
    Ok(())
}
