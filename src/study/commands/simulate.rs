//! `study simulate`: one run of the manoeuvre — on a built-in bump, a CSV road or an ISO 8608 road,
//! at any speed — with a constant seat, a schedule c(t), d(t) from a CSV file, or a named
//! controller on the sampled interface; written as signals.csv (on the output grid), summary.json
//! and seat_acceleration.svg (docs/design.md#6-initial-state-and-integration, #10-outputs).

use std::path::{Path, PathBuf};
use std::str::FromStr;

use crate::study::error::{Result, StudyError};
use serde::{Deserialize, Serialize};

use crate::control::laws::{self, LawDesign};
use crate::figures::{write_svg, Figure, Series, SeriesStyle};
use crate::model::Model;
use crate::objective::{Metrics, Scoring};
use crate::simulation::any_road::simulate_on_road;
use crate::simulation::controlled::{simulate_controlled_on_road, ComputeTimes, ControlSettings};
use crate::simulation::controller::SeatCommand;
use crate::simulation::integrator::TimeGrid;
use crate::simulation::manoeuvre::{front_contact_x, Manoeuvre, ManoeuvreSettings, Run};
use crate::simulation::random_road::{IsoRoadSettings, RoadClass, TwoTrackRoad};
use crate::simulation::road::{HeightProfile, Road};
use crate::simulation::seat::SeatSchedule;
use crate::simulation::signals::{col, Signals};
use crate::study::inputs::{load_vehicle, load_vehicle_at_speed, read_schedule_csv};
use crate::study::io::write_json_atomic;

/// The road of `study simulate`: a [`Road`] (bump or CSV profile) or a generated ISO 8608
/// two-track road, written `iso8608:CLASS:SEED` (e.g. `iso8608:C:7`).
#[derive(Clone, Debug, PartialEq)]
pub enum SimulatedRoad {
    /// A built-in bump or a CSV height profile.
    Road(Road),
    /// An ISO 8608 road of `class` from `seed` (its length is [`SimulateOptions::road_length`]).
    Iso8608 {
        /// Road class (A–H).
        class: RoadClass,
        /// Seed of the left track (the right one uses seed + 1).
        seed: u64,
    },
}

impl FromStr for SimulatedRoad {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        let Some(rest) = s.strip_prefix("iso8608:") else {
            return s.parse().map(Self::Road);
        };
        let (class, seed) = rest
            .split_once(':')
            .ok_or_else(|| format!("road '{s}': expected iso8608:CLASS:SEED, e.g. iso8608:C:7"))?;
        let seed = seed
            .parse()
            .map_err(|_| format!("road '{s}': seed '{seed}' is not a whole number ≥ 0"))?;
        Ok(Self::Iso8608 {
            class: class.parse()?,
            seed,
        })
    }
}

impl SimulatedRoad {
    /// Its name as written on the command line.
    pub fn name(&self) -> String {
        match self {
            Self::Road(r) => r.name(),
            Self::Iso8608 { class, seed } => format!("iso8608:{}:{seed}", class.name()),
        }
    }
}

/// Gains of the semi-active laws a named controller may need, N·s/m.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LawGains {
    /// Skyhook gain g_sky (skyhook, hybrid).
    pub sky: f64,
    /// Groundhook gain g_ground (groundhook, hybrid).
    pub ground: f64,
}

