//! `study seat-test`: the seat alone on a vertical shaker, as seat laboratories test it
//! (docs/design.md#16-what-seat-laboratories-measure). Every standard input class (ISO 7096
//! EM1–EM9, EN 13490 IT1–IT4, ISO 5007 AG1–AG3) and the cabin-floor motions recorded on the
//! study roads drive the 1-DOF seat with its end stops, for two driver masses and every seat
//! law on the [`Controller`](crate::simulation::controller::Controller) interface (those of
//! `control::laws`); the outcome
//! holds the SEAT value, the transmissibility |H(f)| with its resonance and peak, and the
//! end-stop hits of each, and checks each generated input against its class's tolerance band.

mod report;
pub mod rig;
pub mod roads;
pub mod spectra;
pub mod welch;

use serde::Serialize;

pub use report::write_all;

use crate::control::laws::{by_name, LawDesign};
use crate::error::SettingsError;
use crate::objective::seat_value;
use crate::simulation::controller::{Controller, EndStops, SeatCommand};
use crate::study::error::Result;
use rig::{passive_transmissibility, Rig, RigRun};
use spectra::{multisine, FloorMotion, TestClass};
use welch::{cross_spectra, Window};

/// Settings of the seat test (defaults: the built-in vehicle's seat, ISO 7096's two operators).
#[derive(Clone, Debug, PartialEq)]
pub struct SeatTestSettings {
    /// Driver masses, kg (default [55, 98]: ISO 7096's light 52–55 kg and heavy 98–103 kg operators).
    pub driver_masses_kg: Vec<f64>,
    /// Mass of the seat's suspended frame, kg (default 25, the built-in vehicle's seat).
    pub seat_frame_mass_kg: f64,
    /// Passive stiffness c₀, N/m (default 9e4, the reference seat).
    pub stiffness: f64,
    /// Passive damping d₀, N·s/m (default 1500, the reference seat).
    pub damping: f64,
    /// Stiffness bounds, N/m (default (1e4, 1.5e5), the decision variables').
    pub stiffness_bounds: (f64, f64),
    /// Damping bounds, N·s/m (default (10, 4000), the decision variables').
    pub damping_bounds: (f64, f64),
    /// Skyhook gain g_sky, N·s/m (default 2000).
    pub sky_gain: f64,
    /// Groundhook gain g_ground, N·s/m (default 1000).
    pub ground_gain: f64,
    /// Hybrid gains (g_sky, g_ground), N·s/m (default (2000, 1000)).
    pub hybrid_gains: (f64, f64),
    /// Free travel either side of mid-travel, m (default 0.075, the robustness study's).
    pub end_stop_travel_m: f64,
    /// End-stop linear stiffness, N/m (default 2e5).
    pub end_stop_stiffness: f64,
    /// End-stop cubic stiffness, N/m³ (default 1e9).
    pub end_stop_progressive: f64,
    /// Rig step, s (default 0.002; the floor is sampled at half of it).
    pub step_s: f64,
    /// Rig steps between controller calls (default 1).
    pub control_every: usize,
    /// Rig steps in one period of the periodic test signal (default 16384: 32.8 s, lines 0.031 Hz apart).
    pub period_steps: usize,
    /// Periods analysed after one period of warm-up (default 2).
    pub periods: usize,
    /// Highest line of the test signals, Hz (default 40).
    pub f_max_hz: f64,
    /// Seed of the signals' phases (default 1).
    pub seed: u64,
    /// The classes run (default all sixteen, then the broadband transmissibility input).
    pub classes: Vec<TestClass>,
    /// Whether the recorded road floor motions run too (default true).
    pub roads: bool,
    /// Only the smooth bump among the roads (default false; `--quick` sets it).
    pub quick_roads: bool,
    /// Length of the ISO 8608 road, m (default 250).
    pub road_length_m: f64,
    /// Class whose transmissibility curves the figure draws (default broadband).
    pub figure_class: TestClass,
}

impl Default for SeatTestSettings {
    fn default() -> Self {
        Self {
            driver_masses_kg: vec![55.0, 98.0],
            seat_frame_mass_kg: 25.0,
            stiffness: 9.0e4,
            damping: 1500.0,
            stiffness_bounds: (1e4, 1.5e5),
            damping_bounds: (10.0, 4000.0),
            sky_gain: 2000.0,
            ground_gain: 1000.0,
            hybrid_gains: (2000.0, 1000.0),
            end_stop_travel_m: 0.075,
            end_stop_stiffness: 2e5,
            end_stop_progressive: 1e9,
            step_s: 0.002,
            control_every: 1,
            period_steps: 16384,
            periods: 2,
            f_max_hz: 40.0,
            seed: 1,
            classes: TestClass::ALL
                .into_iter()
                .chain([TestClass::Broadband])
                .collect(),
            roads: true,
            quick_roads: false,
            road_length_m: 250.0,
            figure_class: TestClass::Broadband,
        }
    }
}

impl SeatTestSettings {
    /// The settings `--quick` runs: periods of 4096 steps (8.2 s), one analysed, the smooth bump.
    pub fn quick() -> Self {
        Self {
            period_steps: 4096,
            periods: 1,
            quick_roads: true,
            ..Self::default()
        }
    }

