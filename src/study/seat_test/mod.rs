//! `study seat-test`: the seat alone on a vertical shaker, as seat laboratories test it
//! (docs/design.md#16-what-seat-laboratories-measure). Every standard input class (ISO 7096
//! EM1–EM9, EN 13490 IT1–IT4, ISO 5007 AG1–AG3) and the cabin-floor motions recorded on the
//! study roads drive the 1-DOF seat with its end stops, for two driver masses and every
//! controller on the [`Controller`](crate::simulation::controller::Controller) interface (the
//! laws of `control::laws` and the control study's LQR and MPC, [`controllers`]) sampled at
//! T_c through the actuator lag; the outcome holds the SEAT value, the transmissibility |H(f)|
//! with its resonance and peak, and the end-stop hits of each, and checks each generated input
//! against its class's tolerance band.

pub mod controllers;
mod report;
pub mod rig;
pub mod roads;
pub mod settings;
pub mod spectra;
pub mod welch;

use rayon::prelude::*;
use serde::Serialize;

pub use report::write_all;
pub use settings::{SeatTestSettings, ORACLES, RECEDING_HORIZON, RIG_CONTROLLERS, RIG_LAWS};

use crate::objective::seat_value;
use crate::simulation::controlled::ComputeTimes;
use crate::study::error::Result;
use rig::{passive_transmissibility, RigRun};
use spectra::{multisine, FloorMotion, TestClass};
use welch::{cross_spectra, Window};

/// One seat law with one driver on one input.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SeatTestRow {
    /// Input class as the standard writes it (`EM6`) or the recorded road's name.
    pub class: String,
    /// The defining standard, or `recorded` for a road's floor motion.
    pub standard: String,
    /// Driver mass, kg.
    pub driver_mass_kg: f64,
    /// Controller.
    pub controller: String,
    /// Duration of the analysed record, s.
    pub analysed_s: f64,
    /// SEAT value (ISO 10326-1) over the analysed record.
    pub seat_value: f64,
    /// Frequency of the largest transmissibility on the excited lines of 0.5 Hz … f_max
    /// ([`EXCITED_SHARE`]), Hz.
    pub resonance_hz: f64,
    /// The largest transmissibility |H|.
    pub peak_transmissibility: f64,
    /// Entries into the end stops over the analysed record.
    pub end_stop_hits: usize,
    /// Largest |travel|, m.
    pub max_travel_m: f64,
    /// r.m.s. of the floor acceleration, m/s².
    pub floor_rms: f64,
    /// Median thread CPU time of one `command` call over the whole run (the controller's own
    /// compute), µs.
    pub step_median_us: f64,
    /// 99th percentile of it, µs.
    pub step_p99_us: f64,
    /// 99th percentile of the wall time per call (the compute plus the scheduler's delays on a
    /// shared machine), µs.
    pub step_wall_p99_us: f64,
}

/// A generated input against its class's tolerance band.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ToleranceCheck {
    /// Class name.
    pub class: String,
    /// Whether the Welch PSD lies inside the band on every line up to f_max.
    pub within: bool,
    /// Largest |G_welch − G| over the lines, in units of the band's half-width (10 % of the peak).
    pub worst_deviation: f64,
    /// Target r.m.s. √∫G df up to f_max and that of the generated record, m/s².
    pub rms: (f64, f64),
}

/// A transmissibility curve of the figure.
#[derive(Clone, Debug, PartialEq)]
pub struct Curve {
    /// Legend label.
    pub label: String,
    /// The controller (`passive` for the analytic curve).
    pub controller: String,
    /// Driver mass, kg.
    pub driver_mass_kg: f64,
    /// (f Hz, |H|).
    pub points: Vec<(f64, f64)>,
}

/// What the seat test returns.
#[derive(Clone, Debug, PartialEq)]
pub struct SeatTestOutcome {
    /// The settings run.
    pub settings: SeatTestSettings,
    /// Every class × mass × law, then every road × mass × law.
    pub rows: Vec<SeatTestRow>,
    /// One per class.
    pub tolerance: Vec<ToleranceCheck>,
    /// Transmissibility curves of the figure class (every law, every mass) and the passive
    /// seat's analytic curve.
    pub curves: Vec<Curve>,
}

/// The record's periodic floor motion for `class` with periods of `period_steps` rig steps:
/// warm-up + analysed periods, plus the closing sample.
pub fn class_floor(s: &SeatTestSettings, class: TestClass, period_steps: usize) -> FloorMotion {
    let samples = 2 * period_steps;
    let mut m = multisine(
        class,
        0.5 * s.step_s,
        samples,
        s.periods + 1,
        s.f_max_hz,
        s.seed,
    );
    m.acceleration.push(m.acceleration[0]);
    m.velocity.push(m.velocity[0]);
    m
}

