//! Nelder–Mead (argmin's `NelderMead`; docs/design.md#9-optimisers) on the exponentially penalised
//! criterion (eq. 15) in variables scaled to [0, 1], from a simplex built at the start point.
//!
//! The argmin solver is stepped through argmin's `Solver` trait by our executor; its
//! convergence test (standard deviation of the simplex values) is set relative to the
//! criterion at the start point. A converged run is restarted from its best vertex with a
//! fresh simplex (`max_restarts`), the usual remedy for a simplex collapsed on a bound.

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
    /// Most restarts from the best vertex with a fresh simplex once a run has converged
    /// (a simplex that has collapsed against a penalty wall then recovers its dimension).
    /// A restart happens only if the previous run improved on its start by more than the
    /// tolerance. Default 5.
    pub max_restarts: usize,
}

impl Default for NelderMead {
    fn default() -> Self {
        NelderMead {
            initial_edge: 0.1,
            relative_sd_tolerance: 1e-10,
            max_restarts: 5,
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

    /// With at most `n` restarts (0 disables them).
    pub fn with_max_restarts(mut self, n: usize) -> Result<Self, OptimiseError> {
        self.max_restarts = n;
        Ok(self)
    }

    /// The initial simplex around scaled start `u0`: u0, then u0 + `sign`·edge along each
    /// axis (the other side where that would leave [0, 1]).
    fn simplex(&self, u0: &[f64], sign: f64) -> Vec<Vec<f64>> {
        let mut out = vec![u0.to_vec()];
        for j in 0..u0.len() {
            let mut v = u0.to_vec();
            let step = sign * self.initial_edge;
            v[j] += if (0.0..=1.0).contains(&(u0[j] + step)) {
                step
            } else {
                -step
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
            restarts: 0,
            run_start: f64::INFINITY,
        }))
    }
}

/// argmin's solver and state between iterations, and the restart bookkeeping.
struct NelderMeadState {
    settings: NelderMead,
    inner: Option<ArgminNelderMead<Vec<f64>, f64>>,
    state: Option<NmState>,
    restarts: usize,
    run_start: f64,
}

/// A method error as a termination of the run.
fn failed(e: argmin::core::Error) -> Halt {
    Halt::Stop(Termination::SolverFailed(e.to_string()))
}

impl NelderMeadState {
    /// Builds a fresh simplex at scaled `u` and initialises argmin's solver on it.
    fn start_run(&mut self, ev: &mut Evaluator<'_, '_>, u: &[f64]) -> Result<(), Halt> {
        // Restarts alternate the side of the simplex, so a collapsed one is rebuilt differently.
        let sign = if self.restarts.is_multiple_of(2) {
            1.0
        } else {
            -1.0
        };
        let mut inner = ArgminNelderMead::new(self.settings.simplex(u, sign));
        let mut problem = Problem::new(PenalisedScaled {
            ev: RefCell::new(&mut *ev),
        });
        let (mut state, _) = inner.init(&mut problem, NmState::new()).map_err(failed)?;
        drop(problem);
        state.update();
        let f0 = ev
            .start_criterion()
            .unwrap_or(1.0)
            .abs()
            .max(f64::MIN_POSITIVE);
        let tol = self.settings.relative_sd_tolerance * f0;
        self.inner = Some(inner.with_sd_tolerance(tol).map_err(failed)?);
        self.run_start = state.get_best_cost();
        self.state = Some(state);
        Ok(())
    }

    /// Restarts at the best vertex if the finished run improved on its start by more than
    /// the tolerance and restarts remain.
    fn restart(&mut self, ev: &mut Evaluator<'_, '_>, state: &NmState) -> Result<bool, Halt> {
        let f0 = ev.start_criterion().unwrap_or(1.0).abs();
        let gain = self.run_start - state.get_best_cost();
        let Some(best) = state.get_best_param().cloned() else {
            return Ok(false);
        };
        if self.restarts >= self.settings.max_restarts
            || gain.is_nan()
            || gain <= self.settings.relative_sd_tolerance * f0
        {
            return Ok(false);
        }
        self.restarts += 1;
        ev.note(format!(
            "Nelder-Mead restart {} at best vertex",
            self.restarts
        ));
        self.start_run(ev, &best)?;
        Ok(true)
    }
}

impl Solver for NelderMeadState {
    fn init(&mut self, ev: &mut Evaluator<'_, '_>) -> Result<(), Halt> {
        let u0 = ev.scaling().to_u(&ev.problem().start());
        self.start_run(ev, &u0)
    }

    fn next_iter(&mut self, ev: &mut Evaluator<'_, '_>) -> Result<Option<Termination>, Halt> {
        let (Some(inner), Some(state)) = (self.inner.as_mut(), self.state.take()) else {
            return Ok(Some(Termination::SolverFailed("not initialised".into())));
        };
        if let TerminationStatus::Terminated(r) =
            ArgminSolver::<PenalisedScaled<'_, '_, '_>, NmState>::terminate_internal(inner, &state)
        {
            if self.restart(ev, &state)? {
                return Ok(None);
            }
            return Ok(Some(termination_of(&r, "simplex values within tolerance")));
        }
        let mut problem = Problem::new(PenalisedScaled {
            ev: RefCell::new(&mut *ev),
        });
        let (mut state, _) = inner.next_iter(&mut problem, state).map_err(failed)?;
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
        let s = NelderMead::default().simplex(&[0.95, 0.2], 1.0);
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
