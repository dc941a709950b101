//! Nelder–Mead (argmin's `NelderMead`; DESIGN §9) on the exponentially penalised criterion
//! (eq. 15) in variables scaled to [0, 1], from a simplex built at the start point.
//!
//! The argmin solver is stepped through argmin's `Solver` trait by our executor; its
//! convergence test (standard deviation of the simplex values) is set relative to the
//! criterion at the start point.

use std::cell::RefCell;

use argmin::core::{IterState, Problem, Solver as ArgminSolver, State, TerminationStatus};
use argmin::solver::neldermead::NelderMead as ArgminNelderMead;

use super::argmin_bridge::{termination_of, PenalisedScaled};
use super::error::{positive, unit_open};
use super::{Evaluator, Halt, OptimiseError, Optimiser, Solver, Termination};

const NAME: &str = "Nelder-Mead";

type NmState = IterState<Vec<f64>, (), (), (), (), f64>;

/// Nelder–Mead settings (the method itself: it implements [`Optimiser`]).
#[derive(Clone, Debug, PartialEq)]
pub struct NelderMead {
    /// Edge of the initial simplex along each scaled axis; a vertex that would leave [0, 1]
    /// is placed on the other side of the start. In (0, 1). Default 0.1.
    pub initial_edge: f64,
    /// Stop when the standard deviation of the simplex values falls below this times
    /// |Ω(start)| (argmin's `sd_tolerance`, made relative). Default 1e-10.
    pub relative_sd_tolerance: f64,
}

impl Default for NelderMead {
    fn default() -> Self {
        NelderMead {
            initial_edge: 0.1,
            relative_sd_tolerance: 1e-10,
        }
    }
}

impl NelderMead {
    /// Checks every setting.
    pub fn validate(&self) -> Result<(), OptimiseError> {
        unit_open(NAME, "initial_edge", self.initial_edge)?;
        positive(NAME, "relative_sd_tolerance", self.relative_sd_tolerance)
    }

    /// With initial simplex edge `edge` in (0, 1) (scaled units).
    pub fn with_initial_edge(mut self, edge: f64) -> Result<Self, OptimiseError> {
        unit_open(NAME, "initial_edge", edge)?;
        self.initial_edge = edge;
        Ok(self)
    }

    /// With relative simplex-value tolerance `tol` (> 0).
    pub fn with_relative_sd_tolerance(mut self, tol: f64) -> Result<Self, OptimiseError> {
        positive(NAME, "relative_sd_tolerance", tol)?;
        self.relative_sd_tolerance = tol;
        Ok(self)
    }

    /// The initial simplex around scaled start `u0`: u0, then u0 ± edge along each axis
    /// (− where + would leave [0, 1]).
    fn simplex(&self, u0: &[f64]) -> Vec<Vec<f64>> {
        let mut out = vec![u0.to_vec()];
        for j in 0..u0.len() {
            let mut v = u0.to_vec();
            v[j] += if u0[j] + self.initial_edge <= 1.0 {
                self.initial_edge
            } else {
                -self.initial_edge
            };
            out.push(v);
        }
        out
    }
}

impl Optimiser for NelderMead {
    fn name(&self) -> &'static str {
        NAME
    }

    fn solver(&self) -> Result<Box<dyn Solver>, OptimiseError> {
        self.validate()?;
        Ok(Box::new(NelderMeadState {
            settings: self.clone(),
            inner: None,
            state: None,
        }))
    }
}

/// argmin's solver and state between iterations.
struct NelderMeadState {
    settings: NelderMead,
    inner: Option<ArgminNelderMead<Vec<f64>, f64>>,
    state: Option<NmState>,
}

impl Solver for NelderMeadState {
    fn init(&mut self, ev: &mut Evaluator<'_, '_>) -> Result<(), Halt> {
        let u0 = ev.scaling().to_u(&ev.problem().start());
        let mut inner = ArgminNelderMead::new(self.settings.simplex(&u0));
        let mut problem = Problem::new(PenalisedScaled {
            ev: RefCell::new(&mut *ev),
        });
        let (mut state, _) = inner
            .init(&mut problem, NmState::new())
            .map_err(|e| Halt::Stop(Termination::SolverFailed(e.to_string())))?;
        drop(problem);
        state.update();
        let f0 = ev
            .start_criterion()
            .unwrap_or(1.0)
            .abs()
            .max(f64::MIN_POSITIVE);
        let tol = self.settings.relative_sd_tolerance * f0;
        let inner = inner
            .with_sd_tolerance(tol)
            .map_err(|e| Halt::Stop(Termination::SolverFailed(e.to_string())))?;
        self.inner = Some(inner);
        self.state = Some(state);
        Ok(())
    }

    fn next_iter(&mut self, ev: &mut Evaluator<'_, '_>) -> Result<Option<Termination>, Halt> {
        let (Some(inner), Some(state)) = (self.inner.as_mut(), self.state.take()) else {
            return Ok(Some(Termination::SolverFailed("not initialised".into())));
        };
        if let TerminationStatus::Terminated(r) =
            ArgminSolver::<PenalisedScaled<'_, '_, '_>, NmState>::terminate_internal(inner, &state)
        {
            return Ok(Some(termination_of(&r, "simplex values within tolerance")));
        }
        let mut problem = Problem::new(PenalisedScaled {
            ev: RefCell::new(&mut *ev),
        });
        let (mut state, _) = inner
            .next_iter(&mut problem, state)
            .map_err(|e| Halt::Stop(Termination::SolverFailed(e.to_string())))?;
        state.update();
        state.increment_iter();
        self.state = Some(state);
        Ok(None)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn simplex_steps_inward_at_the_upper_bound() {
        let s = NelderMead::default().simplex(&[0.95, 0.2]);
        assert_eq!(s.len(), 3);
        assert!((s[1][0] - 0.85).abs() < 1e-12 && s[1][1] == 0.2);
        assert!((s[2][1] - 0.3).abs() < 1e-12 && s[2][0] == 0.95);
    }

    #[test]
    fn settings_are_validated_with_names() {
        let e = NelderMead::default()
            .with_initial_edge(0.0)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("Nelder-Mead") && e.contains("initial_edge"),
            "{e}"
        );
    }
}
