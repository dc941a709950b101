//! `study simulate`: one manoeuvre with a given seat; writes signals, summary and a
//! seat-acceleration plot.

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;
use seatopt::control::laws::NAMES;
use seatopt::simulation::manoeuvre::ManoeuvreSettings;
use seatopt::simulation::road::DEFAULT_DX;
use seatopt::study::commands::simulate::{self, LawGains, SimulateOptions, SimulatedRoad};

use crate::common::IntegrationArgs;

/// Arguments of `study simulate`.
#[derive(Args)]
pub struct SimulateArgs {
    /// Vehicle description (TOML); default: the built-in fire truck
    #[arg(long, value_name = "FILE")]
    vehicle: Option<PathBuf>,
    /// The road: smooth, sharp, a CSV height profile (columns x,h in m), or an ISO 8608 road
    /// of class A, B or C from a seed (e.g. iso8608:C:7; its length is --length)
    #[arg(
        long,
        default_value = "sharp",
        value_name = "smooth|sharp|PATH.csv|iso8608:CLASS:SEED"
    )]
    bump: SimulatedRoad,
    /// Length of an ISO 8608 road, m; the run lasts until the front wheels leave it (--duration
    /// is not used)
    #[arg(long, value_name = "M", default_value_t = 100.0)]
    length: f64,
    /// Set speed, km/h (default: the vehicle's, 10)
    #[arg(long, value_name = "KMH")]
    speed: Option<f64>,
    /// Constant seat damping, N·s/m (default: the vehicle's reference, 1500)
    #[arg(long, value_name = "N")]
    seat_damping: Option<f64>,
    /// Constant seat stiffness, N/m (default: the vehicle's reference, 90000)
    #[arg(long, value_name = "N")]
    seat_stiffness: Option<f64>,
    /// Seat schedule c(t), d(t) from a CSV file (columns time in s, damping in N·s/m, stiffness
    /// in N/m), linear between rows, held outside; with --controller, the schedule that
    /// time-schedule and distance-schedule follow
    #[arg(long, value_name = "FILE.csv")]
    schedule: Option<PathBuf>,
    /// A controller on the sampled interface (5 ms control period, 10 ms actuator lag); the
    /// constant seat is its passive seat
    #[arg(long, value_name = "NAME", value_parser = clap::builder::PossibleValuesParser::new(NAMES))]
    controller: Option<String>,
    /// Skyhook gain g_sky of the skyhook and hybrid controllers, N·s/m
    #[arg(long, value_name = "N", default_value_t = 0.0)]
    sky_gain: f64,
    /// Groundhook gain g_ground of the groundhook and hybrid controllers, N·s/m
    #[arg(long, value_name = "N", default_value_t = 0.0)]
    ground_gain: f64,
    /// Step of signals.csv and of the criteria in summary.json, s (default: every integration
    /// step); the integration step becomes the largest at or below --step that divides it
    #[arg(long, value_name = "S")]
    out_step: Option<f64>,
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
        road_length: args.length,
        speed_kmh: args.speed,
        seat_damping: args.seat_damping,
        seat_stiffness: args.seat_stiffness,
        schedule: args.schedule.clone(),
        controller: args.controller.clone(),
        gains: LawGains {
            sky: args.sky_gain,
            ground: args.ground_gain,
        },
        out_step: args.out_step,
        manoeuvre: ManoeuvreSettings {
            duration: args.duration,
            dx: args.dx,
            ..args.integration.settings()
        },
        out: args.out.clone(),
    };
    let s = simulate::simulate(&opts)?;
    let seat = match s.seat.as_str() {
        "constant" => format!("c = {} N/m, d = {} N·s/m", s.seat_stiffness, s.seat_damping),
        other => other.to_string(),
    };
    println!(
        "{} bump, {seat}: peak {:.3} m/s², RMS {:.3} m/s², Ω_ref {:.3}; {} steps of {} s in {:.3} CPU s",
        s.bump, s.peak_seat_acc_mps2, s.rms_seat_acc_mps2, s.criteria.omega_ref, s.steps, s.step, s.cpu_seconds
    );
    if let Some(t) = &s.controller_compute {
        println!(
            "controller compute per call: median {:.1} µs, p99 {:.1} µs, max {:.1} µs",
            t.median_us, t.p99_us, t.max_us
        );
    }
    println!(
        "wrote {}/signals.csv, summary.json, seat_acceleration.svg",
        args.out.display()
    );
    Ok(())
}
