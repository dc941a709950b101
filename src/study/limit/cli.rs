//! The `study limit` command line (DESIGN §12–13): its arguments and what it prints; the
//! binary only dispatches here.

use std::path::PathBuf;

use crate::study::error::Result;
use clap::Args;

use super::{run_limit, LimitSettings};
use crate::objective::CriterionKind;
use crate::study::robustness::definition::Bump;

/// Arguments of `study limit`.
#[derive(Args, Debug)]
pub struct LimitArgs {
    /// Small, fast variant (tests): smooth bump, Ω1, 1.5 s, 30 nodes, the limit every 8 steps
    #[arg(long)]
    pub quick: bool,
    /// Results folder (cases/, limit.md, limit.csv, limit_<bump>.svg)
    #[arg(long, value_name = "DIR", default_value = "results/limit")]
    pub out: PathBuf,
    /// Only these bumps (comma-separated: smooth, sharp); default both (quick: smooth)
    #[arg(long, value_name = "LIST", value_delimiter = ',')]
    pub bumps: Option<Vec<Bump>>,
    /// Only these criteria (comma-separated: omega1, omega2, omega-ref); default omega1,omega2
    #[arg(long, value_name = "LIST", value_delimiter = ',')]
    pub criteria: Option<Vec<CriterionKind>>,
}

impl LimitArgs {
    /// Runs the study and prints what it did.
    pub fn run(&self) -> Result<()> {
        let mut settings = if self.quick {
            LimitSettings::quick()
        } else {
            LimitSettings::full()
        };
        if let Some(b) = &self.bumps {
            settings.bumps = b.clone();
        }
        if let Some(c) = &self.criteria {
            settings.criteria = c.clone();
        }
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
