//! The one loop that runs every method (docs/design.md#9-optimisers): validate, init, step until
//! the method, the budget, the iteration limit or the interrupt flag ends the run, then build the
//! [`RunRecord`].

use std::sync::atomic::AtomicBool;
use std::sync::Arc;

use super::evaluator::EvaluatorParts;
use super::record::delta_percent;
use super::{
    Budget, Evaluator, Halt, Observer, OptimiseError, Optimiser, RunRecord, Scaling, Solver,
    Termination,
};
use crate::objective::Objective;

/// Runs optimisers: budget, optional interrupt flag and optional iteration limit.
#[derive(Clone, Debug, Default)]
pub struct Executor {
    budget: Budget,
    interrupt: Option<Arc<AtomicBool>>,
    max_iterations: Option<usize>,
}

impl Executor {
    /// An executor with `budget`, no interrupt flag and no iteration limit.
    pub fn new(budget: Budget) -> Self {
        Executor {
            budget,
            ..Executor::default()
        }
    }

    /// Ends runs with [`Termination::Interrupted`] once `flag` is raised (checked before
    /// every objective call after the first, and between iterations).
    pub fn with_interrupt(mut self, flag: Arc<AtomicBool>) -> Self {
        self.interrupt = Some(flag);
        self
    }

    /// Ends runs with [`Termination::MaxIterations`] after `n` ≥ 1 iterations.
    pub fn with_max_iterations(mut self, n: usize) -> Result<Self, OptimiseError> {
        if n == 0 {
            return Err(OptimiseError::setting(
                "executor",
                "max_iterations",
                n,
                "must be >= 1",
            ));
        }
        self.max_iterations = Some(n);
        Ok(self)
    }

    /// Runs `optimiser` on `problem`, telling `observers`.
    ///
    /// Ω_ref before and after are evaluated outside the run's counted cost.
    pub fn run<O: Optimiser + ?Sized>(
        &self,
        optimiser: &O,
        problem: &dyn Objective,
        observers: &mut [&mut dyn Observer],
    ) -> Result<RunRecord, OptimiseError> {
        self.budget.validate()?;
        let scaling = check_problem(problem)?;
        let mut solver = optimiser.solver()?;
        let omega_ref_before = problem.omega_ref(&problem.start())?;
        for o in observers.iter_mut() {
            o.on_start(optimiser.name(), &self.budget);
        }
        let interrupt = self.interrupt.clone();
        let mut ev = Evaluator::new(problem, scaling, self.budget, interrupt, observers);
        let (termination, iterations) = self.drive(solver.as_mut(), &mut ev)?;
        let parts = ev.into_parts();
        let record = build_record(
            optimiser.name(),
            problem,
            parts,
            omega_ref_before,
            termination,
            iterations,
        )?;
        for o in observers.iter_mut() {
            o.on_finish(&record);
        }
        Ok(record)
    }

    /// The loop: init, then step until something ends the run.
    fn drive(
        &self,
        solver: &mut dyn Solver,
        ev: &mut Evaluator<'_, '_>,
    ) -> Result<(Termination, usize), OptimiseError> {
        let mut iterations = 0;
        let mut outcome = solver.init(ev).map(|()| None);
        loop {
            if let Some(t) = settle(outcome, ev)? {
                return Ok((t, iterations));
            }
            if self.max_iterations.is_some_and(|m| iterations >= m) {
                return Ok((Termination::MaxIterations, iterations));
            }
            outcome = solver.next_iter(ev);
            iterations += 1;
        }
    }
}

/// Decides whether the run ends after a step: an objective failure first, then a budget or
/// interrupt stop, then the method's own reason.
fn settle(
    outcome: Result<Option<Termination>, Halt>,
    ev: &mut Evaluator<'_, '_>,
) -> Result<Option<Termination>, OptimiseError> {
    let outcome = match ev.take_failure() {
        Some(e) => Err(Halt::Objective(e)),
        None => outcome,
    };
    match outcome {
        Err(Halt::Objective(e)) => {
            if ev.best().is_none() {
                Err(OptimiseError::Objective(e))
            } else {
                Ok(Some(Termination::ObjectiveFailed(e.to_string())))
            }
        }
        Err(Halt::Stop(t)) => Ok(Some(t)),
        Ok(own) => Ok(ev.must_stop().or(own)),
    }
}

/// Validates the problem's bounds and start point.
fn check_problem(problem: &dyn Objective) -> Result<Scaling, OptimiseError> {
    let n = problem.dimension();
    let scaling = Scaling::new(problem.lower_bounds(), problem.upper_bounds())?;
    if scaling.dimension() != n {
        return Err(OptimiseError::InvalidProblem(format!(
            "dimension {n} but {} bounds",
            scaling.dimension()
        )));
    }
    let start = problem.start();
    if start.len() != n {
        return Err(OptimiseError::InvalidProblem(format!(
            "start point has {} values, the problem has {n} variables",
            start.len()
        )));
    }
    if let Some(j) = (0..n).find(|&j| !scaling.feasible_component(j, start[j])) {
        return Err(OptimiseError::InvalidProblem(format!(
            "start point: variable {} = {} is outside [{}, {}]",
            problem.variable_names().get(j).cloned().unwrap_or_default(),
            start[j],
            scaling.lower()[j],
            scaling.upper()[j]
        )));
    }
    Ok(scaling)
}

/// The record of a finished run; Ω_ref at the best point is evaluated here, uncounted.
fn build_record(
    name: &str,
    problem: &dyn Objective,
    parts: EvaluatorParts,
    omega_ref_before: f64,
    termination: Termination,
    iterations: usize,
) -> Result<RunRecord, OptimiseError> {
    let Some((x_best, criterion_best)) = parts.best else {
        return Err(OptimiseError::InvalidProblem(
            "no feasible point with a finite criterion was evaluated".into(),
        ));
    };
    let omega_ref_after = problem.omega_ref(&x_best)?;
    Ok(RunRecord {
        optimiser: name.to_string(),
        criterion_best,
        criterion_start: parts.start_criterion.unwrap_or(criterion_best),
        omega_ref_before,
        omega_ref_after,
        delta_percent: delta_percent(omega_ref_before, omega_ref_after),
        evaluations: parts.simulations,
        cpu_seconds: parts.cpu_seconds,
        iterations,
        termination,
        notes: parts.notes,
        history: parts.history,
        x_best,
    })
}
