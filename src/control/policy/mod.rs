//! A learned seat policy (docs/policy.md): a small multilayer perceptron from the sampled
//! interface's measurement, a few past floor samples, the floor forecast from the road
//! preview (the MPC's, at a few points of its horizon) and the speed to the seat's (c, d),
//! read from a documented JSON file and evaluated without allocating.
//!
//! The features are computed by one [`FeatureTracker`] both when a dataset is recorded under
//! another controller ([`Recorder`]) and when the policy runs ([`PolicyController`]), so that
//! training and deployment see the same numbers; the network and its file are `network`'s.

use super::floor::{FirForecast, FloorForecast};
use super::mpc::{actuator_decay, next_lobe};
use crate::objective::CriterionKind;
use crate::simulation::controller::{Controller, Measurement, SeatCommand};

mod end_stop;
mod network;

pub use end_stop::{EndStopFilter, SeatNow};
pub use network::{
    sigmoid, unit_command, DenseLayer, EndStopGuard, PolicyFile, PolicyMember, PolicyNetwork,
    PolicyProvenance,
};

/// The file format's name and version, the `format` field of a policy file with one
/// network (and of the datasets' schema: the inputs are this format's).
pub const FORMAT: &str = "seatopt-policy-2";
/// The `format` of a policy file with further networks (`members`) averaged with the
/// first: the same inputs as [`FORMAT`]; a program that knows only [`FORMAT`] refuses it
/// rather than run its first network alone.
pub const ENSEMBLE_FORMAT: &str = "seatopt-policy-3";
/// Times ahead of the forecast features, s: the floor acceleration the causal forecast
/// (the MPC's, [`FirForecast`]) expects then, dense near the present and sparse to the
/// 1 s horizon.
pub const FORECAST_TIMES_S: [f64; FORECAST_FEATURES] = [
    0.01, 0.02, 0.03, 0.04, 0.06, 0.08, 0.10, 0.13, 0.16, 0.20, 0.25, 0.30, 0.35, 0.40, 0.50, 0.60,
    0.70, 0.80, 1.00,
];
/// Number of forecast features.
pub const FORECAST_FEATURES: usize = 19;
/// The horizon, in points of a forecast of step `step` (s), that the policy's forecast must
/// be built for: the present and up to the last forecast time (101 at the default 0.01 s).
pub fn forecast_len(step: f64) -> usize {
    (FORECAST_TIMES_S[FORECAST_FEATURES - 1] / step).round() as usize + 1
}
/// Past floor-acceleration samples beside the current one (one per control period).
pub const FLOOR_LAGS: usize = 3;
/// Features before the forecast.
const STATE_FEATURES: usize = 15 + FLOOR_LAGS;
/// Number of inputs of the network.
pub const INPUTS: usize = STATE_FEATURES + FORECAST_FEATURES;

