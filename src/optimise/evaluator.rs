//! The counting wrapper around an [`Objective`] (docs/design.md#9-optimisers): every objective call
//! of a run goes through it, so cost, budget, interrupt, the best feasible point, the history and
//! the observers are handled in one place.
//!
//! CPU seconds of a run = the objective's own CPU delta (`Objective::cost`) + the optimiser
//! thread's CPU time spent outside objective calls and observers (solver bookkeeping,
//! Clarabel, L-BFGS algebra), measured with `cpu_time::ThreadTime` around each call.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

use cpu_time::ThreadTime;

use super::{Budget, Evaluation, HistoryPoint, Observer, Scaling, Termination};
use crate::objective::{Cost, Linearisation, Objective, ObjectiveError};

/// Why an objective call was not made or did not return a value.
#[derive(Debug)]
pub enum Halt {
    /// The budget is spent or the run was interrupted: the run must end with this reason.
    Stop(Termination),
    /// The objective returned an error.
    Objective(ObjectiveError),
}

impl Halt {
    /// Whether this is a simulation failure at one point, which a method may treat as an
    /// infinitely bad point instead of ending the run.
    pub fn is_simulation_failure(&self) -> bool {
        matches!(self, Halt::Objective(ObjectiveError::Simulation(_)))
    }
}

/// The wrapper every method evaluates the objective through during one run.
pub struct Evaluator<'a, 'o> {
    problem: &'a dyn Objective,
    scaling: Scaling,
    budget: Budget,
    interrupt: Option<Arc<AtomicBool>>,
    observers: &'a mut [&'o mut dyn Observer],
    cost0: Cost,
    thread0: ThreadTime,
    inside: Duration,
    calls: usize,
    best: Option<(Vec<f64>, f64)>,
    start_criterion: Option<f64>,
    history: Vec<HistoryPoint>,
    stop: Option<Termination>,
    failure: Option<ObjectiveError>,
    notes: Vec<String>,
}

