//! The low-fidelity seat objective (docs/design.md#12-multi-fidelity-optimisation): the same
//! decision variables, criterion and bounds as [`SeatObjective`], with the signal from the 1-DOF
//! seat on the cabin-floor motion recorded by a full run at an anchor point ([`DecoupledSeat`]),
//! plus the zeroth-order correction a_full(anchor) − a_decoupled(anchor), so that both signals
//! agree at the anchor.
//!
//! Cost: each decoupled run adds its measured CPU seconds and [`LOW_FIDELITY_COST`] times the
//! fraction of t_e it covers in simulation-equivalents, to this model's cost and to the
//! parent's, so a budget on the parent sees every low-fidelity run too. The Jacobian is by
//! forward differences restarted at t_{i−1}, as the parent's (docs/design.md#9-optimisers).

use std::sync::Mutex;

use nalgebra::DMatrix;

use super::penalty::PenaltySettings;
use super::problem::{
    Cost, CriterionForm, Linearisation, Objective, ObjectiveError, SampledSignal,
};
use super::seat::SeatObjective;
use crate::simulation::decoupled_seat::{DecoupledRun, DecoupledSeat, SeatOutput};
use crate::simulation::seat::SeatSchedule;

/// Simulation-equivalents charged for one decoupled 3 s run: fixed, so that budgets stay
/// deterministic, and above the measured CPU ratio (227 µs against 81.6 ms for a full run in
/// the same process on the loaded 2-core development machine, 2.8e-3; see README).
pub const LOW_FIDELITY_COST: f64 = 5e-3;

/// The decoupled seat objective at one anchor (see the module docs).
pub struct DecoupledObjective<'p> {
    parent: &'p SeatObjective<'p>,
    seat: DecoupledSeat,
    output: SeatOutput,
    anchor: Vec<f64>,
    correction: Vec<f64>,
    cost: Mutex<Cost>,
    cache: Mutex<Option<(Vec<f64>, DecoupledRun)>>,
}

