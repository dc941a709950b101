//! Watchers of a run (docs/design.md#9-optimisers,
//! #11-certified-optima-and-the-benchmark-protocol): the [`Observer`] trait and the [`Evaluation`]
//! event it receives after every objective call, an indicatif progress bar, a plain text log and
//! the benchmark protocol's target recorder. Observers only watch; they cannot change a run, and
//! the CPU time they take is not charged to it.

use std::io::{IsTerminal, Write};

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use serde::{Deserialize, Serialize};

use super::{Budget, HistoryPoint, RunRecord};
use crate::objective::Cost;

/// What an observer is told after one objective call of a run.
#[derive(Clone, Copy, Debug)]
pub struct Evaluation<'a> {
    /// The point the call evaluated (original, unscaled variables).
    pub x: &'a [f64],
    /// What the call returned: the criterion, or for a penalised call the criterion plus the
    /// penalty of eq. 15; `None` when the objective failed.
    pub value: Option<f64>,
    /// Whether `value` came from a penalised call.
    pub penalised: bool,
    /// Whether x lies in the box (then `value` is its unpenalised criterion).
    pub feasible: bool,
    /// Whether this call improved the best feasible point.
    pub improved: bool,
    /// Best feasible point so far and its criterion (after this call).
    pub best: Option<(&'a [f64], f64)>,
    /// Cost of the run so far (simulation-equivalents, CPU seconds).
    pub cost: Cost,
    /// The history point this call appended (`None` before the first feasible point).
    pub history: Option<HistoryPoint>,
}

impl Evaluation<'_> {
    /// Best feasible criterion so far.
    pub fn best_value(&self) -> Option<f64> {
        self.best.map(|(_, f)| f)
    }

    /// Best feasible point so far.
    pub fn best_x(&self) -> Option<&[f64]> {
        self.best.map(|(x, _)| x)
    }
}

/// Something that watches a run: told of the start, of every objective call, and of the end.
pub trait Observer {
    /// The run of `optimiser` starts with `budget`.
    fn on_start(&mut self, _optimiser: &str, _budget: &Budget) {}
    /// An objective call finished.
    fn on_evaluation(&mut self, event: &Evaluation<'_>);
    /// The run ended with `record`.
    fn on_finish(&mut self, _record: &RunRecord) {}
}

/// When a run first reached a target: the cost at the first feasible evaluation with criterion ≤
/// f_target (the benchmark protocol,
/// docs/design.md#11-certified-optima-and-the-benchmark-protocol).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct TargetHit {
    /// The target f_target.
    pub target: f64,
    /// Criterion of the evaluation that reached it.
    pub value: f64,
    /// Simulation-equivalents spent by then.
    pub simulation_equivalents: f64,
    /// CPU seconds spent by then.
    pub cpu_seconds: f64,
    /// Objective calls made by then (1-based index of that call).
    pub calls: usize,
}

/// Records the first [`TargetHit`] of each of several targets.
#[derive(Clone, Debug, Default)]
pub struct TargetObserver {
    targets: Vec<f64>,
    hits: Vec<Option<TargetHit>>,
    calls: usize,
}

impl TargetObserver {
    /// Watches for the criterion targets `targets` (any order).
    pub fn new(targets: &[f64]) -> Self {
        TargetObserver {
            targets: targets.to_vec(),
            hits: vec![None; targets.len()],
            calls: 0,
        }
    }

    /// One entry per target, in the given order: its first hit, or `None` if never reached.
    pub fn hits(&self) -> &[Option<TargetHit>] {
        &self.hits
    }
}

impl Observer for TargetObserver {
    fn on_start(&mut self, _optimiser: &str, _budget: &Budget) {
        self.calls = 0;
        self.hits.iter_mut().for_each(|h| *h = None);
    }

    fn on_evaluation(&mut self, e: &Evaluation<'_>) {
        self.calls += 1;
        let Some(v) = e.value.filter(|_| e.feasible) else {
            return;
        };
        for (hit, &target) in self.hits.iter_mut().zip(&self.targets) {
            if hit.is_none() && v <= target {
                *hit = Some(TargetHit {
                    target,
                    value: v,
                    simulation_equivalents: e.cost.simulation_equivalents,
                    cpu_seconds: e.cost.cpu_seconds,
                    calls: self.calls,
                });
            }
        }
    }
}