/// Options of `study simulate`.
#[derive(Clone, Debug)]
pub struct SimulateOptions {
    /// Vehicle file (None: built-in truck).
    pub vehicle: Option<PathBuf>,
    /// The road.
    pub bump: SimulatedRoad,
    /// Length of an ISO 8608 road's random part, m (the run lasts until the front wheels
    /// leave it; `manoeuvre.duration` is then not used).
    pub road_length: f64,
    /// Set speed, km/h (None: the vehicle file's).
    pub speed_kmh: Option<f64>,
    /// Seat damping, N·s/m (None: the vehicle's reference).
    pub seat_damping: Option<f64>,
    /// Seat stiffness, N/m (None: the vehicle's reference).
    pub seat_stiffness: Option<f64>,
    /// A schedule c(t), d(t) from a CSV file (columns time, damping, stiffness) instead of the
    /// constant seat; with `controller`, the schedule the schedule controllers follow.
    pub schedule: Option<PathBuf>,
    /// A controller by name ([`laws::NAMES`]) on the sampled interface, with the default
    /// [`ControlSettings`]; the constant seat is its passive seat.
    pub controller: Option<String>,
    /// Gains of the semi-active controllers.
    pub gains: LawGains,
    /// Step of the output grid of signals.csv and of the criteria, s (None: every step). The
    /// integration step becomes the largest step at or below the manoeuvre's that divides it.
    pub out_step: Option<f64>,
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
    /// Set speed, km/h.
    pub speed_kmh: f64,
    /// The seat: `constant`, `schedule <file>` or `controller <name>`.
    pub seat: String,
    /// Seat stiffness, N/m (the constant seat's, or the passive seat of a controller).
    pub seat_stiffness: f64,
    /// Seat damping, N·s/m (likewise).
    pub seat_damping: f64,
    /// Integration step, s.
    pub step: f64,
    /// Step of the output grid (signals.csv and the criteria), s.
    pub out_step: f64,
    /// Simulated time, s.
    pub simulated_time: f64,
    /// Steps taken.
    pub steps: usize,
    /// Peak |seat acceleration|, m/s².
    pub peak_seat_acc_mps2: f64,
    /// RMS seat acceleration, m/s².
    pub rms_seat_acc_mps2: f64,
    /// The criteria of the seat acceleration on the output grid.
    pub criteria: Metrics,
    /// Equilibrium residual, N.
    pub equilibrium_residual_n: f64,
    /// CPU seconds of the simulation.
    pub cpu_seconds: f64,
    /// The controller's compute time per call, µs (controlled runs only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub controller_compute: Option<ComputeTimes>,
}

/// What to run: the vehicle, the prepared manoeuvre and the road it is driven over.
struct Setup<'m> {
    manoeuvre: Manoeuvre<'m>,
    iso: Option<TwoTrackRoad>,
}

/// Runs the simulation and writes its three files; returns the summary.
pub fn simulate(opts: &SimulateOptions) -> Result<SimulationSummary> {
    let model = match opts.speed_kmh {
        Some(v) => load_vehicle_at_speed(opts.vehicle.as_deref(), v)?,
        None => load_vehicle(opts.vehicle.as_deref())?,
    };
    let seat_spec = model.seat.as_ref().ok_or(StudyError::NoSeat)?;
    let c = opts.seat_stiffness.unwrap_or(seat_spec.reference_stiffness);
    let d = opts.seat_damping.unwrap_or(seat_spec.reference_damping);
    for (name, v) in [("--seat-stiffness", c), ("--seat-damping", d)] {
        if !(v.is_finite() && v >= 0.0) {
            let refused = format!("--seat-stiffness = {v}: must be a finite value ≥ 0");
            return Err(StudyError::Input(refused.replace("--seat-stiffness", name)));
        }
    }
    let (settings, every) = output_grid(&opts.manoeuvre, opts.out_step)?;
    let setup = prepare(&model, opts, &settings)?;
    let schedule = opts
        .schedule
        .as_deref()
        .map(read_schedule_csv)
        .transpose()?;
    let (run, step, compute) = match &opts.controller {
        Some(name) => {
            let passive = SeatCommand {
                stiffness: c,
                damping: d,
            };
            let arrival = opts.manoeuvre.bump_distance / drive_speed(&model);
            let design = law_design(&model, arrival, passive, schedule, opts.gains);
            let mut controller = laws::by_name(name, &design).map_err(StudyError::Input)?;
            let control = ControlSettings::default();
            let road = road_of(&setup);
            let r =
                simulate_controlled_on_road(&setup.manoeuvre, road, &mut *controller, &control)?;
            let compute = Some(r.compute_times());
            (r.run, r.step, compute)
        }
        None => {
            let seat = schedule.unwrap_or_else(|| SeatSchedule::constant(c, d));
            let run = match &setup.iso {
                Some(road) => simulate_on_road(&setup.manoeuvre, road, &seat)?,
                None => setup.manoeuvre.simulate(&seat)?,
            };
            (run, setup.manoeuvre.grid.step, None)
        }
    };
    let every = match opts.out_step {
        Some(h) if opts.controller.is_some() => decimation(h, step)?,
        _ => every,
    };
    let signals = decimated(&run.signals, every);
    std::fs::create_dir_all(&opts.out).map_err(StudyError::io("creating", &opts.out))?;
    let path = opts.out.join("signals.csv");
    signals
        .write_csv(&path)
        .map_err(StudyError::io("writing", &path))?;
    let summary = summarise(
        opts,
        &model,
        &setup,
        (&run, &signals),
        (c, d),
        (step, every),
        compute,
    )?;
    write_json_atomic(&opts.out.join("summary.json"), &summary)?;
    seat_figure(
        &opts.out.join("seat_acceleration.svg"),
        &summary,
        &signals.column(col::TIME),
        &signals.column(col::SEAT_ACC),
        &signals.column(col::CABIN_ACC),
    )?;
    Ok(summary)
}

