//! The seat-optimisation objective (paper §3–4): x → seat schedule → simulation of the manoeuvre →
//! criterion; the [`Objective`] every optimiser sees, with exterior penalties (eq. 15), cost
//! accounting and the Jacobian ∂a/∂x by restarted finite differences (docs/design.md#9-optimisers):
//! node i only changes the spline on (t_{i−1}, t_{i+1}), so a perturbed run restarts from the base
//! run's stored state at t_{i−1}; columns run in parallel (rayon).

use std::sync::Mutex;

use nalgebra::DMatrix;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::decoupled::DecoupledObjective;
use super::metrics::{CriterionKind, Metrics, Scoring, DEFAULT_C, DEFAULT_N_E};
use super::penalty::PenaltySettings;
use super::problem::{
    Cost, CriterionForm, Linearisation, Objective, ObjectiveError, SampledSignal,
};
use super::variables::{DecisionVariables, VariableSet, VariableSettings};
use crate::error::SettingsError;
use crate::simulation::decoupled_seat::{DecoupledSeat, SeatOutput, Slider};
use crate::simulation::manoeuvre::{Manoeuvre, Run};
use crate::simulation::signals::col;

/// Which acceleration the criteria score.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SignalKind {
    /// The seat's inertial vertical acceleration (default,
    /// docs/design.md#6-initial-state-and-integration).
    #[default]
    Absolute,
    /// The seat's acceleration relative to the cabin (exploration).
    Relative,
}

/// Settings of the seat objective.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SeatObjectiveSettings {
    /// The minimised criterion.
    pub criterion: CriterionKind,
    /// Decision variables.
    pub variables: VariableSettings,
    /// Number of dominant extrema n_e (default 10).
    #[serde(default = "default_n_e")]
    pub n_e: usize,
    /// Weight C (default 1).
    #[serde(default = "default_c")]
    pub c: f64,
    /// Scored signal (default absolute).
    #[serde(default)]
    pub signal: SignalKind,
    /// Penalty weights; default C₁ = 10·Ω(reference), C₂ = 10.
    #[serde(default)]
    pub penalty: Option<PenaltySettings>,
    /// Relative finite-difference step of the Jacobian, times (upper − lower) (default 1e-6).
    #[serde(default = "default_fd_step")]
    pub fd_step: f64,
}

fn default_n_e() -> usize {
    DEFAULT_N_E
}
fn default_c() -> f64 {
    DEFAULT_C
}
fn default_fd_step() -> f64 {
    1e-6
}

impl SeatObjectiveSettings {
    /// The paper's settings for a criterion and variable set.
    pub fn new(criterion: CriterionKind, variables: VariableSettings) -> Self {
        Self {
            criterion,
            variables,
            n_e: default_n_e(),
            c: default_c(),
            signal: SignalKind::Absolute,
            penalty: None,
            fd_step: default_fd_step(),
        }
    }
}

/// States stored at checkpoint steps: (step index, state y).
type Checkpoints = Vec<(usize, Vec<f64>)>;

/// A base run kept for a following Jacobian at the same x.
struct BaseRun {
    x: Vec<f64>,
    signal: Vec<f64>,
    states: Checkpoints,
    floor: Option<DecoupledSeat>,
}

/// The objective over a prepared manoeuvre.
///
/// Build it with [`SeatObjective::new`] from a [`Manoeuvre`] (vehicle, road, initial state, time
/// grid) and [`SeatObjectiveSettings`] (criterion, variable set; n_e, C, penalty and
/// finite-difference step default to docs/design.md#7-decision-variables-and-penalties to
/// #9-optimisers). Construction simulates the reference seat once, uncounted, to set the default
/// penalty weight C₁.
pub struct SeatObjective<'m> {
    manoeuvre: &'m Manoeuvre<'m>,
    variables: DecisionVariables,
    settings: SeatObjectiveSettings,
    scoring: Scoring,
    penalty: PenaltySettings,
    reference_metrics: Metrics,
    checkpoints: Vec<usize>,
    cost: Mutex<Cost>,
    cache: Mutex<Option<BaseRun>>,
}