/// A progress bar on standard error, hidden when standard error is not a terminal.
///
/// With a simulation budget the bar counts simulation-equivalents against it; without one
/// it is a spinner. The message shows the best criterion so far.
pub struct ProgressObserver {
    bar: ProgressBar,
    visible: bool,
}

impl ProgressObserver {
    /// A bar that draws only when standard error is a terminal.
    pub fn new() -> Self {
        let visible = std::io::stderr().is_terminal();
        let target = if visible {
            ProgressDrawTarget::stderr()
        } else {
            ProgressDrawTarget::hidden()
        };
        ProgressObserver {
            bar: ProgressBar::with_draw_target(None, target),
            visible,
        }
    }

    /// Whether the bar draws (standard error is a terminal).
    pub fn is_visible(&self) -> bool {
        self.visible
    }
}

impl Default for ProgressObserver {
    fn default() -> Self {
        ProgressObserver::new()
    }
}

impl Observer for ProgressObserver {
    fn on_start(&mut self, optimiser: &str, budget: &Budget) {
        let template = match budget.max_simulation_equivalents {
            Some(n) => {
                self.bar.set_length(n.ceil() as u64);
                "{prefix} [{bar:30}] {pos}/{len} sims {msg}"
            }
            None => "{prefix} {spinner} {pos} sims {msg}",
        };
        if let Ok(style) = ProgressStyle::with_template(template) {
            self.bar.set_style(style);
        }
        self.bar.set_prefix(optimiser.to_string());
    }

    fn on_evaluation(&mut self, event: &Evaluation<'_>) {
        let Some(point) = event.history else {
            return;
        };
        self.bar
            .set_position(point.simulation_equivalents.floor() as u64);
        self.bar
            .set_message(format!("best {:.6e}", point.best_criterion));
    }

    fn on_finish(&mut self, record: &RunRecord) {
        self.bar.finish_with_message(format!(
            "best {:.6e} ({})",
            record.criterion_best, record.termination
        ));
    }
}

/// A plain text log: one line every `every` objective calls and one at the end.
///
/// Write errors are ignored (a log must not end an optimisation).
pub struct LogObserver<W: Write> {
    writer: W,
    every: usize,
    calls: usize,
    name: String,
}

impl<W: Write> LogObserver<W> {
    /// A log to `writer` with a line every `every` calls (0 is taken as 1).
    pub fn new(writer: W, every: usize) -> Self {
        LogObserver {
            writer,
            every: every.max(1),
            calls: 0,
            name: String::new(),
        }
    }

    /// The writer back (e.g. to read a `Vec<u8>` log).
    pub fn into_inner(self) -> W {
        self.writer
    }
}

impl<W: Write> Observer for LogObserver<W> {
    fn on_start(&mut self, optimiser: &str, budget: &Budget) {
        self.name = optimiser.to_string();
        let _ = writeln!(self.writer, "{optimiser}: start, budget {budget:?}");
    }

    fn on_evaluation(&mut self, event: &Evaluation<'_>) {
        let Some(point) = event.history else {
            return;
        };
        self.calls += 1;
        if self.calls.is_multiple_of(self.every) {
            let _ = writeln!(
                self.writer,
                "{}: call {} sims {:.3} cpu {:.3} s best {:.9e}",
                self.name,
                self.calls,
                point.simulation_equivalents,
                point.cpu_seconds,
                point.best_criterion
            );
        }
    }

    fn on_finish(&mut self, record: &RunRecord) {
        let _ = writeln!(
            self.writer,
            "{}: {} after {} iterations, {:.3} sims, {:.3} cpu s; best {:.9e}, delta {:.2} %",
            self.name,
            record.termination,
            record.iterations,
            record.evaluations,
            record.cpu_seconds,
            record.criterion_best,
            record.delta_percent
        );
    }
}
