//! `study simulate`: one run of the paper's manoeuvre with a constant seat, written as
//! signals.csv, summary.json and seat_acceleration.svg (DESIGN §6, §10).

use std::path::{Path, PathBuf};

use crate::study::error::{Result, StudyError};
use serde::{Deserialize, Serialize};

use crate::figures::{write_svg, Figure, Series, SeriesStyle};
use crate::objective::{Metrics, Scoring};
use crate::simulation::manoeuvre::{Manoeuvre, ManoeuvreSettings};
use crate::simulation::road::Road;
use crate::simulation::seat::SeatSchedule;
use crate::simulation::signals::col;
use crate::study::inputs::load_vehicle;
use crate::study::io::write_json_atomic;

/// Options of `study simulate`.
#[derive(Clone, Debug)]
pub struct SimulateOptions {
    /// Vehicle file (None: built-in truck).
    pub vehicle: Option<PathBuf>,
    /// The road.
    pub bump: Road,
    /// Seat damping, N·s/m (None: the vehicle's reference).
    pub seat_damping: Option<f64>,
    /// Seat stiffness, N/m (None: the vehicle's reference).
    pub seat_stiffness: Option<f64>,
    /// Manoeuvre settings (step, duration).
    pub manoeuvre: ManoeuvreSettings,
    /// Output folder.
    pub out: PathBuf,
}

/// What summary.json holds.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct SimulationSummary {
    /// Program version.
    pub version: String,
    /// Vehicle name.
    pub vehicle: String,
    /// Road.
    pub bump: String,
    /// Seat stiffness, N/m.
    pub seat_stiffness: f64,
    /// Seat damping, N·s/m.
    pub seat_damping: f64,
    /// Integration step, s.
    pub step: f64,
    /// Simulated time, s.
    pub simulated_time: f64,
    /// Steps taken.
    pub steps: usize,
    /// Peak |seat acceleration|, m/s².
    pub peak_seat_acc_mps2: f64,
    /// RMS seat acceleration, m/s².
    pub rms_seat_acc_mps2: f64,
    /// The criteria of the seat acceleration.
    pub criteria: Metrics,
    /// Equilibrium residual, N.
    pub equilibrium_residual_n: f64,
    /// CPU seconds of the simulation.
    pub cpu_seconds: f64,
}

/// Runs the simulation and writes its three files; returns the summary.
pub fn simulate(opts: &SimulateOptions) -> Result<SimulationSummary> {
    let model = load_vehicle(opts.vehicle.as_deref())?;
    let seat_spec = model.seat.as_ref().ok_or(StudyError::NoSeat)?;
    let c = opts.seat_stiffness.unwrap_or(seat_spec.reference_stiffness);
    let d = opts.seat_damping.unwrap_or(seat_spec.reference_damping);
    for (name, v) in [("--seat-stiffness", c), ("--seat-damping", d)] {
        if !(v.is_finite() && v >= 0.0) {
            let refused = format!("{name} = {v}: must be a finite value ≥ 0");
            return Err(StudyError::Input(refused));
        }
    }
    let manoeuvre = Manoeuvre::new(&model, &opts.bump, &opts.manoeuvre)?;
    let run = manoeuvre.simulate(&SeatSchedule::constant(c, d))?;
    std::fs::create_dir_all(&opts.out).map_err(StudyError::io("creating", &opts.out))?;
    let signals = opts.out.join("signals.csv");
    run.signals
        .write_csv(&signals)
        .map_err(StudyError::io("writing", &signals))?;
    let t = run.signals.column(col::TIME);
    let a = run.signals.column(col::SEAT_ACC);
    let duration = manoeuvre.grid.time(manoeuvre.grid.steps);
    let criteria = Scoring::paper(&manoeuvre.grid).metrics(&a);
    let summary = SimulationSummary {
        version: env!("CARGO_PKG_VERSION").into(),
        vehicle: model.name.clone(),
        bump: opts.bump.name(),
        seat_stiffness: c,
        seat_damping: d,
        step: manoeuvre.grid.step,
        simulated_time: duration,
        steps: manoeuvre.grid.steps,
        peak_seat_acc_mps2: criteria.peak_acc,
        rms_seat_acc_mps2: criteria.rms_acc,
        criteria,
        equilibrium_residual_n: manoeuvre.initial.residual,
        cpu_seconds: run.cpu_seconds,
    };
    write_json_atomic(&opts.out.join("summary.json"), &summary)?;
    let base = run.signals.column(col::CABIN_ACC);
    seat_figure(
        &opts.out.join("seat_acceleration.svg"),
        &summary,
        &t,
        &a,
        &base,
    )?;
    Ok(summary)
}

fn seat_figure(
    path: &Path,
    s: &SimulationSummary,
    t: &[f64],
    a: &[f64],
    base: &[f64],
) -> Result<()> {
    let zip = |v: &[f64]| t.iter().copied().zip(v.iter().copied()).collect::<Vec<_>>();
    let fig = Figure::new(
        format!(
            "Seat acceleration, {} bump (c = {:.0} N/m, d = {:.0} N·s/m)",
            s.bump, s.seat_stiffness, s.seat_damping
        ),
        "time t [s]",
        "vertical acceleration [m/s²]",
    )
    .with_series(Series::new(
        "cabin floor under the seat",
        zip(base),
        SeriesStyle::Line,
    ))
    .with_series(Series::new("seat (driver)", zip(a), SeriesStyle::Line));
    write_svg(&fig, path)?;
    Ok(())
}