impl<'m> SeatObjective<'m> {
    /// Builds the objective; simulates the reference seat once (not counted as cost).
    pub fn new(
        manoeuvre: &'m Manoeuvre<'m>,
        settings: SeatObjectiveSettings,
    ) -> Result<Self, ObjectiveError> {
        let variables = DecisionVariables::new(&settings.variables)?;
        let duration = manoeuvre.grid.time(manoeuvre.grid.steps);
        if (settings.variables.duration - duration).abs() > 1e-9 {
            return Err(SettingsError::new(
                "variables.duration",
                settings.variables.duration,
                format!("must equal the manoeuvre's duration {duration} s"),
            )
            .into());
        }
        if !(settings.fd_step > 0.0 && settings.fd_step < 0.1) {
            return Err(
                SettingsError::new("fd_step", settings.fd_step, "must lie in (0, 0.1)").into(),
            );
        }
        let scoring = Scoring::new(settings.n_e, settings.c, &manoeuvre.grid)?;
        if let Some(p) = &settings.penalty {
            p.validate()?;
        }
        let mut checkpoints: Vec<usize> = (0..variables.dimension())
            .map(|j| manoeuvre.restart_step_at_or_before(variables.influence_start(j)))
            .collect();
        checkpoints.sort_unstable();
        checkpoints.dedup();
        let mut obj = Self {
            manoeuvre,
            variables,
            settings,
            scoring,
            penalty: PenaltySettings { c1: 0.0, c2: 10.0 },
            reference_metrics: Metrics::default(),
            checkpoints,
            cost: Mutex::new(Cost::default()),
            cache: Mutex::new(None),
        };
        let start = obj.variables.start();
        let (values, _, _) = obj.run_recorded(&start)?;
        let signal = obj.scoring.sampled(values);
        obj.reference_metrics = obj.scoring.metrics(&signal.values);
        obj.penalty = match obj.settings.penalty {
            Some(p) => p,
            None => PenaltySettings::from_reference(signal.criterion(&obj.form())),
        };
        *obj.cost.lock().expect("cost lock") = Cost::default();
        Ok(obj)
    }

    /// The decision variables.
    pub fn variables(&self) -> &DecisionVariables {
        &self.variables
    }

    /// The settings.
    pub fn settings(&self) -> &SeatObjectiveSettings {
        &self.settings
    }

    /// Criteria of the reference seat.
    pub fn reference_metrics(&self) -> &Metrics {
        &self.reference_metrics
    }

    /// How signals are scored (n_e, C, duration, quadrature of the manoeuvre's grid).
    pub fn scoring(&self) -> &Scoring {
        &self.scoring
    }

    /// Every criterion of a signal.
    pub fn metrics(&self, a: &[f64]) -> Metrics {
        self.scoring.metrics(a)
    }

    fn signal_column(&self) -> usize {
        match self.settings.signal {
            SignalKind::Absolute => col::SEAT_ACC,
            SignalKind::Relative => col::SEAT_REL_ACC,
        }
    }

    fn add_run_cost(&self, run: &Run, fraction: f64) {
        self.add_cost(run.cpu_seconds, fraction);
    }

    /// Adds `cpu_seconds` and `fraction` simulation-equivalents to the cost.
    pub(super) fn add_cost(&self, cpu_seconds: f64, fraction: f64) {
        let mut c = self.cost.lock().expect("cost lock");
        c.simulation_equivalents += fraction;
        c.cpu_seconds += cpu_seconds;
    }

    /// The seat signal the decoupled model must return.
    pub(super) fn seat_output(&self) -> SeatOutput {
        match self.settings.signal {
            SignalKind::Absolute => SeatOutput::Absolute,
            SignalKind::Relative => SeatOutput::Relative,
        }
    }

