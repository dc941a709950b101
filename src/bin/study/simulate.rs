//! `study simulate`: one manoeuvre with a given seat; writes signals, summary and a
//! seat-acceleration plot.

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;
use seatopt::simulation::manoeuvre::ManoeuvreSettings;
use seatopt::simulation::road::{Road, DEFAULT_DX};
use seatopt::study::commands::simulate::{self, SimulateOptions};

use crate::common::IntegrationArgs;

/// Arguments of `study simulate`.
#[derive(Args)]
pub struct SimulateArgs {
    /// Vehicle description (TOML); default: the built-in fire truck
    #[arg(long, value_name = "FILE")]
    vehicle: Option<PathBuf>,
    /// The road: smooth, sharp, or a CSV height profile (columns x,h in m)
    #[arg(long, default_value = "sharp", value_name = "smooth|sharp|PATH.csv")]
    bump: Road,
    /// Constant seat damping, N·s/m (default: the vehicle's reference, 1500)
    #[arg(long, value_name = "N")]
    seat_damping: Option<f64>,
    /// Constant seat stiffness, N/m (default: the vehicle's reference, 90000)
    #[arg(long, value_name = "N")]
    seat_stiffness: Option<f64>,
    #[command(flatten)]
    integration: IntegrationArgs,
    /// Simulated time, s
    #[arg(long, value_name = "S", default_value_t = 3.0)]
    duration: f64,
    /// Sample spacing of the built bump's road polyline, m (not used for a CSV profile)
    #[arg(long, value_name = "M", default_value_t = DEFAULT_DX)]
    dx: f64,
    /// Output folder for signals.csv, summary.json, seat_acceleration.svg
    #[arg(long, value_name = "DIR", default_value = "results/simulate")]
    out: PathBuf,
}

/// `study simulate`: simulates and prints the summary.
pub fn run(args: &SimulateArgs) -> Result<()> {
    let opts = SimulateOptions {
        vehicle: args.vehicle.clone(),
        bump: args.bump.clone(),
        seat_damping: args.seat_damping,
        seat_stiffness: args.seat_stiffness,
        manoeuvre: ManoeuvreSettings {
            duration: args.duration,
            dx: args.dx,
            ..args.integration.settings()
        },
        out: args.out.clone(),
    };
    let s = simulate::simulate(&opts)?;
    println!(
        "{} bump, c = {} N/m, d = {} N·s/m: peak {:.3} m/s², RMS {:.3} m/s², Ω_ref {:.3}; {} steps of {} s in {:.3} CPU s",
        s.bump, s.seat_stiffness, s.seat_damping, s.peak_seat_acc_mps2, s.rms_seat_acc_mps2, s.criteria.omega_ref, s.steps, s.step, s.cpu_seconds
    );
    println!(
        "wrote {}/signals.csv, summary.json, seat_acceleration.svg",
        args.out.display()
    );
    Ok(())
}
