//! L-BFGS with box constraints (argmin's `LBFGS` with a More–Thuente line search;
//! docs/design.md#9-optimisers) by the smooth reparametrisation x = lo + (hi − lo)(1 − cos z)/2,
//! unconstrained in z.
//!
//! Gradient by the exact chain rule: ∇_z Ω = (Jᵀ ∇_a Ω) ⊙ (hi − lo) sin z / 2, with J and a
//! from one `linearise` per point. Every z maps into the box, so the unpenalised criterion
//! is minimised and every evaluated point is feasible.
//!
//! At a bound sin z = 0 kills the gradient component for good, so the start is pulled
//! `bound_margin` (scaled units) inside the box before it is mapped to z; the first point
//! evaluated is then that slightly moved start.

use std::cell::RefCell;

use argmin::core::{IterState, Problem, Solver as ArgminSolver, State, TerminationStatus};
use argmin::solver::linesearch::MoreThuenteLineSearch;
use argmin::solver::quasinewton::LBFGS;

use super::argmin_bridge::{termination_of, u_to_z, Reparametrised, ZCache};
use super::error::{positive, unit_open};
use super::{Evaluator, Halt, OptimiseError, Optimiser, Solver, Termination};

const NAME: &str = "L-BFGS";

type LbState = IterState<Vec<f64>, Vec<f64>, (), (), (), f64>;
type Inner = LBFGS<MoreThuenteLineSearch<Vec<f64>, Vec<f64>, f64>, Vec<f64>, Vec<f64>, f64>;

/// L-BFGS settings (the method itself: it implements [`Optimiser`]).
#[derive(Clone, Debug, PartialEq)]
pub struct Lbfgs {
    /// Number of correction pairs kept (≥ 1). Default 7.
    pub memory: usize,
    /// Stop when ‖∇_z Ω‖ falls below this times |Ω(start)|. Default 1e-10.
    pub relative_gradient_tolerance: f64,
    /// Stop when an iteration changes Ω by less than this times the current |Ω|. Default 1e-12.
    pub relative_cost_tolerance: f64,
    /// The start is pulled this far (scaled units) inside the box, in (0, 0.5). Default 1e-6.
    pub bound_margin: f64,
    /// More–Thuente sufficient-decrease constant c1, 0 < c1 < c2. Default 1e-4.
    pub c1: f64,
    /// More–Thuente curvature constant c2, c1 < c2 < 1. Default 0.9.
    pub c2: f64,
}

impl Default for Lbfgs {
    fn default() -> Self {
        Lbfgs {
            memory: 7,
            relative_gradient_tolerance: 1e-10,
            relative_cost_tolerance: 1e-12,
            bound_margin: 1e-6,
            c1: 1e-4,
            c2: 0.9,
        }
    }
}

impl Lbfgs {
    /// Checks every setting.
    pub fn validate(&self) -> Result<(), OptimiseError> {
        if self.memory == 0 {
            return Err(OptimiseError::setting(NAME, "memory", 0, "must be >= 1"));
        }
        positive(
            NAME,
            "relative_gradient_tolerance",
            self.relative_gradient_tolerance,
        )?;
        positive(
            NAME,
            "relative_cost_tolerance",
            self.relative_cost_tolerance,
        )?;
        unit_open(NAME, "bound_margin", 2.0 * self.bound_margin).map_err(|_| {
            OptimiseError::setting(
                NAME,
                "bound_margin",
                self.bound_margin,
                "must lie in (0, 0.5)",
            )
        })?;
        unit_open(NAME, "c1", self.c1)?;
        if !(self.c2 > self.c1 && self.c2 < 1.0) {
            return Err(OptimiseError::setting(
                NAME,
                "c2",
                self.c2,
                "must lie in (c1, 1)",
            ));
        }
        Ok(())
    }

    /// With `m` ≥ 1 correction pairs.
    pub fn with_memory(mut self, m: usize) -> Result<Self, OptimiseError> {
        self.memory = m;
        self.validate().map(|()| self)
    }

    /// With relative gradient tolerance `tol` (> 0).
    pub fn with_relative_gradient_tolerance(mut self, tol: f64) -> Result<Self, OptimiseError> {
        self.relative_gradient_tolerance = tol;
        self.validate().map(|()| self)
    }

    /// With relative cost-change tolerance `tol` (> 0).
    pub fn with_relative_cost_tolerance(mut self, tol: f64) -> Result<Self, OptimiseError> {
        self.relative_cost_tolerance = tol;
        self.validate().map(|()| self)
    }

    /// With bound margin `margin` in (0, 0.5) (scaled units).
    pub fn with_bound_margin(mut self, margin: f64) -> Result<Self, OptimiseError> {
        self.bound_margin = margin;
        self.validate().map(|()| self)
    }

    /// With More–Thuente constants 0 < `c1` < `c2` < 1.
    pub fn with_line_search(mut self, c1: f64, c2: f64) -> Result<Self, OptimiseError> {
        self.c1 = c1;
        self.c2 = c2;
        self.validate().map(|()| self)
    }

