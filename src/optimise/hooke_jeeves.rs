//! Hooke–Jeeves pattern search (the paper's method, §3; docs/design.md#9-optimisers): exploratory
//! moves per coordinate (+step, then −step) and pattern moves, in variables scaled to [0, 1], on
//! the exponentially penalised criterion (eq. 15).
//!
//! Inside the box the penalised value equals the criterion, so each feasible evaluation also
//! updates the best feasible point; nothing is evaluated twice for that. A point whose
//! simulation fails counts as infinitely bad.

use super::error::{positive, unit_open};
use super::{Evaluator, Halt, OptimiseError, Optimiser, Solver, Termination};

const NAME: &str = "Hooke-Jeeves";

/// Hooke–Jeeves settings (the method itself: it implements [`Optimiser`]).
#[derive(Clone, Debug, PartialEq)]
pub struct HookeJeeves {
    /// Initial step in scaled units (fraction of each variable's range). Default 0.1.
    pub initial_step: f64,
    /// Factor applied to the step after a failed exploration, in (0, 1). Default 0.5.
    pub reduction: f64,
    /// The search stops when the step falls below this (scaled units). Default 1e-3.
    pub min_step: f64,
}

impl Default for HookeJeeves {
    fn default() -> Self {
        HookeJeeves {
            initial_step: 0.1,
            reduction: 0.5,
            min_step: 1e-3,
        }
    }
}

impl HookeJeeves {
    /// Checks every setting.
    pub fn validate(&self) -> Result<(), OptimiseError> {
        positive(NAME, "initial_step", self.initial_step)?;
        unit_open(NAME, "reduction", self.reduction)?;
        positive(NAME, "min_step", self.min_step)
    }

    /// With initial step `step` (> 0, scaled units).
    pub fn with_initial_step(mut self, step: f64) -> Result<Self, OptimiseError> {
        positive(NAME, "initial_step", step)?;
        self.initial_step = step;
        Ok(self)
    }

    /// With step reduction factor `factor` in (0, 1).
    pub fn with_reduction(mut self, factor: f64) -> Result<Self, OptimiseError> {
        unit_open(NAME, "reduction", factor)?;
        self.reduction = factor;
        Ok(self)
    }

    /// With minimum step `step` (> 0, scaled units).
    pub fn with_min_step(mut self, step: f64) -> Result<Self, OptimiseError> {
        positive(NAME, "min_step", step)?;
        self.min_step = step;
        Ok(self)
    }
}

impl Optimiser for HookeJeeves {
    fn name(&self) -> &'static str {
        NAME
    }

    fn solver(&self) -> Result<Box<dyn Solver>, OptimiseError> {
        self.validate()?;
        Ok(Box::new(HookeJeevesState {
            settings: self.clone(),
            step: self.initial_step,
            base: Vec::new(),
            f_base: f64::INFINITY,
            pattern: None,
        }))
    }
}

/// The running search: base point, its value, the step, and a pending pattern point.
struct HookeJeevesState {
    settings: HookeJeeves,
    step: f64,
    base: Vec<f64>,
    f_base: f64,
    pattern: Option<(Vec<f64>, f64)>,
}

impl HookeJeevesState {
    /// Penalised value at scaled `u`; a failed simulation counts as +∞.
    fn eval(ev: &mut Evaluator<'_, '_>, u: &[f64]) -> Result<f64, Halt> {
        let x = ev.scaling().to_x(u);
        match ev.penalised(&x) {
            Err(h) if h.is_simulation_failure() => Ok(f64::INFINITY),
            other => other,
        }
    }

    /// Exploratory moves around `u` (value `f`): per coordinate try +step, then −step,
    /// keeping any improvement.
    fn explore(
        &self,
        ev: &mut Evaluator<'_, '_>,
        mut u: Vec<f64>,
        mut f: f64,
    ) -> Result<(Vec<f64>, f64), Halt> {
        for j in 0..u.len() {
            let old = u[j];
            for delta in [self.step, -self.step] {
                u[j] = old + delta;
                let trial = Self::eval(ev, &u)?;
                if trial < f {
                    f = trial;
                    break;
                }
                u[j] = old;
            }
        }
        Ok((u, f))
    }
}

impl Solver for HookeJeevesState {
    fn init(&mut self, ev: &mut Evaluator<'_, '_>) -> Result<(), Halt> {
        let start = ev.problem().start();
        self.base = ev.scaling().to_u(&start);
        self.f_base = ev.penalised(&ev.scaling().to_x(&self.base))?;
        Ok(())
    }

    /// One exploration (around the pending pattern point, else the base) and, on success,
    /// a pattern move; on failure the step is reduced.
    fn next_iter(&mut self, ev: &mut Evaluator<'_, '_>) -> Result<Option<Termination>, Halt> {
        let from_pattern = self.pattern.is_some();
        let (u0, f0) = self
            .pattern
            .take()
            .unwrap_or_else(|| (self.base.clone(), self.f_base));
        let (u, f) = self.explore(ev, u0, f0)?;
        if f < self.f_base {
            let next: Vec<f64> = u.iter().zip(&self.base).map(|(a, b)| 2.0 * a - b).collect();
            self.base = u;
            self.f_base = f;
            let f_next = Self::eval(ev, &next)?;
            self.pattern = Some((next, f_next));
        } else if !from_pattern {
            self.step *= self.settings.reduction;
            if self.step < self.settings.min_step {
                return Ok(Some(Termination::StepTolerance));
            }
        }
        Ok(None)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn settings_are_validated_with_names() {
        let e = HookeJeeves::default()
            .with_reduction(1.5)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("Hooke-Jeeves") && e.contains("reduction") && e.contains("1.5"),
            "{e}"
        );
        assert!(HookeJeeves::default().with_min_step(-1.0).is_err());
        let bad = HookeJeeves {
            initial_step: f64::NAN,
            ..HookeJeeves::default()
        };
        assert!(bad.solver().is_err());
    }
}