/// The manoeuvre settings whose step divides `out_step` (the largest at or below the given
/// step), and how many steps make one output step.
fn output_grid(
    settings: &ManoeuvreSettings,
    out_step: Option<f64>,
) -> Result<(ManoeuvreSettings, usize)> {
    let Some(h) = out_step else {
        return Ok((settings.clone(), 1));
    };
    if !(h.is_finite() && h > 0.0) {
        return Err(StudyError::Input(format!(
            "--out-step = {h}: must be a finite step > 0 s"
        )));
    }
    let every = ((h / settings.step) * (1.0 - 1e-9)).ceil().max(1.0) as usize;
    let step = h / every as f64;
    Ok((
        ManoeuvreSettings {
            step,
            ..settings.clone()
        },
        every,
    ))
}

/// How many rows of a run stepping at `step` make one output step `out_step` (an error if
/// `out_step` is not a whole multiple of it, as for a controlled run's own step).
fn decimation(out_step: f64, step: f64) -> Result<usize> {
    let ratio = out_step / step;
    let every = ratio.round().max(1.0);
    if (ratio - every).abs() > 1e-6 * ratio {
        return Err(StudyError::Input(format!(
            "--out-step = {out_step}: not a whole multiple of the controlled run's step {step} s"
        )));
    }
    Ok(every as usize)
}

/// Every `every`-th row of `signals`, the first included.
fn decimated(signals: &Signals, every: usize) -> Signals {
    let w = signals.names.len();
    Signals {
        names: signals.names.clone(),
        data: signals
            .data
            .chunks(w)
            .step_by(every)
            .flatten()
            .copied()
            .collect(),
    }
}

/// The manoeuvre on its road: a bump or CSV road as the manoeuvre places it, or a flat start
/// with the ISO 8608 road 2 m ahead of the front wheels, its length driven at the set speed.
fn prepare<'m>(
    model: &'m Model,
    opts: &SimulateOptions,
    settings: &ManoeuvreSettings,
) -> Result<Setup<'m>> {
    let SimulatedRoad::Iso8608 { class, seed } = opts.bump else {
        let SimulatedRoad::Road(road) = &opts.bump else {
            unreachable!("not an ISO road")
        };
        let manoeuvre = Manoeuvre::new(model, road, settings)?;
        return Ok(Setup {
            manoeuvre,
            iso: None,
        });
    };
    let length = opts.road_length;
    if !(length.is_finite() && length > 0.0) {
        return Err(StudyError::Input(format!(
            "--length = {length}: must be a finite length > 0 m"
        )));
    }
    let v = drive_speed(model);
    if v <= 0.0 {
        return Err(StudyError::Input(
            "an ISO 8608 road needs a vehicle with a drive speed > 0".into(),
        ));
    }
    let lead = 2.0; // m from the front tyres to the road's start
    let flat = HeightProfile::flat(-20.0, 20.0)?;
    let settings = ManoeuvreSettings {
        duration: (lead + length - 1.0) / v,
        ..settings.clone()
    };
    let manoeuvre = Manoeuvre::on_profile(model, &flat, &settings)?;
    let x0 = front_contact_x(model, &flat, &manoeuvre.initial)? + lead;
    let road = TwoTrackRoad::iso8608(&IsoRoadSettings::new(class, seed, x0, length))?;
    Ok(Setup {
        manoeuvre,
        iso: Some(road),
    })
}

/// The drive's set speed, m/s (0 without a drive).
fn drive_speed(model: &Model) -> f64 {
    model.drive.as_ref().map_or(0.0, |d| d.speed)
}

/// The road the run is driven over.
fn road_of<'s>(setup: &'s Setup<'_>) -> &'s dyn crate::simulation::road::RoadSurface {
    match &setup.iso {
        Some(road) => road,
        None => &setup.manoeuvre.road,
    }
}

