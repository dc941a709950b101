//! `study control` (docs/control.md#the-control-study): every controller on the robustness
//! study's scenarios and on CSV roads, for each criterion, beside the admissible limit.

use std::path::PathBuf;

use anyhow::{bail, Result};
use clap::{Args, ValueEnum};
use seatopt::study::control::definition::{ControlStudy, LimitScope};
use seatopt::study::control::scenario::CsvRoad;
use seatopt::study::control::{run_control, ControlOptions};
use seatopt::study::definition::Shard;

use crate::interrupt_flag;

/// Arguments of `study control`.
#[derive(Args, Debug)]
pub struct ControlArgs {
    /// Study definition (TOML); default: the built-in studies/control.toml
    #[arg(long, value_name = "FILE")]
    study: Option<PathBuf>,
    /// The study's quick section: few scenarios and controllers, small budgets (tests)
    #[arg(long)]
    quick: bool,
    /// Results folder (designs/, runs/, limits/, control.md/.csv, figures/)
    #[arg(long, value_name = "DIR", default_value = "results/control")]
    out: PathBuf,
    /// Run only the k-th of N slices of the (scenario, criterion) pairs; rerun unsharded to
    /// write the tables
    #[arg(long, value_name = "k/N")]
    shard: Option<Shard>,
    /// A CSV road (x, h in world coordinates, as `study simulate` reads it) added to the
    /// scenarios; repeat for several
    #[arg(long, value_name = "FILE.csv")]
    road: Vec<PathBuf>,
    /// Speed on the --road roads, km/h (default: the study's design speed)
    #[arg(
        long,
        allow_negative_numbers = true,
        value_name = "KMH",
        requires = "road"
    )]
    speed: Option<f64>,
    /// Where to compute the admissible limit instead of the study file's `limits`
    #[arg(long, value_enum, value_name = "SCOPE")]
    limits: Option<LimitsArg>,
}

/// `--limits`: the command-line spelling of [`LimitScope`].
#[derive(Clone, Copy, Debug, ValueEnum)]
enum LimitsArg {
    /// Every bump and CSV-road scenario
    All,
    /// The design cases only (each bump at the design speed, nominal driver)
    DesignCases,
    /// No limits, no fractions
    None,
}

impl From<LimitsArg> for LimitScope {
    fn from(a: LimitsArg) -> Self {
        match a {
            LimitsArg::All => LimitScope::All,
            LimitsArg::DesignCases => LimitScope::DesignCases,
            LimitsArg::None => LimitScope::None,
        }
    }
}

/// `study control`: runs the study and prints what it did.
pub fn run(args: &ControlArgs) -> Result<()> {
    let mut study = match &args.study {
        Some(p) => ControlStudy::from_file(p, args.quick)?,
        None => ControlStudy::default_study(args.quick)?,
    };
    if let Some(scope) = args.limits {
        study.limits = scope.into();
    }
    let speed_kmh = args.speed.unwrap_or(study.base.design_speed_kmh);
    if !(speed_kmh.is_finite() && speed_kmh > 0.0 && speed_kmh <= 120.0) {
        bail!("--speed {speed_kmh}: a speed must be > 0 and ≤ 120 km/h");
    }
    let roads = args
        .road
        .iter()
        .map(|path| CsvRoad {
            path: path.clone(),
            speed_kmh,
        })
        .collect();
    let interrupt = interrupt_flag("no new scenario starts (finished ones are kept)")?;
    let opts = ControlOptions {
        study,
        roads,
        out: args.out.clone(),
        shard: args.shard,
        interrupt,
    };
    let o = run_control(&opts)?;
    println!(
        "control: {} scenario-criterion pairs run now, {} reused, {} missing; wall time {:.1} s",
        o.finished, o.reused, o.missing, o.wall_seconds
    );
    for name in &o.written {
        println!("wrote {}", args.out.join(name).display());
    }
    Ok(())
}