    /// The signal at x and the floor motion its full run recorded (`None` when the seat
    /// cannot be decoupled); from the cache when x was the last point simulated.
    pub(super) fn floor_at(
        &self,
        x: &[f64],
    ) -> Result<(Vec<f64>, Option<DecoupledSeat>), ObjectiveError> {
        let signal = self.base(x)?;
        let guard = self.cache.lock().expect("cache lock");
        Ok((signal, guard.as_ref().and_then(|b| b.floor.clone())))
    }

    /// The decoupled model of a full run's signals.
    fn decoupled(&self, run: &Run) -> Option<DecoupledSeat> {
        let m = self.manoeuvre;
        let slider = Slider::of(m.model)?;
        let (y, n) = (&m.initial.y, m.model.dof());
        let initial = [y[slider.coordinate], y[n + slider.coordinate]];
        let preload = m.initial.seat_preload;
        DecoupledSeat::from_signals(&run.signals, m.grid, &slider, preload, initial)
    }

    /// A full run at x with the checkpoint states and the floor motion stored; counted as
    /// one simulation.
    fn run_recorded(
        &self,
        x: &[f64],
    ) -> Result<(Vec<f64>, Checkpoints, Option<DecoupledSeat>), ObjectiveError> {
        let schedule = self
            .variables
            .schedule(x)
            .map_err(ObjectiveError::Invalid)?;
        let mut states = Vec::with_capacity(self.checkpoints.len());
        let run = self.manoeuvre.simulate_with(&schedule, |k, y| {
            if self.checkpoints.binary_search(&k).is_ok() {
                states.push((k, y.to_vec()));
            }
        })?;
        self.add_run_cost(&run, 1.0);
        let floor = self.decoupled(&run);
        Ok((run.signals.column(self.signal_column()), states, floor))
    }

    /// The signal at x, from the cache when x was the last point simulated.
    fn base(&self, x: &[f64]) -> Result<Vec<f64>, ObjectiveError> {
        self.check_dimension(x)?;
        if let Some(b) = self.cache.lock().expect("cache lock").as_ref() {
            if b.x == x {
                return Ok(b.signal.clone());
            }
        }
        let (signal, states, floor) = self.run_recorded(x)?;
        *self.cache.lock().expect("cache lock") = Some(BaseRun {
            x: x.to_vec(),
            signal: signal.clone(),
            states,
            floor,
        });
        Ok(signal)
    }

    fn check_dimension(&self, x: &[f64]) -> Result<(), ObjectiveError> {
        if x.len() != self.variables.dimension() {
            return Err(ObjectiveError::Dimension {
                expected: self.variables.dimension(),
                got: x.len(),
            });
        }
        Ok(())
    }

    /// Every criterion at x.
    pub fn evaluate_metrics(&self, x: &[f64]) -> Result<Metrics, ObjectiveError> {
        Ok(self.metrics(&self.base(x)?))
    }

    /// The Jacobian column of variable j by a forward difference restarted from t_{i−1}.
    fn column(&self, x: &[f64], j: usize, base: &BaseRun) -> Result<Vec<f64>, ObjectiveError> {
        let (lo, hi) = (
            self.variables.lower_bounds()[j],
            self.variables.upper_bounds()[j],
        );
        let mut h = self.settings.fd_step * (hi - lo);
        if x[j] + h > hi {
            h = -h;
        }
        let mut xp = x.to_vec();
        xp[j] += h;
        let schedule = self
            .variables
            .schedule(&xp)
            .map_err(ObjectiveError::Invalid)?;
        let start = self
            .manoeuvre
            .restart_step_at_or_before(self.variables.influence_start(j));
        let state = &base
            .states
            .iter()
            .find(|(k, _)| *k == start)
            .expect("checkpoint stored")
            .1;
        let run = self
            .manoeuvre
            .simulate_from(&schedule, start, state, |_, _| {})?;
        let steps = self.manoeuvre.grid.steps;
        self.add_run_cost(&run, (steps - start) as f64 / steps as f64);
        let perturbed = run.signals.column(self.signal_column());
        let mut column = vec![0.0; base.signal.len()];
        for (k, p) in perturbed.iter().enumerate() {
            column[start + k] = (p - base.signal[start + k]) / h;
        }
        Ok(column)
    }
}