/// What one run gives over its rig samples `from..to`.
struct Analysis {
    seat_value: f64,
    curve: Vec<(f64, f64)>,
    end_stop_hits: usize,
    max_travel_m: f64,
    floor_rms: f64,
    analysed_s: f64,
    step: ComputeTimes,
    wall: ComputeTimes,
}

/// Lines whose input PSD is below this share of its largest value (on 0.5 Hz … f_max) are left
/// out of the transmissibility curve: there the H1 estimate of a nonlinear law measures its own
/// distortion products, not a transfer (−20 dB). The resonance of a standard class is thus
/// the largest |H| on its excited band; the `broadband` input measures every law's own.
pub const EXCITED_SHARE: f64 = 1e-2;

/// SEAT, |H| (Welch H1 on the excited lines of 0.5 Hz … `f_max`) and the end stops of `run`
/// over samples `from..to`.
fn analyse(
    run: &RigRun,
    window: (usize, usize),
    segment: usize,
    kind: Window,
    f_max: f64,
) -> Analysis {
    let (from, to) = window;
    let (floor, seat) = (&run.floor[from..to], &run.seat[from..to]);
    let spectra = cross_spectra(floor, seat, run.step, segment, kind);
    let in_range = |f: f64| (0.5..=f_max).contains(&f);
    let strongest = spectra
        .frequency
        .iter()
        .zip(&spectra.pxx)
        .filter(|(f, _)| in_range(**f))
        .fold(0.0, |m: f64, (_, p)| m.max(*p));
    let curve = spectra
        .frequency
        .iter()
        .zip(spectra.transmissibility())
        .zip(&spectra.pxx)
        .filter(|((f, h), p)| in_range(**f) && h.is_finite() && **p >= EXCITED_SHARE * strongest)
        .map(|((f, h), _)| (*f, h))
        .collect();
    Analysis {
        seat_value: seat_value(seat, floor, run.step),
        curve,
        end_stop_hits: run
            .end_stop_entries
            .iter()
            .filter(|&&k| k >= from && k < to)
            .count(),
        max_travel_m: run.travel[from..to]
            .iter()
            .fold(0.0, |m: f64, z| m.max(z.abs())),
        floor_rms: (floor.iter().map(|a| a * a).sum::<f64>() / floor.len() as f64).sqrt(),
        analysed_s: (to - from) as f64 * run.step,
        step: ComputeTimes::of(&run.command_cpu_seconds),
        wall: ComputeTimes::of(&run.command_seconds),
    }
}

/// The row of an analysis.
fn row(class: String, standard: &str, mass: f64, controller: &str, a: &Analysis) -> SeatTestRow {
    let (resonance_hz, peak) =
        a.curve.iter().fold(
            (f64::NAN, 0.0),
            |best, &(f, h)| if h > best.1 { (f, h) } else { best },
        );
    SeatTestRow {
        class,
        standard: standard.into(),
        driver_mass_kg: mass,
        controller: controller.into(),
        analysed_s: a.analysed_s,
        seat_value: a.seat_value,
        resonance_hz,
        peak_transmissibility: peak,
        end_stop_hits: a.end_stop_hits,
        max_travel_m: a.max_travel_m,
        floor_rms: a.floor_rms,
        step_median_us: a.step.median_us,
        step_p99_us: a.step.p99_us,
        step_wall_p99_us: a.wall.p99_us,
    }
}

/// The generated input `floor` (step `step`) of `class` against its tolerance band: a boxcar
/// Welch estimate over segments of `segment` samples (one period) on every line to `f_max`.
pub fn tolerance_check(
    class: TestClass,
    floor: &[f64],
    step: f64,
    segment: usize,
    f_max: f64,
) -> ToleranceCheck {
    let spectra = cross_spectra(floor, floor, step, segment, Window::Boxcar);
    let peak = class.peak_psd();
    let mut within = true;
    let mut worst: f64 = 0.0;
    for (&f, &p) in spectra.frequency.iter().zip(&spectra.pxx) {
        if f <= 0.0 || f > f_max {
            continue;
        }
        let (lo, hi) = class.tolerance(f, peak);
        within &= p >= lo && p <= hi;
        worst = worst.max((p - class.target_psd(f)).abs() / (0.1 * peak));
    }
    let rms = (floor.iter().map(|a| a * a).sum::<f64>() / floor.len() as f64).sqrt();
    ToleranceCheck {
        class: class.name(),
        within,
        worst_deviation: worst,
        rms: (class.target_rms(f_max), rms),
    }
}