impl<'a, 'o> Evaluator<'a, 'o> {
    /// A fresh wrapper; cost is counted from now.
    pub(crate) fn new(
        problem: &'a dyn Objective,
        scaling: Scaling,
        budget: Budget,
        interrupt: Option<Arc<AtomicBool>>,
        observers: &'a mut [&'o mut dyn Observer],
    ) -> Self {
        Evaluator {
            cost0: problem.cost(),
            thread0: ThreadTime::now(),
            problem,
            scaling,
            budget,
            interrupt,
            observers,
            inside: Duration::ZERO,
            calls: 0,
            best: None,
            start_criterion: None,
            history: Vec::new(),
            stop: None,
            failure: None,
            notes: Vec::new(),
        }
    }

    /// The problem (for its dimension, bounds, start point and criterion form).
    pub fn problem(&self) -> &'a dyn Objective {
        self.problem
    }

    /// The scaling of the problem's box.
    pub fn scaling(&self) -> &Scaling {
        &self.scaling
    }

    /// Penalised criterion at `x`; when x is feasible it is also its criterion.
    pub fn penalised(&mut self, x: &[f64]) -> Result<f64, Halt> {
        let p = self.problem;
        let v = self.call(x, true, || p.penalised_value(x))?;
        self.record(x, v, true);
        Ok(v)
    }

    /// Unpenalised criterion at `x`.
    pub fn value(&mut self, x: &[f64]) -> Result<f64, Halt> {
        let p = self.problem;
        let v = self.call(x, false, || p.value(x))?;
        self.record(x, v, false);
        Ok(v)
    }

    /// Linearisation at `x` and the criterion of its signal (the problem's form evaluated on
    /// the signal with the returned weights and extrema; no second simulation).
    pub fn linearise(&mut self, x: &[f64]) -> Result<(Linearisation, f64), Halt> {
        let p = self.problem;
        let lin = self.call(x, false, || p.linearise(x))?;
        let v = p.form().evaluate(&lin.signal, &lin.weights, &lin.extrema);
        self.record(x, v, false);
        Ok((lin, v))
    }

    /// Runs `work` on the problem's side (e.g. building or optimising a low-fidelity model
    /// whose cost the problem counts, [`Objective::low_fidelity`]) as one call: refused once
    /// the run must stop; of its thread time, what the problem counted as its own CPU cost is
    /// not counted again as the method's.
    pub fn counted<T>(
        &mut self,
        work: impl FnOnce() -> Result<T, ObjectiveError>,
    ) -> Result<T, Halt> {
        if let Some(t) = self.must_stop() {
            return Err(Halt::Stop(t));
        }
        let before = self.problem.cost().cpu_seconds;
        let t0 = ThreadTime::now();
        let out = work();
        let elapsed = t0.elapsed();
        let counted = (self.problem.cost().cpu_seconds - before).max(0.0);
        self.inside += elapsed.min(Duration::from_secs_f64(counted));
        self.calls += 1;
        out.map_err(Halt::Objective)
    }

    /// Best feasible point and its criterion so far.
    pub fn best(&self) -> Option<(&[f64], f64)> {
        self.best.as_ref().map(|(x, f)| (x.as_slice(), *f))
    }

    /// Criterion of the first feasible evaluation (the start point).
    pub fn start_criterion(&self) -> Option<f64> {
        self.start_criterion
    }

    /// Adds a remark to the run record.
    pub fn note(&mut self, text: impl Into<String>) {
        self.notes.push(text.into());
    }

    /// Records an objective error that must end the run (used where a method cannot
    /// return it, e.g. from inside an argmin solver).
    pub fn set_failure(&mut self, error: ObjectiveError) {
        self.failure.get_or_insert(error);
    }

    /// Simulation-equivalents spent by the run so far.
    pub fn simulations(&self) -> f64 {
        self.problem.cost().simulation_equivalents - self.cost0.simulation_equivalents
    }

    /// CPU seconds spent by the run so far.
    pub fn cpu_seconds(&self) -> f64 {
        let objective = self.problem.cost().cpu_seconds - self.cost0.cpu_seconds;
        let own = self.thread0.elapsed().saturating_sub(self.inside);
        objective + own.as_secs_f64()
    }

    /// The reason the run must stop now (interrupt or budget), if any.
    pub fn must_stop(&mut self) -> Option<Termination> {
        if self.stop.is_none() && self.calls > 0 {
            let raised = self
                .interrupt
                .as_ref()
                .is_some_and(|f| f.load(Ordering::SeqCst));
            self.stop = if raised {
                Some(Termination::Interrupted)
            } else {
                self.budget.spent(self.simulations(), self.cpu_seconds())
            };
        }
        self.stop.clone()
    }

    /// Makes one timed objective call at `x` unless the run must stop; a failed call is
    /// still recorded (history and observers).
    fn call<T>(
        &mut self,
        x: &[f64],
        penalised: bool,
        f: impl FnOnce() -> Result<T, ObjectiveError>,
    ) -> Result<T, Halt> {
        if let Some(t) = self.must_stop() {
            return Err(Halt::Stop(t));
        }
        let t0 = ThreadTime::now();
        let out = f();
        self.calls += 1;
        self.inside += t0.elapsed();
        out.map_err(|e| {
            self.notify(x, None, penalised, false);
            Halt::Objective(e)
        })
    }

    /// Updates the best feasible point with criterion `value` at `x`, then the history and
    /// the observers.
    fn record(&mut self, x: &[f64], value: f64, penalised: bool) {
        let mut improved = false;
        if value.is_finite() && self.scaling.feasible(x) {
            self.start_criterion.get_or_insert(value);
            if self.best.as_ref().is_none_or(|(_, b)| value < *b) {
                self.best = Some((x.to_vec(), value));
                improved = true;
            }
        }
        self.notify(x, Some(value), penalised, improved);
    }

    /// Appends a history point (once a feasible point exists) and tells the observers; the
    /// observers' CPU time is not charged to the run.
    fn notify(&mut self, x: &[f64], value: Option<f64>, penalised: bool, improved: bool) {
        let cost = Cost {
            simulation_equivalents: self.simulations(),
            cpu_seconds: self.cpu_seconds(),
        };
        let history = self.best.as_ref().map(|(_, best)| HistoryPoint {
            simulation_equivalents: cost.simulation_equivalents,
            cpu_seconds: cost.cpu_seconds,
            best_criterion: *best,
        });
        self.history.extend(history);
        let event = Evaluation {
            x,
            value,
            penalised,
            feasible: self.scaling.feasible(x),
            improved,
            best: self.best.as_ref().map(|(x, f)| (x.as_slice(), *f)),
            cost,
            history,
        };
        let t0 = ThreadTime::now();
        for o in self.observers.iter_mut() {
            o.on_evaluation(&event);
        }
        self.inside += t0.elapsed();
    }

    /// Objective calls made so far.
    pub fn calls(&self) -> usize {
        self.calls
    }

    /// Takes the failure recorded with [`Evaluator::set_failure`].
    pub(crate) fn take_failure(&mut self) -> Option<ObjectiveError> {
        self.failure.take()
    }

    /// The run's results: best point, history and notes.
    pub(crate) fn into_parts(self) -> EvaluatorParts {
        EvaluatorParts {
            simulations: self.simulations(),
            cpu_seconds: self.cpu_seconds(),
            best: self.best,
            start_criterion: self.start_criterion,
            history: self.history,
            notes: self.notes,
        }
    }
}

/// What the executor takes from the evaluator at the end of a run.
pub(crate) struct EvaluatorParts {
    pub simulations: f64,
    pub cpu_seconds: f64,
    pub best: Option<(Vec<f64>, f64)>,
    pub start_criterion: Option<f64>,
    pub history: Vec<HistoryPoint>,
    pub notes: Vec<String>,
}
