//! `study evaluate`: every criterion (Ω1, Ω2, Ω_ref, a_w, VDV, peak) for a seat schedule.

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;
use seatopt::objective::variables::VariableSet;
use seatopt::objective::CriterionKind;
use seatopt::simulation::road::Road;
use seatopt::study::commands::evaluate::{self, EvaluateOptions};
use seatopt::study::inputs::parse_vector;

use crate::common::IntegrationArgs;
use crate::write_stdout;

/// Arguments of `study evaluate`.
#[derive(Args)]
pub struct EvaluateArgs {
    /// Vehicle description (TOML); default: the built-in fire truck
    #[arg(long, value_name = "FILE")]
    vehicle: Option<PathBuf>,
    /// The road: smooth, sharp, or a CSV height profile
    #[arg(long, default_value = "sharp", value_name = "smooth|sharp|PATH.csv")]
    bump: Road,
    /// The criterion reported as "value": omega1, omega2 or omega-ref
    #[arg(long, default_value = "omega2")]
    criterion: CriterionKind,
    /// Decision variables x belongs to: d1 (damping), d2 (stiffness), d3 (both)
    #[arg(long, default_value = "d3")]
    variables: VariableSet,
    /// The node values, comma-separated (default: the reference seat)
    #[arg(
        long,
        value_name = "V1,V2,…",
        allow_hyphen_values = true,
        conflicts_with = "x_file"
    )]
    x: Option<String>,
    /// Read x from an optimiser's result.json
    #[arg(long, value_name = "result.json")]
    x_file: Option<PathBuf>,
    #[command(flatten)]
    integration: IntegrationArgs,
    /// Print JSON
    #[arg(long)]
    json: bool,
}

/// `study evaluate`: evaluates and prints a table (or JSON).
pub fn run(args: &EvaluateArgs) -> Result<()> {
    let opts = EvaluateOptions {
        vehicle: args.vehicle.clone(),
        bump: args.bump.clone(),
        criterion: args.criterion,
        variables: args.variables,
        x: args
            .x
            .as_deref()
            .map(|t| parse_vector("--x", t))
            .transpose()?,
        x_file: args.x_file.clone(),
        manoeuvre: args.integration.settings(),
    };
    let r = evaluate::evaluate(&opts)?;
    if args.json {
        return write_stdout(&(serde_json::to_string_pretty(&r)? + "\n"));
    }
    let rows = [
        ("value", r.value, r.criterion.as_str()),
        ("omega1", r.metrics.omega1, "(m/s²)²"),
        ("omega2", r.metrics.omega2, "m/s² · s^-3/4"),
        ("omega_ref", r.metrics.omega_ref, ""),
        ("a_w", r.metrics.a_w, "m/s² (ISO 2631-1 W_k)"),
        ("vdv", r.metrics.vdv, "m/s^1.75"),
        ("s_ed", r.metrics.s_ed, "MPa (ISO 2631-5, one passage)"),
        (
            "seat_value",
            r.seat_value.unwrap_or(f64::NAN),
            "(ISO 10326-1 SEAT, 1 = no isolation)",
        ),
        ("peak_acc", r.metrics.peak_acc, "m/s²"),
        ("evaluations", r.evaluations, "simulations"),
        ("cpu_seconds", r.cpu_seconds, "s"),
    ];
    for (name, v, unit) in rows {
        println!("{name:<12} {v:>14.6} {unit}");
    }
    Ok(())
}
