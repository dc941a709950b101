//! A learned seat policy (docs/policy.md): a small multilayer perceptron from the sampled
//! interface's measurement, a few past floor samples, the road preview and the speed to the
//! seat's (c, d), read from a documented JSON file and evaluated without allocating.
//!
//! The features are computed by one [`FeatureTracker`] both when a dataset is recorded under
//! another controller ([`Recorder`]) and when the policy runs ([`PolicyController`]), so that
//! training and deployment see the same numbers; the network and its file are [`network`].

use super::mpc::{actuator_decay, next_lobe};
use crate::objective::CriterionKind;
use crate::simulation::controller::{Controller, Measurement, SeatCommand};

mod network;

pub use network::{sigmoid, unit_command, DenseLayer, PolicyFile, PolicyNetwork, PolicyProvenance};

/// The file format's name and version, the `format` field of every policy file.
pub const FORMAT: &str = "seatopt-policy-1";
/// Spacing of the preview features, m.
pub const PREVIEW_FEATURE_SPACING: f64 = 0.5;
/// Preview features: road heights at 0, 0.5, …, 8 m ahead of the front axle.
pub const PREVIEW_FEATURES: usize = 17;
/// Past floor-acceleration samples beside the current one (one per control period).
pub const FLOOR_LAGS: usize = 3;
/// Features before the preview.
const STATE_FEATURES: usize = 14 + FLOOR_LAGS;
/// Number of inputs of the network.
pub const INPUTS: usize = STATE_FEATURES + PREVIEW_FEATURES;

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
    ] {
        names.push(s.to_string());
    }
    for i in 0..PREVIEW_FEATURES {
        let cm = (i as f64 * PREVIEW_FEATURE_SPACING * 100.0).round() as usize;
        names.push(format!("preview_{cm}cm_m"));
    }
    debug_assert_eq!(names.len(), INPUTS);
    names
}

/// The memory the features need: past floor samples, the last command and the seat it has
/// realised through the actuator lag, the current lobe of the seat acceleration (sign and
/// peak so far, as the MPC's Ω1 cost tracks it), the nominal seat and the criterion. Reset
/// before each run.
#[derive(Clone, Debug)]
pub struct FeatureTracker {
    /// The nominal seat the controller is designed around.
    pub nominal: SeatCommand,
    /// The criterion the policy serves.
    pub criterion: CriterionKind,
    /// exp(−T_c/τ): the actuator's response over one control period.
    decay: f64,
    floor: [f64; FLOOR_LAGS],
    last: SeatCommand,
    realised: SeatCommand,
    lobe: (f64, f64),
}

impl FeatureTracker {
    /// A tracker around `nominal` for `criterion`, for control period and actuator lag
    /// `(period, lag)` in s.
    pub fn new(nominal: SeatCommand, criterion: CriterionKind, (period, lag): (f64, f64)) -> Self {
        FeatureTracker {
            nominal,
            criterion,
            decay: actuator_decay(period, lag),
            floor: [0.0; FLOOR_LAGS],
            last: nominal,
            realised: nominal,
            lobe: (0.0, 0.0),
        }
    }

    /// Clears the memory (no past floor motion, the nominal seat commanded and realised).
    pub fn reset(&mut self) {
        self.floor = [0.0; FLOOR_LAGS];
        self.last = self.nominal;
        self.realised = self.nominal;
        self.lobe = (0.0, 0.0);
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
        for i in 0..PREVIEW_FEATURES {
            out[STATE_FEATURES + i] = preview_at(m, i as f64 * PREVIEW_FEATURE_SPACING);
        }
        self.floor.rotate_right(1);
        self.floor[0] = m.floor_acceleration;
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

/// The preview's height at distance `s` ahead (linear between its samples; its last sample
/// beyond its range; 0 without a preview sensor).
fn preview_at(m: &Measurement<'_>, s: f64) -> f64 {
    let p = m.preview;
    if p.is_empty() || m.preview_spacing <= 0.0 {
        return 0.0;
    }
    let x = s / m.preview_spacing;
    let i = x.floor() as usize;
    if i + 1 >= p.len() {
        return p[p.len() - 1];
    }
    let w = x - i as f64;
    p[i] * (1.0 - w) + p[i + 1] * w
}

/// The learned policy on the sampled interface (`policy`).
pub struct PolicyController {
    network: PolicyNetwork,
    tracker: FeatureTracker,
    x: [f64; INPUTS],
}

impl PolicyController {
    /// The policy of `network` around `nominal` for `criterion`, at (control period,
    /// actuator lag) in s.
    pub fn new(
        network: PolicyNetwork,
        nominal: SeatCommand,
        criterion: CriterionKind,
        actuator: (f64, f64),
    ) -> Self {
        PolicyController {
            network,
            tracker: FeatureTracker::new(nominal, criterion, actuator),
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
        let c = self.network.command(&self.x);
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
    /// Records `teacher`, with features around `nominal` for `criterion` at (control period,
    /// actuator lag) in s; `driver`, if any, drives the seat instead.
    pub fn new(
        teacher: Box<dyn Controller>,
        driver: Option<PolicyController>,
        nominal: SeatCommand,
        criterion: CriterionKind,
        actuator: (f64, f64),
    ) -> Self {
        Recorder {
            teacher,
            driver,
            tracker: FeatureTracker::new(nominal, criterion, actuator),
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

    #[test]
    fn features_follow_the_measurement_the_memory_and_the_preview() {
        let preview: Vec<f64> = (0..161).map(|i| i as f64 * 0.001).collect(); // h = 0.02 s
        let nominal = SeatCommand {
            stiffness: 5e4,
            damping: 800.0,
        };
        let mut t = FeatureTracker::new(nominal, CriterionKind::Omega2, (0.005, 0.01));
        let mut x = [0.0; INPUTS];
        let m = measurement(&preview);
        t.features(&m, &mut x);
        assert_eq!(&x[..6], &[2.5, 0.01, -0.2, 0.05, 1.5, 3.0]);
        assert_eq!(&x[6..9], &[0.0; 3], "no past floor samples yet");
        assert_eq!(x[9], 5e4, "the nominal seat was last commanded");
        assert_eq!(x[13], 1.0, "omega2");
        assert_eq!((x[14], x[15]), (5e4, 800.0), "the nominal seat realised");
        assert_eq!(x[16], 1.5, "a positive lobe of 1.5 m/s² so far");
        // h(s) = 0.02 s: the feature at 0.5 m is 0.01 m, at 8 m 0.16 m.
        assert!((x[STATE_FEATURES + 1] - 0.01).abs() < 1e-12);
        assert!((x[INPUTS - 1] - 0.16).abs() < 1e-12);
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
        // A short preview holds its last sample; none gives zeros.
        let short = [0.0, 0.04];
        t.features(&measurement(&short), &mut x);
        assert_eq!(x[INPUTS - 1], 0.04);
        t.features(&measurement(&[]), &mut x);
        assert_eq!(x[INPUTS - 1], 0.0);
    }
}
