//! `study optimise`: optimise the seat damping/stiffness schedule with one method.

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;
use seatopt::objective::variables::VariableSet;
use seatopt::objective::CriterionKind;
use seatopt::optimise::{OptimiserKind, ProgressObserver, REGISTRY};
use seatopt::simulation::road::Road;
use seatopt::study::commands::optimise::{self, OptimiseOptions};

use crate::common::IntegrationArgs;

/// Arguments of `study optimise`.
#[derive(Args)]
pub struct OptimiseArgs {
    /// Vehicle description (TOML); default: the built-in fire truck
    #[arg(long, value_name = "FILE")]
    vehicle: Option<PathBuf>,
    /// The optimiser (every registered method)
    #[arg(long, default_value = "scp", value_parser = optimiser_parser())]
    optimiser: OptimiserKind,
    /// The minimised criterion: omega1, omega2 or omega-ref
    #[arg(long, default_value = "omega2")]
    criterion: CriterionKind,
    /// Decision variables: d1 (damping), d2 (stiffness), d3 (both)
    #[arg(long, default_value = "d3")]
    variables: VariableSet,
    /// The road: smooth, sharp, or a CSV height profile
    #[arg(long, default_value = "sharp", value_name = "smooth|sharp|PATH.csv")]
    bump: Road,
    /// Budget in simulation-equivalents (one full 3 s simulation = 1)
    #[arg(long, value_name = "N", default_value_t = 400.0)]
    budget: f64,
    #[command(flatten)]
    integration: IntegrationArgs,
    /// Output folder for result.json and history.csv
    #[arg(long, value_name = "DIR", default_value = "results/optimise")]
    out: PathBuf,
}

/// The registered optimisers as clap's possible values, each with its help line.
fn optimiser_parser() -> impl clap::builder::TypedValueParser<Value = OptimiserKind> {
    use clap::builder::{PossibleValue, PossibleValuesParser, TypedValueParser};
    PossibleValuesParser::new(
        REGISTRY
            .iter()
            .map(|r| PossibleValue::new(r.name).help(r.help)),
    )
    .map(|name| name.parse::<OptimiserKind>().expect("a registered name"))
}

/// `study optimise`: optimises with a progress bar and prints the result.
pub fn run(args: &OptimiseArgs) -> Result<()> {
    let opts = OptimiseOptions {
        vehicle: args.vehicle.clone(),
        bump: args.bump.clone(),
        criterion: args.criterion,
        variables: args.variables,
        optimiser: args.optimiser,
        budget: args.budget,
        manoeuvre: args.integration.settings(),
        out: args.out.clone(),
    };
    let mut bar = ProgressObserver::new();
    let r = optimise::optimise(&opts, &mut [&mut bar])?;
    println!(
        "{} on {} {} {}: Ω_ref {:.3} → {:.3} (Δ = {:.2} %), {} = {:.4}; {:.1} simulations, {:.2} CPU s; {}",
        r.optimiser, r.bump, r.criterion, r.variables, r.omega_ref_before, r.omega_ref_after, r.delta_percent,
        r.criterion, r.criterion_value, r.evaluations, r.cpu_seconds, r.termination
    );
    println!("wrote {}/result.json, history.csv", args.out.display());
    Ok(())
}
