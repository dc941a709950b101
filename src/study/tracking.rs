//! An observer that follows Ω_ref (paper eq. 22) at the best feasible point after every history
//! point of a run, so that a run's convergence can be shown in the common yardstick (best Ω_ref
//! against CPU seconds, docs/design.md#10-outputs) whatever criterion it minimises. The best point
//! is the one just evaluated, whose signal the objective still holds: no extra simulation.

use crate::objective::Objective;
use crate::optimise::{Evaluation, Observer};

/// Ω_ref at the best feasible point, one value per history point of the run.
pub struct OmegaRefTracker<'a> {
    objective: &'a dyn Objective,
    best: Option<f64>,
    trajectory: Vec<f64>,
}

impl<'a> OmegaRefTracker<'a> {
    /// Follows Ω_ref of `objective` (the problem the run optimises).
    pub fn new(objective: &'a dyn Objective) -> Self {
        Self {
            objective,
            best: None,
            trajectory: Vec::new(),
        }
    }

    /// Ω_ref at the best point after each history point (aligned with the run's history).
    pub fn trajectory(&self) -> &[f64] {
        &self.trajectory
    }

    /// The trajectory, taking it out of the tracker.
    pub fn into_trajectory(self) -> Vec<f64> {
        self.trajectory
    }
}

impl Observer for OmegaRefTracker<'_> {
    fn on_evaluation(&mut self, event: &Evaluation<'_>) {
        if event.improved {
            if let Some(x) = event.best_x() {
                self.best = self.objective.omega_ref(x).ok().or(self.best);
            }
        }
        if event.history.is_some() {
            self.trajectory.push(self.best.unwrap_or(f64::NAN));
        }
    }
}
