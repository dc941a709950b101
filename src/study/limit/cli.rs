//! The `study limit` command line (DESIGN §12–13): its arguments and what it prints; the
//! binary only dispatches here.

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;

use super::{run_limit, LimitSettings};

/// Arguments of `study limit`.
#[derive(Args, Debug)]
pub struct LimitArgs {
    /// Small, fast variant (tests): smooth bump, Ω1, 1.5 s, 30 nodes, the limit every 8 steps
    #[arg(long)]
    pub quick: bool,
    /// Results folder (cases/, limit.md, limit.csv, limit_<bump>.svg)
    #[arg(long, value_name = "DIR", default_value = "results/limit")]
    pub out: PathBuf,
}

impl LimitArgs {
    /// Runs the study and prints what it did.
    pub fn run(&self) -> Result<()> {
        let settings = if self.quick {
            LimitSettings::quick()
        } else {
            LimitSettings::full()
        };
        let o = run_limit(&settings, &self.out)?;
        println!(
            "limit: {} cases computed, {} reused; wall time {:.1} s",
            o.computed, o.reused, o.wall_seconds
        );
        for name in &o.written {
            println!("wrote {}", self.out.join(name).display());
        }
        Ok(())
    }
}
