//! `study robustness` (docs/design.md#13-robustness-and-real-time-alternatives): the optimised
//! seats across speeds, bumps, drivers and ISO 8608 roads.

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;
use seatopt::study::definition::Shard;
use seatopt::study::robustness::definition::RobustnessStudy;
use seatopt::study::robustness::{run_robustness, RobustnessOptions};

use crate::interrupt_flag;

/// Arguments of `study robustness`.
#[derive(Args, Debug)]
pub struct RobustnessArgs {
    /// Study definition (TOML); default: the built-in studies/robustness.toml
    #[arg(long, value_name = "FILE")]
    study: Option<PathBuf>,
    /// The study's quick section: few scenarios, small budgets (tests)
    #[arg(long)]
    quick: bool,
    /// Results folder (designs/, scenarios/, robustness.md/.csv/.json, figures/)
    #[arg(long, value_name = "DIR", default_value = "results/robustness")]
    out: PathBuf,
    /// Run only the k-th of N slices of the scenarios; rerun unsharded to write the tables
    #[arg(long, value_name = "k/N")]
    shard: Option<Shard>,
}

/// `study robustness`: runs the study and prints what it did.
pub fn run(args: &RobustnessArgs) -> Result<()> {
    let study = match &args.study {
        Some(p) => RobustnessStudy::from_file(p, args.quick)?,
        None => RobustnessStudy::default_study(args.quick)?,
    };
    let interrupt = interrupt_flag("no new scenario starts (finished ones are kept)")?;
    let opts = RobustnessOptions {
        study,
        out: args.out.clone(),
        shard: args.shard,
        interrupt,
    };
    let o = run_robustness(&opts)?;
    println!(
        "robustness: {} scenarios run now, {} reused, {} missing; wall time {:.1} s",
        o.finished, o.skipped, o.missing, o.wall_seconds
    );
    for name in &o.written {
        println!("wrote {}", args.out.join(name).display());
    }
    Ok(())
}