/// One controller with one driver on one input: the controller's run and its analysis.
fn run_one(
    s: &SeatTestSettings,
    name: &str,
    mass: f64,
    floor: &FloorMotion,
    analysis: impl Fn(&RigRun) -> Analysis,
) -> Result<Analysis> {
    let mut controller = s.controller(name, mass, floor)?;
    let run = s.rig(mass).run(floor, controller.as_mut());
    Ok(analysis(&run))
}

/// Runs the seat test: every class × driver × controller (in parallel; the rows in that
/// order), then the recorded roads.
pub fn run(settings: &SeatTestSettings) -> Result<SeatTestOutcome> {
    settings.validate()?;
    let s = settings;
    let mut lengths: Vec<usize> = s
        .controllers
        .iter()
        .map(|c| s.period_steps_for(c))
        .collect();
    lengths.sort_unstable();
    lengths.dedup();
    let floors: Vec<((TestClass, usize), FloorMotion)> = s
        .classes
        .iter()
        .flat_map(|&c| lengths.iter().map(move |&n| (c, n)))
        .collect::<Vec<_>>()
        .into_par_iter()
        .map(|(c, n)| ((c, n), class_floor(s, c, n)))
        .collect();
    let floor_of = |c: TestClass, n: usize| &floors.iter().find(|f| f.0 == (c, n)).unwrap().1;
    let tolerance = s
        .classes
        .iter()
        .map(|&class| {
            let n = s.period_steps;
            let sampled: Vec<f64> = floor_of(class, n)
                .acceleration
                .iter()
                .step_by(2)
                .copied()
                .collect();
            tolerance_check(
                class,
                &sampled[n..n * (s.periods + 1)],
                s.step_s,
                n,
                s.f_max_hz,
            )
        })
        .collect();
    let jobs = jobs(s, s.classes.iter().copied());
    let analyses: Vec<Analysis> = jobs
        .par_iter()
        .map(|&(class, mass, name)| {
            let n = s.period_steps_for(name);
            run_one(s, name, mass, floor_of(class, n), |run| {
                analyse(run, (n, n * (s.periods + 1)), n, Window::Boxcar, s.f_max_hz)
            })
        })
        .collect::<Result<_>>()?;
    let mut rows = Vec::new();
    let mut curves = Vec::new();
    for (&(class, mass, name), a) in jobs.iter().zip(&analyses) {
        rows.push(row(class.name(), class.standard(), mass, name, a));
        if class != s.figure_class {
            continue;
        }
        curves.push(Curve {
            label: if ORACLES.contains(&name) {
                format!("{name} †")
            } else {
                name.to_string()
            },
            controller: name.to_string(),
            driver_mass_kg: mass,
            points: a.curve.clone(),
        });
        if Some(name) == s.controllers.last().map(String::as_str) {
            let m = s.seat_frame_mass_kg + mass;
            let points = (0..=400)
                .map(|i| 0.5 + i as f64 * 0.05)
                .map(|f| (f, passive_transmissibility(m, s.stiffness, s.damping, f)))
                .collect();
            curves.push(Curve {
                label: "passive analytic".into(),
                controller: "passive".into(),
                driver_mass_kg: mass,
                points,
            });
        }
    }
    if s.roads {
        road_rows(s, &mut rows)?;
    }
    Ok(SeatTestOutcome {
        settings: s.clone(),
        rows,
        tolerance,
        curves,
    })
}

/// Every (input, driver mass, controller) the rig runs, inputs outermost (the tables' order).
fn jobs<T: Copy>(s: &SeatTestSettings, inputs: impl Iterator<Item = T>) -> Vec<(T, f64, &str)> {
    inputs
        .flat_map(|input| {
            s.driver_masses_kg.iter().flat_map(move |&m| {
                s.controllers
                    .iter()
                    .map(move |name| (input, m, name.as_str()))
            })
        })
        .collect()
}

/// The rows of the recorded road floor motions, resampled to the rig's half step (Hann Welch
/// segments of a quarter of the record, rounded down to a power of two).
fn road_rows(s: &SeatTestSettings, rows: &mut Vec<SeatTestRow>) -> Result<()> {
    let floors = roads::recorded_floor_motions(s.quick_roads, s.road_length_m, 0.5 * s.step_s)?;
    let jobs = jobs(s, 0..floors.len());
    let analyses: Vec<Analysis> = jobs
        .par_iter()
        .map(|&(r, mass, name)| {
            run_one(s, name, mass, &floors[r].1, |run| {
                let n = run.seat.len();
                let segment = 1usize << ((n / 4).max(64).ilog2());
                analyse(run, (0, n), segment, Window::Hann, s.f_max_hz.min(20.0))
            })
        })
        .collect::<Result<_>>()?;
    for (&(r, mass, name), a) in jobs.iter().zip(&analyses) {
        rows.push(row(floors[r].0.clone(), "recorded", mass, name, a));
    }
    Ok(())
}
