//! `study model`: inspect a vehicle — its summary, its URDF export, or the mass matrix and
//! bias at a state.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use clap::{ArgGroup, Args, ValueEnum};
use seatopt::study::commands::model::{self as model_command, Formulation as Eom};
use seatopt::study::inputs::load_vehicle;

use crate::write_stdout;

/// Arguments of `study model`; exactly one of --summary, --urdf, --dynamics.
#[derive(Args)]
#[command(group(ArgGroup::new("output").required(true).args(["summary", "urdf", "dynamics"])))]
pub struct ModelArgs {
    /// Vehicle description (TOML); default: the built-in fire truck
    #[arg(long, value_name = "FILE")]
    vehicle: Option<PathBuf>,
    /// Print bodies, coordinates, total and sprung mass and centres of mass at q = 0
    #[arg(long)]
    summary: bool,
    /// With --summary: print JSON instead of text
    #[arg(long, requires = "summary")]
    json: bool,
    /// Write the tree as URDF to this file ('-': standard output)
    #[arg(long, value_name = "OUT.urdf")]
    urdf: Option<PathBuf>,
    /// Print {coordinates, mass_matrix, bias} as JSON at --q, --qd (A q̈ + bias = Q)
    #[arg(long, requires = "q")]
    dynamics: bool,
    /// Generalized coordinates, comma-separated, in q order
    #[arg(
        long,
        value_name = "V1,V2,…",
        allow_hyphen_values = true,
        requires = "dynamics"
    )]
    q: Option<String>,
    /// Generalized velocities, comma-separated (default: zeros)
    #[arg(
        long,
        value_name = "V1,V2,…",
        allow_hyphen_values = true,
        requires = "dynamics"
    )]
    qd: Option<String>,
    /// Which evaluation of A and the bias to use
    #[arg(long, value_enum, default_value_t = Formulation::Recursive, requires = "dynamics")]
    formulation: Formulation,
}

/// The two evaluations of the equations of motion (docs/design.md#1-multibody-formalism).
#[derive(Clone, Copy, ValueEnum)]
enum Formulation {
    /// The paper's trace formulation with homogeneous transformations (the reference)
    Trace,
    /// Composite-rigid-body + recursive Newton–Euler (the fast path)
    Recursive,
}

/// `study model`: one of the three outputs.
pub fn run(args: &ModelArgs) -> Result<()> {
    let model = load_vehicle(args.vehicle.as_deref())?;
    if args.summary {
        write_stdout(&model_command::summary(&model, args.json)?)
    } else if let Some(out) = &args.urdf {
        let text = model_command::urdf_text(&model);
        if out == Path::new("-") {
            return write_stdout(&text);
        }
        std::fs::write(out, text).with_context(|| format!("cannot write {}", out.display()))?;
        eprintln!(
            "wrote {} ({} joints, {} links)",
            out.display(),
            model.dof(),
            model.links.len() + 1
        );
        Ok(())
    } else {
        let q = args.q.as_deref().context("--dynamics needs --q")?;
        let formulation = match args.formulation {
            Formulation::Trace => Eom::Trace,
            Formulation::Recursive => Eom::Recursive,
        };
        let text = model_command::dynamics_json(&model, q, args.qd.as_deref(), formulation)?;
        write_stdout(&text)
    }
}
