//! Optimisers behind one trait, stepped by one executor loop (docs/design.md#9-optimisers).
//!
//! Every method is a state machine ([`Solver`]: `init`, then `next_iter` until it reports a
//! [`Termination`]) that sees the problem only through an [`Evaluator`], the counting
//! wrapper around the [`Objective`]. The [`Executor`] owns the loop: it checks the budget,
//! the interrupt flag and the iteration limit, steps the method, and builds the
//! [`RunRecord`]. Methods never print or time themselves; [`Observer`]s watch.
//!
//! Methods: [`HookeJeeves`] (the paper's), [`NelderMead`] and [`Lbfgs`] (argmin, stepped
//! through argmin's own `Solver` trait), [`Scp`] (sequential convex programming with
//! Clarabel) and [`MultiFidelity`] (a trust region on the problem's low-fidelity model).
//! All of them work in variables scaled to [0, 1] by the bounds. They are listed
//! once, with name, help and a constructor from settings, in [`REGISTRY`]; observers see
//! each objective call as an [`Evaluation`].
//!
//! ```no_run
//! # use seatopt::objective::Objective;
//! use seatopt::optimise::{Budget, HookeJeeves, Optimiser, ProgressObserver};
//! # fn demo(problem: &dyn Objective) -> Result<(), seatopt::optimise::OptimiseError> {
//! let method = HookeJeeves::default().with_min_step(1e-3)?;
//! let mut bar = ProgressObserver::new();
//! let record = method.run(problem, &Budget::simulations(500.0), &mut [&mut bar])?;
//! println!("{}: {} ({})", record.optimiser, record.criterion_best, record.termination);
//! # Ok(()) }
//! ```

mod argmin_bridge;
pub mod certificate;
pub(crate) mod conic_criteria;
mod corrected_model;
mod error;
mod evaluator;
mod executor;
pub mod gradient;
mod hooke_jeeves;
mod inner_newton;
mod lbfgs;
mod multi_fidelity;
mod nelder_mead;
mod observers;
pub(crate) mod peak_model;
mod record;
mod registry;
mod scaling;
mod scp;
pub(crate) mod scp_model;
pub mod trust_region;

pub use error::OptimiseError;
pub use evaluator::{Evaluator, Halt};
pub use executor::Executor;
pub use hooke_jeeves::HookeJeeves;
pub use lbfgs::Lbfgs;
pub use multi_fidelity::MultiFidelity;
pub use nelder_mead::NelderMead;
pub use observers::{
    Evaluation, LogObserver, Observer, ProgressObserver, TargetHit, TargetObserver,
};
pub use record::{Budget, HistoryPoint, RunRecord, Termination};
pub use registry::{OptimiserKind, OptimiserSettings, Registration, REGISTRY};
pub use scaling::Scaling;
pub use scp::Scp;

use crate::objective::Objective;

/// One method's state machine, stepped by the [`Executor`].
///
/// `init` makes the method's first evaluation (always at the start point, so every run has
/// a feasible point); each `next_iter` makes one iteration and returns `Some(reason)` when
/// the method has finished. A [`Halt::Stop`] returned from the evaluator should be passed on
/// with `?`.
pub trait Solver {
    /// Evaluates the start point and sets up the method.
    fn init(&mut self, ev: &mut Evaluator<'_, '_>) -> Result<(), Halt>;
    /// One iteration; `Ok(Some(reason))` when the method has finished.
    fn next_iter(&mut self, ev: &mut Evaluator<'_, '_>) -> Result<Option<Termination>, Halt>;
}

/// An optimisation method: a name, validated settings, and a fresh [`Solver`] per run.
pub trait Optimiser: Send + Sync {
    /// Short name for records and tables.
    fn name(&self) -> &'static str;
    /// Validates the settings and returns a fresh state machine.
    fn solver(&self) -> Result<Box<dyn Solver>, OptimiseError>;
    /// Runs the method on `problem` within `budget` (no interrupt flag, no iteration
    /// limit; use [`Executor`] for those).
    fn run(
        &self,
        problem: &dyn Objective,
        budget: &Budget,
        observers: &mut [&mut dyn Observer],
    ) -> Result<RunRecord, OptimiseError> {
        Executor::new(*budget).run(self, problem, observers)
    }
}
