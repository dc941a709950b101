//! Watchers of a run (DESIGN §9): the [`Observer`] trait, an indicatif progress bar and a
//! plain text log. Observers only watch; they cannot change a run.

use std::io::{IsTerminal, Write};

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use super::{Budget, HistoryPoint, RunRecord};

/// Something that watches a run: told of the start, of every objective call, and of the end.
pub trait Observer {
    /// The run of `optimiser` starts with `budget`.
    fn on_start(&mut self, _optimiser: &str, _budget: &Budget) {}
    /// An objective call finished; `point` is the history point it produced.
    fn on_evaluation(&mut self, point: &HistoryPoint);
    /// The run ended with `record`.
    fn on_finish(&mut self, _record: &RunRecord) {}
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

    fn on_evaluation(&mut self, point: &HistoryPoint) {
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

    fn on_evaluation(&mut self, point: &HistoryPoint) {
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