impl<'p> DecoupledObjective<'p> {
    /// The model at `anchor`: one full run there (or the parent's cached one) records the
    /// floor motion; `None` when the parent's seat cannot be decoupled.
    pub fn at(
        parent: &'p SeatObjective<'p>,
        anchor: &[f64],
    ) -> Option<Result<DecoupledObjective<'p>, ObjectiveError>> {
        let (full, floor) = match parent.floor_at(anchor) {
            Ok(pair) => pair,
            Err(e) => return Some(Err(e)),
        };
        let mut model = DecoupledObjective {
            parent,
            seat: floor?,
            output: parent.seat_output(),
            anchor: anchor.to_vec(),
            correction: vec![0.0; full.len()],
            cost: Mutex::new(Cost::default()),
            cache: Mutex::new(None),
        };
        Some(model.uncorrected(anchor).map(|low| {
            for (c, (f, l)) in model.correction.iter_mut().zip(full.iter().zip(&low)) {
                *c = f - l;
            }
            model
        }))
    }

    /// The recorded floor model.
    pub fn seat(&self) -> &DecoupledSeat {
        &self.seat
    }

    /// The zeroth-order correction a_full(anchor) − a_decoupled(anchor), per sample.
    pub fn correction(&self) -> &[f64] {
        &self.correction
    }

    fn schedule(&self, x: &[f64]) -> Result<SeatSchedule, ObjectiveError> {
        if x.len() != self.dimension() {
            return Err(ObjectiveError::Dimension {
                expected: self.dimension(),
                got: x.len(),
            });
        }
        self.parent
            .variables()
            .schedule(x)
            .map_err(ObjectiveError::Invalid)
    }

    /// One decoupled run from step `start`, its cost counted.
    fn run(&self, schedule: &SeatSchedule, start: usize, s0: [f64; 2]) -> DecoupledRun {
        let cpu = cpu_time::ThreadTime::now();
        let run = self.seat.simulate(schedule, self.output, start, s0);
        let steps = self.seat.grid.steps;
        let fraction = LOW_FIDELITY_COST * (steps - start.min(steps)) as f64 / steps as f64;
        let seconds = cpu.elapsed().as_secs_f64();
        let mut c = self.cost.lock().expect("cost lock");
        c.simulation_equivalents += fraction;
        c.cpu_seconds += seconds;
        self.parent.add_cost(seconds, fraction);
        run
    }

    /// The decoupled signal at x without the correction, from the cache at the last x.
    fn uncorrected(&self, x: &[f64]) -> Result<Vec<f64>, ObjectiveError> {
        let schedule = self.schedule(x)?;
        if let Some((cx, run)) = self.cache.lock().expect("cache lock").as_ref() {
            if cx == x {
                return Ok(run.signal.clone());
            }
        }
        let run = self.run(&schedule, 0, self.seat.initial);
        let signal = run.signal.clone();
        *self.cache.lock().expect("cache lock") = Some((x.to_vec(), run));
        Ok(signal)
    }

    /// The corrected decoupled signal at x.
    fn corrected(&self, x: &[f64]) -> Result<Vec<f64>, ObjectiveError> {
        let mut a = self.uncorrected(x)?;
        a.iter_mut()
            .zip(&self.correction)
            .for_each(|(a, c)| *a += c);
        Ok(a)
    }

    /// The Jacobian column of variable j by a forward difference restarted at t_{i−1}.
    fn column(&self, x: &[f64], j: usize, base: &DecoupledRun) -> Result<Vec<f64>, ObjectiveError> {
        let (lo, hi) = (self.lower_bounds()[j], self.upper_bounds()[j]);
        let mut h = self.parent.settings().fd_step * (hi - lo);
        if x[j] + h > hi {
            h = -h;
        }
        let mut xp = x.to_vec();
        xp[j] += h;
        let variables = self.parent.variables();
        let start = self
            .seat
            .grid
            .step_at_or_before(variables.influence_start(j));
        let run = self.run(&self.schedule(&xp)?, start, base.states[start]);
        let mut column = vec![0.0; base.signal.len()];
        for (k, p) in run.signal.iter().enumerate() {
            column[start + k] = (p - base.signal[start + k]) / h;
        }
        Ok(column)
    }
}

impl Objective for DecoupledObjective<'_> {
    fn dimension(&self) -> usize {
        self.parent.dimension()
    }
    fn lower_bounds(&self) -> &[f64] {
        self.parent.lower_bounds()
    }
    fn upper_bounds(&self) -> &[f64] {
        self.parent.upper_bounds()
    }
    /// The anchor.
    fn start(&self) -> Vec<f64> {
        self.anchor.clone()
    }
    fn variable_names(&self) -> Vec<String> {
        self.parent.variable_names()
    }
    fn form(&self) -> CriterionForm {
        self.parent.form()
    }
    fn signal(&self, x: &[f64]) -> Result<SampledSignal, ObjectiveError> {
        Ok(self.parent.scoring().sampled(self.corrected(x)?))
    }
    fn penalty_settings(&self) -> PenaltySettings {
        self.parent.penalty_settings()
    }
    fn linearise(&self, x: &[f64]) -> Result<Linearisation, ObjectiveError> {
        let signal = self.corrected(x)?;
        let base = match self.cache.lock().expect("cache lock").as_ref() {
            Some((_, run)) => run.clone(),
            None => return Err(ObjectiveError::Invalid("no base run cached".into())),
        };
        let columns: Vec<Vec<f64>> = (0..self.dimension())
            .map(|j| self.column(x, j, &base))
            .collect::<Result<_, _>>()?;
        let jacobian = DMatrix::from_fn(signal.len(), columns.len(), |r, c| columns[c][r]);
        let scoring = self.parent.scoring();
        Ok(Linearisation {
            extrema: scoring.extrema(&signal),
            signal,
            jacobian,
            weights: scoring.weights().to_vec(),
        })
    }
    /// This model's own cost (also counted in the parent's).
    fn cost(&self) -> Cost {
        *self.cost.lock().expect("cost lock")
    }
}
