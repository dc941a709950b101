//! An objective wrapper that follows Ω_ref at the best feasible point after every call, so a
//! run's convergence can be shown in the common yardstick (best Ω_ref against CPU seconds)
//! whatever criterion it minimises. Ω_ref comes from the signal the call simulated anyway:
//! no extra simulation.

use std::sync::Mutex;

use crate::objective::{
    Cost, CriterionForm, Linearisation, Objective, ObjectiveError, SeatObjective,
};

/// After each objective call: Ω_ref at the best feasible point so far (None before one).
#[derive(Default)]
struct Track {
    best: Option<(f64, f64)>,
    trajectory: Vec<Option<f64>>,
}

/// Delegates to a [`SeatObjective`] and records the Ω_ref trajectory.
pub struct TrackedObjective<'a, 'm> {
    inner: &'a SeatObjective<'m>,
    track: Mutex<Track>,
}

impl<'a, 'm> TrackedObjective<'a, 'm> {
    /// Wraps `inner`.
    pub fn new(inner: &'a SeatObjective<'m>) -> Self {
        Self {
            inner,
            track: Mutex::new(Track::default()),
        }
    }

    /// Ω_ref at the best feasible point after each call, from the first feasible call on
    /// (aligned with the optimiser's history).
    pub fn omega_ref_trajectory(&self) -> Vec<f64> {
        self.track
            .lock()
            .expect("track lock")
            .trajectory
            .iter()
            .flatten()
            .copied()
            .collect()
    }

    fn feasible(&self, x: &[f64]) -> bool {
        let (lo, hi) = (self.lower_bounds(), self.upper_bounds());
        x.iter()
            .enumerate()
            .all(|(i, v)| *v >= lo[i] && *v <= hi[i])
    }

    fn note(&self, x: &[f64], value: Result<f64, &ObjectiveError>) {
        let mut t = self.track.lock().expect("track lock");
        if let Ok(v) = value {
            if v.is_finite() && self.feasible(x) && t.best.is_none_or(|(b, _)| v < b) {
                if let Ok(r) = self.inner.omega_ref(x) {
                    t.best = Some((v, r));
                }
            }
        }
        let entry = t.best.map(|(_, r)| r);
        t.trajectory.push(entry);
    }
}

impl Objective for TrackedObjective<'_, '_> {
    fn dimension(&self) -> usize {
        self.inner.dimension()
    }
    fn lower_bounds(&self) -> &[f64] {
        self.inner.lower_bounds()
    }
    fn upper_bounds(&self) -> &[f64] {
        self.inner.upper_bounds()
    }
    fn start(&self) -> Vec<f64> {
        self.inner.start()
    }
    fn variable_names(&self) -> Vec<String> {
        self.inner.variable_names()
    }
    fn form(&self) -> CriterionForm {
        self.inner.form()
    }
    fn value(&self, x: &[f64]) -> Result<f64, ObjectiveError> {
        let v = self.inner.value(x);
        self.note(x, v.as_ref().copied());
        v
    }
    fn penalised_value(&self, x: &[f64]) -> Result<f64, ObjectiveError> {
        let v = self.inner.penalised_value(x);
        self.note(x, v.as_ref().copied());
        v
    }
    fn signal(&self, x: &[f64]) -> Result<Vec<f64>, ObjectiveError> {
        self.inner.signal(x)
    }
    fn linearise(&self, x: &[f64]) -> Result<Linearisation, ObjectiveError> {
        let lin = self.inner.linearise(x);
        let v = lin
            .as_ref()
            .map(|l| self.form().evaluate(&l.signal, &l.weights, &l.extrema));
        self.note(x, v);
        lin
    }
    fn omega_ref(&self, x: &[f64]) -> Result<f64, ObjectiveError> {
        self.inner.omega_ref(x)
    }
    fn cost(&self) -> Cost {
        self.inner.cost()
    }
    fn low_fidelity(
        &self,
        anchor: &[f64],
    ) -> Option<Result<Box<dyn Objective + '_>, ObjectiveError>> {
        self.inner.low_fidelity(anchor)
    }
}