    /// argmin's L-BFGS; its own tolerance tests are disabled (set to 0) because ours are
    /// relative (see `converged`).
    fn inner(&self) -> Result<Inner, argmin::core::Error> {
        let ls = MoreThuenteLineSearch::new().with_c(self.c1, self.c2)?;
        LBFGS::new(ls, self.memory)
            .with_tolerance_grad(0.0)?
            .with_tolerance_cost(0.0)
    }
}

impl Optimiser for Lbfgs {
    fn name(&self) -> &'static str {
        NAME
    }

    fn solver(&self) -> Result<Box<dyn Solver>, OptimiseError> {
        self.validate()?;
        Ok(Box::new(LbfgsState {
            settings: self.clone(),
            inner: None,
            state: None,
            cache: None,
            f0: 0.0,
        }))
    }
}

/// argmin's solver, its state and the last linearisation between iterations.
struct LbfgsState {
    settings: Lbfgs,
    inner: Option<Inner>,
    state: Option<LbState>,
    cache: Option<ZCache>,
    /// |Ω| at the (moved) start.
    f0: f64,
}

impl LbfgsState {
    /// Our convergence tests on argmin's state: gradient norm relative to |Ω(start)|, cost
    /// change of the last iteration relative to the current |Ω|.
    fn converged(&self, state: &LbState) -> Option<Termination> {
        let g = state.get_gradient()?;
        let norm = g.iter().map(|v| v * v).sum::<f64>().sqrt();
        if norm <= self.settings.relative_gradient_tolerance * self.f0 {
            return Some(Termination::Converged(
                "gradient norm below tolerance".into(),
            ));
        }
        let (f, previous) = (state.get_cost(), state.get_prev_cost());
        if (previous - f).abs() <= self.settings.relative_cost_tolerance * f.abs() {
            return Some(Termination::Converged(
                "relative cost change below tolerance".into(),
            ));
        }
        None
    }
}

/// A method error as a termination of the run.
fn failed(e: argmin::core::Error) -> Halt {
    Halt::Stop(Termination::SolverFailed(e.to_string()))
}

impl Solver for LbfgsState {
    fn init(&mut self, ev: &mut Evaluator<'_, '_>) -> Result<(), Halt> {
        let m = self.settings.bound_margin;
        let u0: Vec<f64> = ev.scaling().to_u(&ev.problem().start());
        let z0 = u_to_z(&u0.iter().map(|u| u.clamp(m, 1.0 - m)).collect::<Vec<_>>());
        let bridge = Reparametrised {
            ev: RefCell::new(&mut *ev),
            cache: RefCell::new(&mut self.cache),
        };
        let f0 = match bridge.at(&z0) {
            Ok((f0, _)) => f0,
            Err(e) => return Err(take_halt(bridge, e)),
        };
        self.f0 = f0.abs();
        let mut inner = self.settings.inner().map_err(failed)?;
        // Only the parameter goes into the state: argmin's init asks for cost and gradient,
        // which the cache answers without a second linearisation. (Passing the cost in
        // would make argmin's previous cost equal to it and trip its cost-change test.)
        let state = LbState::new().param(z0);
        let (mut state, _) = inner
            .init(&mut Problem::new(bridge), state)
            .map_err(failed)?;
        state.update();
        self.inner = Some(inner);
        self.state = Some(state);
        Ok(())
    }

    fn next_iter(&mut self, ev: &mut Evaluator<'_, '_>) -> Result<Option<Termination>, Halt> {
        let Some(state) = self.state.take() else {
            return Ok(Some(Termination::SolverFailed("not initialised".into())));
        };
        if let Some(t) = self.converged(&state) {
            return Ok(Some(t));
        }
        let Some(inner) = self.inner.as_mut() else {
            return Ok(Some(Termination::SolverFailed("not initialised".into())));
        };
        if let TerminationStatus::Terminated(r) =
            ArgminSolver::<Reparametrised<'_, '_, '_>, LbState>::terminate_internal(inner, &state)
        {
            return Ok(Some(termination_of(
                &r,
                "gradient or cost change within tolerance",
            )));
        }
        let bridge = Reparametrised {
            ev: RefCell::new(&mut *ev),
            cache: RefCell::new(&mut self.cache),
        };
        let (mut state, _) = inner
            .next_iter(&mut Problem::new(bridge), state)
            .map_err(failed)?;
        state.update();
        state.increment_iter();
        if let TerminationStatus::Terminated(r) = state.get_termination_status() {
            return Ok(Some(termination_of(
                r,
                "gradient or cost change within tolerance",
            )));
        }
        self.state = Some(state);
        Ok(None)
    }
}

/// The halt behind a bridge error: the run's stop reason, else a method failure (an
/// objective failure has been recorded in the evaluator by the bridge).
fn take_halt(bridge: Reparametrised<'_, '_, '_>, e: argmin::core::Error) -> Halt {
    let ev = bridge.ev.into_inner();
    match ev.must_stop() {
        Some(t) => Halt::Stop(t),
        None => failed(e),
    }
}
