//! `study limit` (docs/design.md#12-multi-fidelity-optimisation to
//! #13-robustness-and-real-time-alternatives): the semi-active limit beside the parametrised seats.

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;
use seatopt::objective::CriterionKind;
use seatopt::simulation::road::Bump;
use seatopt::study::limit::{run_limit, LimitSettings};

/// Arguments of `study limit`.
#[derive(Args, Debug)]
pub struct LimitArgs {
    /// Small, fast variant (tests): smooth bump, Ω1, 1.5 s, 30 nodes, the limit every 8 steps
    #[arg(long)]
    quick: bool,
    /// Results folder (cases/, limit.md, limit.csv, limit_<bump>.svg)
    #[arg(long, value_name = "DIR", default_value = "results/limit")]
    out: PathBuf,
    /// Only these bumps (comma-separated: smooth, sharp); default both (quick: smooth)
    #[arg(long, value_name = "LIST", value_delimiter = ',')]
    bumps: Option<Vec<Bump>>,
    /// Only these criteria (comma-separated: omega1, omega2, omega-ref); default omega1,omega2
    #[arg(long, value_name = "LIST", value_delimiter = ',')]
    criteria: Option<Vec<CriterionKind>>,
}

/// `study limit`: runs the study and prints what it did.
pub fn run(args: &LimitArgs) -> Result<()> {
    let mut settings = match args.quick {
        true => LimitSettings::quick(),
        false => LimitSettings::full(),
    };
    if let Some(b) = &args.bumps {
        settings.bumps = b.clone();
    }
    if let Some(c) = &args.criteria {
        settings.criteria = c.clone();
    }
    let o = run_limit(&settings, &args.out)?;
    println!(
        "limit: {} cases computed, {} reused; wall time {:.1} s",
        o.computed, o.reused, o.wall_seconds
    );
    for name in &o.written {
        println!("wrote {}", args.out.join(name).display());
    }
    Ok(())
}
