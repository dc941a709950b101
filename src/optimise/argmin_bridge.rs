//! The bridge between argmin solvers and the [`Evaluator`] (docs/design.md#9-optimisers): argmin's
//! `CostFunction`/`Gradient` on scaled (Nelder–Mead) or reparametrised (L-BFGS) variables,
//! and the mapping of argmin's termination reasons. The argmin solvers are stepped through
//! argmin's own `Solver` trait by our executor, so history and budget stay in one place.

use std::cell::RefCell;

use argmin::core::{CostFunction, Error, Gradient, TerminationReason};

use super::gradient::criterion_gradient;
use super::{Evaluator, Halt, Termination};

/// Penalised criterion on scaled variables u, for Nelder–Mead.
///
/// Never returns `Err` (argmin's Nelder–Mead unwraps costs in `init`): a stopped run, a
/// failed simulation or an objective error give +∞, and the executor reads the stop or the
/// failure from the evaluator after the step.
pub(crate) struct PenalisedScaled<'e, 'a, 'o> {
    pub ev: RefCell<&'e mut Evaluator<'a, 'o>>,
}

impl CostFunction for PenalisedScaled<'_, '_, '_> {
    type Param = Vec<f64>;
    type Output = f64;

    fn cost(&self, u: &Vec<f64>) -> Result<f64, Error> {
        let mut ev = self.ev.borrow_mut();
        let x = ev.scaling().to_x(u);
        match ev.penalised(&x) {
            Ok(v) if v.is_nan() => Ok(f64::INFINITY),
            Ok(v) => Ok(v),
            Err(Halt::Objective(e))
                if !matches!(e, crate::objective::ObjectiveError::Simulation(_)) =>
            {
                ev.set_failure(e);
                Ok(f64::INFINITY)
            }
            Err(_) => Ok(f64::INFINITY),
        }
    }
}

/// The smooth box reparametrisation x = lo + (hi − lo)(1 − cos z)/2 (docs/design.md#9-optimisers).
pub(crate) fn z_to_u(z: &[f64]) -> Vec<f64> {
    z.iter().map(|z| 0.5 * (1.0 - z.cos())).collect()
}

/// z with (1 − cos z)/2 = u for u in [0, 1] (z in [0, π]).
pub(crate) fn u_to_z(u: &[f64]) -> Vec<f64> {
    u.iter()
        .map(|u| (1.0 - 2.0 * u).clamp(-1.0, 1.0).acos())
        .collect()
}

/// Criterion and its gradient with respect to z at the last linearised point.
pub(crate) struct ZCache {
    z: Vec<f64>,
    value: f64,
    gradient: Vec<f64>,
}

/// Unpenalised criterion on the reparametrised variables z, for L-BFGS; value and gradient
/// come from one `linearise` per point (cached for the gradient call that follows).
///
/// A stopped run returns `Err` (argmin's line search then ends the iteration); an objective
/// error is also recorded in the evaluator, so the run ends with it.
pub(crate) struct Reparametrised<'e, 'a, 'o> {
    pub ev: RefCell<&'e mut Evaluator<'a, 'o>>,
    pub cache: RefCell<&'e mut Option<ZCache>>,
}

impl Reparametrised<'_, '_, '_> {
    /// Value and z-gradient at `z`, from the cache or one linearisation.
    pub fn at(&self, z: &[f64]) -> Result<(f64, Vec<f64>), Error> {
        if let Some(c) = self.cache.borrow().as_ref().filter(|c| c.z == z) {
            return Ok((c.value, c.gradient.clone()));
        }
        let mut ev = self.ev.borrow_mut();
        let x = ev.scaling().to_x(&z_to_u(z));
        let (lin, value) = match ev.linearise(&x) {
            Ok(r) => r,
            Err(Halt::Stop(t)) => return Err(Error::msg(t.text())),
            Err(Halt::Objective(e)) => {
                let text = e.to_string();
                ev.set_failure(e);
                return Err(Error::msg(text));
            }
        };
        let gx = criterion_gradient(&ev.problem().form(), &lin);
        let widths = ev.scaling().widths();
        let gradient: Vec<f64> = (0..z.len())
            .map(|j| gx[j] * widths[j] * 0.5 * z[j].sin())
            .collect();
        **self.cache.borrow_mut() = Some(ZCache {
            z: z.to_vec(),
            value,
            gradient: gradient.clone(),
        });
        Ok((value, gradient))
    }
}

impl CostFunction for Reparametrised<'_, '_, '_> {
    type Param = Vec<f64>;
    type Output = f64;

    fn cost(&self, z: &Vec<f64>) -> Result<f64, Error> {
        self.at(z).map(|(v, _)| v)
    }
}

impl Gradient for Reparametrised<'_, '_, '_> {
    type Param = Vec<f64>;
    type Gradient = Vec<f64>;

    fn gradient(&self, z: &Vec<f64>) -> Result<Vec<f64>, Error> {
        self.at(z).map(|(_, g)| g)
    }
}

/// Our termination for an argmin termination reason.
pub(crate) fn termination_of(reason: &TerminationReason, converged: &str) -> Termination {
    match reason {
        TerminationReason::SolverConverged => Termination::Converged(converged.to_string()),
        TerminationReason::TargetCostReached => {
            Termination::Converged("target cost reached".into())
        }
        TerminationReason::MaxItersReached => Termination::MaxIterations,
        TerminationReason::Interrupt => Termination::Interrupted,
        TerminationReason::Timeout => Termination::CpuBudgetSpent,
        TerminationReason::SolverExit(s) => Termination::SolverFailed(s.clone()),
    }
}