    /// Checks every field.
    pub fn validate(&self) -> std::result::Result<(), SettingsError> {
        let positive = |name: &'static str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(SettingsError::new(name, v, "must be finite and > 0"))
            }
        };
        if self.driver_masses_kg.is_empty() {
            return Err(SettingsError::new(
                "driver_masses_kg",
                "[]",
                "needs at least one mass",
            ));
        }
        for &m in &self.driver_masses_kg {
            positive("driver_masses_kg", m)?;
        }
        positive("stiffness", self.stiffness)?;
        positive("damping", self.damping)?;
        positive("end_stop_travel_m", self.end_stop_travel_m)?;
        positive("step_s", self.step_s)?;
        positive("f_max_hz", self.f_max_hz)?;
        if self.f_max_hz >= 0.25 / self.step_s {
            return Err(SettingsError::new(
                "f_max_hz",
                self.f_max_hz,
                "must be below a quarter of the rig's sample rate",
            ));
        }
        if self.period_steps < 64 || !self.period_steps.is_power_of_two() {
            return Err(SettingsError::new(
                "period_steps",
                self.period_steps,
                "must be a power of two ≥ 64",
            ));
        }
        if self.periods == 0 || self.control_every == 0 {
            return Err(SettingsError::new(
                "periods",
                self.periods,
                "periods and control_every must be ≥ 1",
            ));
        }
        Ok(())
    }

    /// The rig for driver mass `driver_kg`.
    pub fn rig(&self, driver_kg: f64) -> Rig {
        Rig {
            mass: self.seat_frame_mass_kg + driver_kg,
            stiffness_bounds: self.stiffness_bounds,
            damping_bounds: self.damping_bounds,
            end_stops: EndStops {
                travel: self.end_stop_travel_m,
                stiffness: self.end_stop_stiffness,
                progressive_stiffness: self.end_stop_progressive,
            },
            control_every: self.control_every,
        }
    }

    /// Every seat law on the rig, built by `control::laws::by_name`: passive, skyhook,
    /// groundhook, hybrid (the time and distance schedules need a bump's timing, which a shaker
    /// has not).
    pub fn controllers(&self) -> Vec<Box<dyn Controller>> {
        let design = LawDesign {
            passive: SeatCommand {
                stiffness: self.stiffness,
                damping: self.damping,
            },
            schedule: None,
            design_arrival: 0.0,
            design_speed: 0.0,
            skyhook: self.sky_gain,
            groundhook: self.ground_gain,
            hybrid: self.hybrid_gains,
            damping_bounds: self.damping_bounds,
        };
        RIG_LAWS
            .iter()
            .map(|name| by_name(name, &design).expect("the rig's laws need no schedule"))
            .collect()
    }
}

/// The laws the rig runs, in table order.
pub const RIG_LAWS: [&str; 4] = ["passive", "skyhook", "groundhook", "hybrid"];

/// One seat law with one driver on one input.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SeatTestRow {
    /// Input class as the standard writes it (`EM6`) or the recorded road's name.
    pub class: String,
    /// The defining standard, or `recorded` for a road's floor motion.
    pub standard: String,
    /// Driver mass, kg.
    pub driver_mass_kg: f64,
    /// Seat law.
    pub controller: String,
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

/// The record's periodic floor motion for `class`: warm-up + analysed periods, plus the closing
/// sample.
fn class_floor(s: &SeatTestSettings, class: TestClass) -> FloorMotion {
    let samples = 2 * s.period_steps;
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
        seat_value: a.seat_value,
        resonance_hz,
        peak_transmissibility: peak,
        end_stop_hits: a.end_stop_hits,
        max_travel_m: a.max_travel_m,
        floor_rms: a.floor_rms,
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

/// Runs the seat test.
pub fn run(settings: &SeatTestSettings) -> Result<SeatTestOutcome> {
    settings.validate()?;
    let s = settings;
    let mut rows = Vec::new();
    let mut tolerance = Vec::new();
    let mut curves = Vec::new();
    let window = (s.period_steps, s.period_steps * (s.periods + 1));
    for &class in &s.classes {
        let floor = class_floor(s, class);
        let sampled: Vec<f64> = floor.acceleration.iter().step_by(2).copied().collect();
        let analysed = &sampled[window.0..window.1];
        tolerance.push(tolerance_check(
            class,
            analysed,
            s.step_s,
            s.period_steps,
            s.f_max_hz,
        ));
        for &mass in &s.driver_masses_kg {
            let rig = s.rig(mass);
            for mut law in s.controllers() {
                let run = rig.run(&floor, law.as_mut());
                let a = analyse(&run, window, s.period_steps, Window::Boxcar, s.f_max_hz);
                if class == s.figure_class {
                    curves.push(Curve {
                        label: format!("{}, {mass:.0} kg", law.name()),
                        points: a.curve.clone(),
                    });
                }
                rows.push(row(class.name(), class.standard(), mass, law.name(), &a));
            }
            if class == s.figure_class {
                let m = s.seat_frame_mass_kg + mass;
                let points = (0..=400)
                    .map(|i| 0.5 + i as f64 * 0.05)
                    .map(|f| (f, passive_transmissibility(m, s.stiffness, s.damping, f)))
                    .collect();
                curves.push(Curve {
                    label: format!("passive analytic, {mass:.0} kg"),
                    points,
                });
            }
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

/// The rows of the recorded road floor motions (Hann Welch segments of a quarter of the record,
/// rounded down to a power of two).
fn road_rows(s: &SeatTestSettings, rows: &mut Vec<SeatTestRow>) -> Result<()> {
    for (name, floor) in roads::recorded_floor_motions(s.quick_roads, s.road_length_m)? {
        for &mass in &s.driver_masses_kg {
            let rig = s.rig(mass);
            for mut law in s.controllers() {
                let run = rig.run(&floor, law.as_mut());
                let n = run.seat.len();
                let segment = 1usize << ((n / 4).max(64).ilog2());
                let a = analyse(&run, (0, n), segment, Window::Hann, s.f_max_hz.min(20.0));
                rows.push(row(name.clone(), "recorded", mass, law.name(), &a));
            }
        }
    }
    Ok(())
}
