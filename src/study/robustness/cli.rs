//! The `study robustness` command line (DESIGN §13): its arguments and what it prints; the
//! binary only dispatches here.

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use crate::study::error::{Result, StudyError};
use clap::Args;

use super::definition::RobustnessStudy;
use super::{run_robustness, RobustnessOptions};
use crate::study::definition::Shard;

/// Arguments of `study robustness`.
#[derive(Args, Debug)]
pub struct RobustnessArgs {
    /// Study definition (TOML); default: the built-in studies/robustness.toml
    #[arg(long, value_name = "FILE")]
    pub study: Option<PathBuf>,
    /// The study's quick section: few scenarios, small budgets (tests)
    #[arg(long)]
    pub quick: bool,
    /// Results folder (designs/, scenarios/, robustness.md/.csv/.json, figures/)
    #[arg(long, value_name = "DIR", default_value = "results/robustness")]
    pub out: PathBuf,
    /// Run only the k-th of N slices of the scenarios; rerun unsharded to write the tables
    #[arg(long, value_name = "k/N")]
    pub shard: Option<Shard>,
}

impl RobustnessArgs {
    /// Runs the study and prints what it did.
    pub fn run(&self) -> Result<()> {
        let study = match &self.study {
            Some(p) => RobustnessStudy::from_file(p, self.quick)?,
            None => RobustnessStudy::default_study(self.quick)?,
        };
        let interrupt = Arc::new(AtomicBool::new(false));
        let flag = interrupt.clone();
        ctrlc::set_handler(move || {
            eprintln!("interrupt: no new scenario starts (finished ones are kept)");
            flag.store(true, Ordering::SeqCst);
        })
        .map_err(StudyError::Interrupt)?;
        let opts = RobustnessOptions {
            study,
            out: self.out.clone(),
            shard: self.shard,
            interrupt,
        };
        let o = run_robustness(&opts)?;
        println!(
            "robustness: {} scenarios run now, {} reused, {} missing; wall time {:.1} s",
            o.finished, o.skipped, o.missing, o.wall_seconds
        );
        for name in &o.written {
            println!("wrote {}", self.out.join(name).display());
        }
        Ok(())
    }
}