impl Objective for SeatObjective<'_> {
    fn dimension(&self) -> usize {
        self.variables.dimension()
    }
    fn lower_bounds(&self) -> &[f64] {
        self.variables.lower_bounds()
    }
    fn upper_bounds(&self) -> &[f64] {
        self.variables.upper_bounds()
    }
    fn start(&self) -> Vec<f64> {
        self.variables.start()
    }
    fn variable_names(&self) -> Vec<String> {
        self.variables.names()
    }
    fn form(&self) -> CriterionForm {
        self.scoring.form(self.settings.criterion)
    }
    fn signal(&self, x: &[f64]) -> Result<SampledSignal, ObjectiveError> {
        Ok(self.scoring.sampled(self.base(x)?))
    }
    fn penalty_settings(&self) -> PenaltySettings {
        self.penalty
    }
    fn linearise(&self, x: &[f64]) -> Result<Linearisation, ObjectiveError> {
        let signal = self.base(x)?;
        let guard = self.cache.lock().expect("cache lock");
        let base = guard.as_ref().expect("base run cached");
        let columns: Vec<Vec<f64>> = (0..self.dimension())
            .into_par_iter()
            .map(|j| self.column(x, j, base))
            .collect::<Result<_, _>>()?;
        drop(guard);
        let jacobian = DMatrix::from_fn(signal.len(), columns.len(), |r, c| columns[c][r]);
        let extrema = self.scoring.extrema(&signal);
        Ok(Linearisation {
            signal,
            jacobian,
            weights: self.scoring.weights().to_vec(),
            extrema,
        })
    }
    fn cost(&self) -> Cost {
        *self.cost.lock().expect("cost lock")
    }
    /// The constant seats of a grid of [`CANDIDATE_LEVELS`] values per free parameter, from
    /// its lower to its upper bound (d1: the damping, d2: the stiffness, d3: both, levels²
    /// seats).
    fn candidates(&self) -> Vec<Vec<f64>> {
        let (lo, hi) = (self.lower_bounds(), self.upper_bounds());
        constant_seats(self.variables.set(), lo, hi, CANDIDATE_LEVELS)
    }
    /// The seat-decoupled model at `anchor` ([`DecoupledObjective`],
    /// docs/design.md#12-multi-fidelity-optimisation).
    fn low_fidelity(
        &self,
        anchor: &[f64],
    ) -> Option<Result<Box<dyn Objective + '_>, ObjectiveError>> {
        let model = DecoupledObjective::at(self, anchor)?;
        Some(model.map(|m| Box::new(m) as Box<dyn Objective + '_>))
    }
}

/// Values per free parameter of [`SeatObjective`]'s candidate constant seats.
pub const CANDIDATE_LEVELS: usize = 9;

/// The constant seats of a grid of `levels` (≥ 2) values per free parameter of `set`, from
/// its lower to its upper bound in the box [lo, hi] (each parameter's bounds taken from its
/// first node), the other parameter as the variables leave it: d1 and d2 give `levels`
/// points, d3 levels² (damping-major).
pub fn constant_seats(set: VariableSet, lo: &[f64], hi: &[f64], levels: usize) -> Vec<Vec<f64>> {
    let n = lo.len();
    let m = levels.max(2);
    let levels = |i: usize| -> Vec<f64> {
        (0..m)
            .map(|j| lo[i] + (hi[i] - lo[i]) * j as f64 / (m - 1) as f64)
            .collect()
    };
    match set {
        VariableSet::D1 | VariableSet::D2 => levels(0).into_iter().map(|v| vec![v; n]).collect(),
        VariableSet::D3 => {
            let half = n / 2;
            let stiffness = levels(half);
            levels(0)
                .into_iter()
                .flat_map(|d| {
                    stiffness
                        .iter()
                        .map(move |&c| [vec![d; half], vec![c; half]].concat())
                })
                .collect()
        }
    }
}