/// What the named controllers are built from: the passive seat, the schedule, the design
/// case's arrival at the bump (bump distance / speed) and the gains.
fn law_design(
    model: &Model,
    design_arrival: f64,
    passive: SeatCommand,
    schedule: Option<SeatSchedule>,
    gains: LawGains,
) -> LawDesign {
    let control = ControlSettings::default();
    let speed = drive_speed(model);
    LawDesign {
        passive,
        schedule,
        design_arrival,
        design_speed: speed,
        skyhook: gains.sky,
        groundhook: gains.ground,
        hybrid: (gains.sky, gains.ground),
        damping_bounds: control.damping_bounds,
    }
}

/// summary.json of a run: the criteria scored on the output grid.
fn summarise(
    opts: &SimulateOptions,
    model: &Model,
    setup: &Setup<'_>,
    (run, signals): (&Run, &Signals),
    (c, d): (f64, f64),
    (step, every): (f64, usize),
    compute: Option<ComputeTimes>,
) -> Result<SimulationSummary> {
    let a = signals.column(col::SEAT_ACC);
    let out_step = step * every as f64;
    let grid = TimeGrid::new(out_step, out_step * (a.len().max(1) - 1) as f64)?;
    let criteria = Scoring::paper(&grid).metrics(&a);
    let seat = match (&opts.controller, &opts.schedule) {
        (Some(name), _) => format!("controller {name}"),
        (None, Some(file)) => format!("schedule {}", file.display()),
        (None, None) => "constant".into(),
    };
    Ok(SimulationSummary {
        version: env!("CARGO_PKG_VERSION").into(),
        vehicle: model.name.clone(),
        bump: opts.bump.name(),
        speed_kmh: drive_speed(model) * 3.6,
        seat,
        seat_stiffness: c,
        seat_damping: d,
        step,
        out_step,
        simulated_time: grid.time(grid.steps),
        steps: run.signals.rows().saturating_sub(1),
        peak_seat_acc_mps2: criteria.peak_acc,
        rms_seat_acc_mps2: criteria.rms_acc,
        criteria,
        equilibrium_residual_n: setup.manoeuvre.initial.residual,
        cpu_seconds: run.cpu_seconds,
        controller_compute: compute,
    })
}

fn seat_figure(
    path: &Path,
    s: &SimulationSummary,
    t: &[f64],
    a: &[f64],
    base: &[f64],
) -> Result<()> {
    let zip = |v: &[f64]| t.iter().copied().zip(v.iter().copied()).collect::<Vec<_>>();
    let seat = match s.seat.as_str() {
        "constant" => format!(
            "c = {:.0} N/m, d = {:.0} N·s/m",
            s.seat_stiffness, s.seat_damping
        ),
        other => other.to_string(),
    };
    let fig = Figure::new(
        format!("Seat acceleration, {} bump ({seat})", s.bump),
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn roads_parse_with_iso_class_and_seed() {
        assert_eq!(
            "sharp".parse::<SimulatedRoad>().unwrap().name(),
            Road::Bump(crate::simulation::road::Bump::Sharp).name()
        );
        let iso: SimulatedRoad = "iso8608:C:7".parse().unwrap();
        assert_eq!(
            iso,
            SimulatedRoad::Iso8608 {
                class: RoadClass::C,
                seed: 7
            }
        );
        assert_eq!(iso.name(), "iso8608:C:7");
        let e = "iso8608:C:x".parse::<SimulatedRoad>().unwrap_err();
        assert!(e.contains("seed 'x'"), "{e}");
        assert!("iso8608:C".parse::<SimulatedRoad>().is_err());
    }

    #[test]
    fn the_output_grid_divides_into_whole_steps() {
        let base = ManoeuvreSettings::default();
        let (s, every) = output_grid(&base, Some(0.001)).unwrap();
        assert_eq!(every, 1);
        assert!((s.step - 0.001).abs() < 1e-15);
        let (s, every) = output_grid(
            &ManoeuvreSettings {
                step: 0.004,
                ..base.clone()
            },
            Some(0.01),
        )
        .unwrap();
        assert_eq!(every, 3);
        assert!((s.step * 3.0 - 0.01).abs() < 1e-15);
        assert!(output_grid(&base, Some(-1.0)).is_err());
        assert_eq!(decimation(0.005, 0.0025).unwrap(), 2);
        assert!(decimation(0.004, 0.0025).is_err());
        let sig = Signals {
            names: vec!["a".into(), "b".into()],
            data: (0..10).map(f64::from).collect(),
        };
        assert_eq!(decimated(&sig, 2).data, vec![0.0, 1.0, 4.0, 5.0, 8.0, 9.0]);
    }
}