/// The name of every input, in order, with its unit (the dataset's schema uses them too).
pub fn input_names() -> Vec<String> {
    let mut names: Vec<String> = [
        "speed_m_per_s",
        "travel_m",
        "relative_velocity_m_per_s",
        "seat_velocity_m_per_s",
        "seat_acceleration_m_per_s2",
        "floor_acceleration_m_per_s2",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    for k in 1..=FLOOR_LAGS {
        names.push(format!("floor_acceleration_lag{k}_m_per_s2"));
    }
    for s in [
        "previous_stiffness_n_per_m",
        "previous_damping_ns_per_m",
        "nominal_stiffness_n_per_m",
        "nominal_damping_ns_per_m",
        "criterion_is_omega2",
        "realised_stiffness_n_per_m",
        "realised_damping_ns_per_m",
        "seat_acceleration_lobe_peak_m_per_s2",
        "seat_mass_kg",
    ] {
        names.push(s.to_string());
    }
    for t in FORECAST_TIMES_S {
        let ms = (t * 1000.0).round() as usize;
        names.push(format!("floor_forecast_{ms}ms_m_per_s2"));
    }
    debug_assert_eq!(names.len(), INPUTS);
    names
}

/// The memory the features need: past floor samples, the last command and the seat it has
/// realised through the actuator lag, the current lobe of the seat acceleration (sign and
/// peak so far, as the MPC's Ω1 cost tracks it), the nominal seat, the criterion, the
/// suspended mass and the floor forecast (its road history). Reset before each run.
#[derive(Clone, Debug)]
pub struct FeatureTracker {
    /// The nominal seat the controller is designed around.
    pub nominal: SeatCommand,
    /// The criterion the policy serves.
    pub criterion: CriterionKind,
    /// The seat's suspended mass (seat and driver), kg: what the MPC's seat model is given.
    pub seat_mass: f64,
    /// exp(−T_c/τ): the actuator's response over one control period.
    decay: f64,
    /// The actuator's time constant τ, s.
    lag: f64,
    floor: [f64; FLOOR_LAGS],
    last: SeatCommand,
    realised: SeatCommand,
    lobe: (f64, f64),
    forecast: FirForecast,
    points: [usize; FORECAST_FEATURES],
}

impl FeatureTracker {
    /// A tracker around `nominal` for `criterion` and a suspended mass `seat_mass` (kg), for
    /// control period and actuator lag `(period, lag)` in s, reading the floor ahead from
    /// `forecast` (the scenario's causal forecast, built for [`forecast_len`] points).
    /// Errors when the forecast's step does not divide the forecast times or its horizon
    /// does not reach the last of them.
    pub fn new(
        (nominal, criterion, seat_mass): (SeatCommand, CriterionKind, f64),
        (period, lag): (f64, f64),
        forecast: FirForecast,
    ) -> Result<Self, String> {
        let step = forecast.step();
        let mut points = [0; FORECAST_FEATURES];
        for (p, t) in points.iter_mut().zip(FORECAST_TIMES_S) {
            let k = (t / step).round();
            if (k * step - t).abs() > 1e-9 || k < 1.0 {
                return Err(format!(
                    "the policy's forecast inputs need a forecast step dividing {t} s, not {step} s"
                ));
            }
            *p = k as usize;
        }
        if forecast.horizon_points() < forecast_len(step) {
            return Err(format!(
                "the policy's forecast inputs need a forecast of {} points, not {}",
                forecast_len(step),
                forecast.horizon_points()
            ));
        }
        Ok(FeatureTracker {
            nominal,
            criterion,
            seat_mass,
            decay: actuator_decay(period, lag),
            lag,
            floor: [0.0; FLOOR_LAGS],
            last: nominal,
            realised: nominal,
            lobe: (0.0, 0.0),
            forecast,
            points,
        })
    }

    /// The same tracker with its forecast reusing past road samples between calls
    /// ([`FirForecast::reusing_past`]: the features the same to the last digits, a third less
    /// work). The controller in `study control` runs so; the dataset reads every sample anew.
    pub fn reusing_past(mut self) -> Self {
        self.forecast = self.forecast.reusing_past();
        self
    }

    /// Clears the memory (no past floor motion, the nominal seat commanded and realised).
    pub fn reset(&mut self) {
        self.floor = [0.0; FLOOR_LAGS];
        self.last = self.nominal;
        self.realised = self.nominal;
        self.lobe = (0.0, 0.0);
        self.forecast.reset();
    }

    /// The features of measurement `m` into `out`; then the measurement's floor sample
    /// joins the memory.
    pub fn features(&mut self, m: &Measurement<'_>, out: &mut [f64; INPUTS]) {
        out[0] = m.speed;
        out[1] = m.travel;
        out[2] = m.relative_velocity;
        out[3] = m.seat_velocity;
        out[4] = m.seat_acceleration;
        out[5] = m.floor_acceleration;
        out[6..6 + FLOOR_LAGS].copy_from_slice(&self.floor);
        let k = 6 + FLOOR_LAGS;
        out[k] = self.last.stiffness;
        out[k + 1] = self.last.damping;
        out[k + 2] = self.nominal.stiffness;
        out[k + 3] = self.nominal.damping;
        out[k + 4] = f64::from(u8::from(self.criterion == CriterionKind::Omega2));
        out[k + 5] = self.realised.stiffness;
        out[k + 6] = self.realised.damping;
        self.lobe = next_lobe(self.lobe, m.seat_acceleration);
        out[k + 7] = self.lobe.0 * self.lobe.1;
        out[k + 8] = self.seat_mass;
        self.forecast
            .forecast_at(m, &self.points, &mut out[STATE_FEATURES..]);
        self.floor.rotate_right(1);
        self.floor[0] = m.floor_acceleration;
    }

    /// The seat now, as the end-stop filter predicts it from: the measured travel and
    /// relative velocity, the realised (c, d), the suspended mass and the actuator lag.
    pub fn seat_now(&self, m: &Measurement<'_>) -> SeatNow {
        SeatNow {
            travel: m.travel,
            relative_velocity: m.relative_velocity,
            realised: self.realised,
            mass: self.seat_mass,
            lag: self.lag,
        }
    }

    /// Records the command applied for the period (and the seat it realises by the next).
    pub fn commanded(&mut self, c: SeatCommand) {
        self.last = c;
        let lag = |u: f64, r: f64| u + (r - u) * self.decay;
        self.realised = SeatCommand {
            stiffness: lag(c.stiffness, self.realised.stiffness),
            damping: lag(c.damping, self.realised.damping),
        };
    }
}

/// The learned policy on the sampled interface (`policy`).
pub struct PolicyController {
    network: PolicyNetwork,
    tracker: FeatureTracker,
    x: [f64; INPUTS],
}

impl PolicyController {
    /// The policy of `network` on the features of `tracker` (its nominal seat, criterion,
    /// actuator and forecast).
    pub fn new(network: PolicyNetwork, tracker: FeatureTracker) -> Self {
        PolicyController {
            network,
            tracker,
            x: [0.0; INPUTS],
        }
    }
}

impl Controller for PolicyController {
    fn name(&self) -> &str {
        "policy"
    }

    fn reset(&mut self) {
        self.tracker.reset();
    }

    fn command(&mut self, m: &Measurement<'_>) -> SeatCommand {
        self.tracker.features(m, &mut self.x);
        let mut c = self.network.command(&self.x);
        let file = self.network.file();
        if let Some(guard) = &file.end_stop_guard {
            c = guard.apply(c, m.travel, m.relative_velocity, file.damping_bounds.1);
        }
        if let Some(filter) = &file.end_stop_filter {
            let now = self.tracker.seat_now(m);
            c = filter.apply(c, &now, &self.x, file.damping_bounds.1);
        }
        self.tracker.commanded(c);
        c
    }
}

/// One recorded example: the features and the command of the recorded controller.
#[derive(Clone, Debug, PartialEq)]
pub struct Example {
    /// Time of the sample, s.
    pub time: f64,
    /// The features.
    pub features: [f64; INPUTS],
    /// The command the recorded controller gave.
    pub command: SeatCommand,
}

/// Wraps a teacher (the MPC) and records every sample's features and the teacher's command.
/// Without a driver the teacher decides what the seat does; with one (dataset aggregation)
/// the driver's command is applied and the teacher is told so ([`Controller::applied`]), so
/// it labels the states the driver visits. For datasets, not for real time (it pushes onto
/// a vector).
pub struct Recorder {
    teacher: Box<dyn Controller>,
    driver: Option<PolicyController>,
    tracker: FeatureTracker,
    /// The examples recorded so far.
    pub examples: Vec<Example>,
}

impl Recorder {
    /// Records `teacher`, with the features of `tracker`; `driver`, if any, drives the seat
    /// instead.
    pub fn new(
        teacher: Box<dyn Controller>,
        driver: Option<PolicyController>,
        tracker: FeatureTracker,
    ) -> Self {
        Recorder {
            teacher,
            driver,
            tracker,
            examples: Vec::with_capacity(4096),
        }
    }
}

impl Controller for Recorder {
    fn name(&self) -> &str {
        self.teacher.name()
    }

    fn reset(&mut self) {
        self.teacher.reset();
        if let Some(d) = self.driver.as_mut() {
            d.reset();
        }
        self.tracker.reset();
        self.examples.clear();
    }

    fn command(&mut self, m: &Measurement<'_>) -> SeatCommand {
        let mut x = [0.0; INPUTS];
        self.tracker.features(m, &mut x);
        let label = self.teacher.command(m);
        let applied = match self.driver.as_mut() {
            Some(d) => {
                let c = d.command(m);
                self.teacher.applied(c);
                c
            }
            None => label,
        };
        self.tracker.commanded(applied);
        self.examples.push(Example {
            time: m.time,
            features: x,
            command: label,
        });
        applied
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn measurement(preview: &[f64]) -> Measurement<'_> {
        Measurement {
            time: 0.1,
            speed: 2.5,
            travel: 0.01,
            relative_velocity: -0.2,
            seat_velocity: 0.05,
            seat_acceleration: 1.5,
            floor_acceleration: 3.0,
            preview,
            preview_spacing: 0.05,
        }
    }

    /// A forecast of a_f(t) = r(t − 2Δ) (Δ = `step`; the road height, no wheel), at 2.5 m/s,
    /// without correction, for horizons up to `points`.
    fn delay_forecast(step: f64, points: usize) -> FirForecast {
        let model = crate::control::identify::FloorModel {
            speed: 2.5,
            step,
            wheel_radius: 0.0,
            max_height: 1.0,
            taps: vec![0.0, 0.0, 1.0],
        };
        FirForecast::new(model, points, 0.0)
    }

    #[test]
    fn features_follow_the_measurement_the_memory_and_the_forecast() {
        let preview: Vec<f64> = (0..161).map(|i| i as f64 * 0.001).collect(); // h = 0.02 s
        let nominal = SeatCommand {
            stiffness: 5e4,
            damping: 800.0,
        };
        let mut t = FeatureTracker::new(
            (nominal, CriterionKind::Omega2, 95.0),
            (0.005, 0.01),
            delay_forecast(0.01, forecast_len(0.01)),
        )
        .unwrap();
        let mut x = [0.0; INPUTS];
        let m = measurement(&preview);
        t.features(&m, &mut x);
        assert_eq!(&x[..6], &[2.5, 0.01, -0.2, 0.05, 1.5, 3.0]);
        assert_eq!(&x[6..9], &[0.0; 3], "no past floor samples yet");
        assert_eq!(x[9], 5e4, "the nominal seat was last commanded");
        assert_eq!(x[13], 1.0, "omega2");
        assert_eq!((x[14], x[15]), (5e4, 800.0), "the nominal seat realised");
        assert_eq!(x[16], 1.5, "a positive lobe of 1.5 m/s² so far");
        assert_eq!(x[17], 95.0, "the suspended mass");
        // a_f(t + τ) = h(2.5 m/s · (τ − 0.02 s)) = 0.05 (τ − 0.02): 0 at 20 ms, 0.049 at 1 s.
        assert_eq!(FORECAST_TIMES_S[1], 0.02);
        assert!(
            x[STATE_FEATURES + 1].abs() < 1e-12,
            "{}",
            x[STATE_FEATURES + 1]
        );
        for (k, tau) in FORECAST_TIMES_S.iter().enumerate().skip(1) {
            let want = 0.05 * (tau - 0.02);
            assert!(
                (x[STATE_FEATURES + k] - want).abs() < 1e-9,
                "{tau} s: {}",
                x[STATE_FEATURES + k]
            );
        }
        t.commanded(SeatCommand {
            stiffness: 7e4,
            damping: 900.0,
        });
        t.features(&m, &mut x);
        assert_eq!(x[6], 3.0, "the last floor sample moved to lag 1");
        assert_eq!((x[9], x[10]), (7e4, 900.0));
        // After one period of the 10 ms lag at T_c = 5 ms: e^(−1/2) of the step remains.
        let r = 7e4 + (5e4 - 7e4) * (-0.5f64).exp();
        assert!((x[14] - r).abs() < 1e-9, "{} vs {r}", x[14]);
    }

    #[test]
    fn a_forecast_step_that_misses_the_forecast_times_is_refused() {
        let nominal = SeatCommand {
            stiffness: 5e4,
            damping: 800.0,
        };
        let e = FeatureTracker::new(
            (nominal, CriterionKind::Omega1, 95.0),
            (0.005, 0.01),
            delay_forecast(0.02, forecast_len(0.02)),
        )
        .unwrap_err();
        assert!(e.contains("0.01 s") && e.contains("0.02 s"), "{e}");
        let short = delay_forecast(0.01, 61); // 0.6 s: short of 1 s
        let e = FeatureTracker::new((nominal, CriterionKind::Omega1, 95.0), (0.005, 0.01), short)
            .unwrap_err();
        assert!(e.contains("101 points"), "{e}");
    }
}
