//! Running a study (docs/design.md#10-outputs, #14-python-and-cluster-runs): every (case,
//! optimiser) run in parallel over the cores, each written atomically to its own file when it ends;
//! a rerun into the same folder skips the finished runs; Ctrl-C stops the running ones without
//! writing them; `--shard k/N` runs one slice for job arrays. Progress: an overall bar and one bar
//! per running run (plain lines when stderr is not a terminal).

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::Instant;

use indicatif::{MultiProgress, ProgressBar, ProgressDrawTarget, ProgressStyle};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::case::{case_settings, run_case_from};
use super::definition::{RunSpec, Shard, StudyDefinition};
use super::error::{Context, Result, StudyError};
use super::inputs::load_vehicle;
use super::io::write_json_atomic;
use super::starts::StartPoint;
use crate::model::Model;
use crate::objective::variables::{VariableSet, VariableSettings};
use crate::objective::{Metrics, Scoring};
use crate::optimise::{Evaluation, Observer, RunRecord, Termination};
use crate::simulation::manoeuvre::{reference_schedule, Manoeuvre};
use crate::simulation::road::Road;
use crate::simulation::signals::col;

/// One finished run as stored in `runs/<id>.json`.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct RunFile {
    /// Run id.
    pub id: String,
    /// What was run.
    pub spec: RunSpec,
    /// The inputs that must match for a rerun to reuse this file.
    pub key: String,
    /// The optimiser's record (with its history).
    pub record: RunRecord,
    /// Ω_ref at the best point after each history point.
    pub omega_ref_trajectory: Vec<f64>,
    /// Variable names.
    pub names: Vec<String>,
    /// Criteria at the start (reference) point.
    pub metrics_before: Metrics,
    /// Criteria at the best point.
    pub metrics_after: Metrics,
    /// Seat acceleration at the best point, one sample per step.
    pub signal_after: Vec<f64>,
}

/// The reference seat on one road, stored in `runs/reference-<bump>.json`.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct ReferenceFile {
    /// Road.
    pub bump: Road,
    /// Inputs key.
    pub key: String,
    /// Step, s.
    pub step: f64,
    /// Seat acceleration, m/s².
    pub seat_acc: Vec<f64>,
    /// Cabin floor acceleration under the seat, m/s².
    pub cabin_acc: Vec<f64>,
    /// Criteria of the seat acceleration.
    pub metrics: Metrics,
    /// Seat stiffness c, N/m, and the seat's suspended mass, kg.
    pub seat_stiffness: f64,
    /// Suspended mass of the seat (seat + driver), kg.
    pub seat_mass: f64,
    /// Lower stiffness bound of the variables, N/m.
    pub stiffness_lower_bound: f64,
}

/// How to run a study.
#[derive(Clone, Debug)]
pub struct StudyOptions {
    /// The definition.
    pub definition: StudyDefinition,
    /// Use the quick budget.
    pub quick: bool,
    /// Results folder.
    pub out: PathBuf,
    /// Only this slice of the runs.
    pub shard: Option<Shard>,
    /// Raised by Ctrl-C.
    pub interrupt: Arc<AtomicBool>,
}

/// What a study run did.
#[derive(Clone, Debug, Default)]
pub struct StudyOutcome {
    /// Runs finished now.
    pub finished: usize,
    /// Runs skipped because a matching file existed.
    pub skipped: usize,
    /// Runs stopped by an interrupt (not written).
    pub interrupted: usize,
    /// Runs in this slice.
    pub total: usize,
    /// Wall seconds.
    pub wall_seconds: f64,
}

/// The budget per run of these options.
pub fn budget(opts: &StudyOptions) -> f64 {
    if opts.quick {
        opts.definition.quick_budget
    } else {
        opts.definition.budget
    }
}

/// The key that a stored run must carry to be reused: program version and every input,
/// the number of starts included (the Latin-hypercube start points depend on it), so a run
/// computed with another integrator, step or hypercube is recomputed rather than reused.
pub fn inputs_key(def: &StudyDefinition, budget: f64) -> String {
    let mut key = format!("{} starts={}", manoeuvre_key(def, budget), def.starts);
    // The optimisers' settings, where the study sets any (a key without them is the one
    // that studies written before settings existed carry).
    for (name, settings) in def.optimiser_settings.iter().filter(|(_, s)| !s.is_empty()) {
        let list: Vec<String> = settings.iter().map(|(k, v)| format!("{k}={v}")).collect();
        key.push_str(&format!(" {name}:[{}]", list.join(",")));
    }
    key
}

/// The part of [`inputs_key`] that does not depend on the study's starts: program version,
/// vehicle, budget and manoeuvre settings (`study certify` chooses its own starts).
pub fn manoeuvre_key(def: &StudyDefinition, budget: f64) -> String {
    let m = &def.manoeuvre;
    let vehicle = def
        .vehicle
        .as_ref()
        .map_or("built-in".to_string(), |p| p.display().to_string());
    format!(
        "v{} vehicle={vehicle} budget={budget} step={} duration={} bump_distance={} dx={} \
         integrator={}",
        env!("CARGO_PKG_VERSION"),
        m.step,
        m.duration,
        m.bump_distance,
        m.dx,
        m.integrator.name()
    )
}

/// Path of a run's file.
pub fn run_path(out: &Path, id: &str) -> PathBuf {
    out.join("runs").join(format!("{id}.json"))
}

fn reference_path(out: &Path, bump: &Road) -> PathBuf {
    out.join("runs")
        .join(format!("reference-{}.json", bump.short_name()))
}

/// Reads a stored run if it exists and its key matches.
pub fn read_run(path: &Path, key: &str) -> Option<RunFile> {
    let text = std::fs::read_to_string(path).ok()?;
    let run: RunFile = serde_json::from_str(&text).ok()?;
    (run.key == key).then_some(run)
}

/// Reads the reference file of a road.
pub fn read_reference(out: &Path, bump: &Road) -> Result<ReferenceFile> {
    let path = reference_path(out, bump);
    let text = std::fs::read_to_string(&path).map_err(StudyError::io("cannot read", &path))?;
    serde_json::from_str(&text).map_err(StudyError::json(&path, "not a reference file"))
}

fn write_reference(
    out: &Path,
    model: &Model,
    m: &Manoeuvre<'_>,
    bump: &Road,
    key: &str,
) -> Result<()> {
    let path = reference_path(out, bump);
    if read_reference(out, bump).is_ok_and(|r| r.key == key) {
        return Ok(());
    }
    let run = m.simulate(&reference_schedule(model))?;
    let (seat_acc, cabin_acc) = (
        run.signals.column(col::SEAT_ACC),
        run.signals.column(col::CABIN_ACC),
    );
    let metrics = Scoring::paper(&m.grid).metrics(&seat_acc);
    let stiffness_bounds = VariableSettings::new(VariableSet::D2).stiffness_bounds;
    let seat = model.seat.as_ref().ok_or(StudyError::NoSeat)?;
    let file = ReferenceFile {
        bump: bump.clone(),
        key: key.to_string(),
        step: m.grid.step,
        seat_acc,
        cabin_acc,
        metrics,
        seat_stiffness: seat.reference_stiffness,
        seat_mass: model.bodies[seat.body].inertia.mass,
        stiffness_lower_bound: stiffness_bounds.0,
    };
    write_json_atomic(&path, &file)
}

/// A progress bar of one run: simulations spent and the best criterion's improvement.
struct RunBar {
    bar: ProgressBar,
    first: Option<f64>,
}

impl Observer for RunBar {
    fn on_evaluation(&mut self, e: &Evaluation<'_>) {
        let Some(p) = e.history else {
            return;
        };
        let first = *self.first.get_or_insert(p.best_criterion);
        self.bar.set_position(p.simulation_equivalents as u64);
        let gain = if first != 0.0 {
            (first - p.best_criterion) / first * 100.0
        } else {
            0.0
        };
        self.bar.set_message(format!("criterion −{gain:.1} %"));
    }
}

/// The bars of a study run: one overall bar (hidden when stderr is not a terminal).
fn progress(pending: usize, terminal: bool) -> (MultiProgress, ProgressBar) {
    let multi = MultiProgress::with_draw_target(if terminal {
        ProgressDrawTarget::stderr()
    } else {
        ProgressDrawTarget::hidden()
    });
    let overall = multi.add(ProgressBar::new(pending as u64));
    overall.set_style(
        ProgressStyle::with_template("{prefix:>12} [{bar:30}] {pos}/{len} runs, {elapsed}")
            .expect("template")
            .progress_chars("=> "),
    );
    overall.set_prefix("study");
    (multi, overall)
}

/// What every run of a study shares.
struct StudyContext<'a, 'm> {
    opts: &'a StudyOptions,
    model: &'m Model,
    manoeuvres: &'a [(Road, Manoeuvre<'m>)],
    budget: f64,
    key: &'a str,
}

impl StudyContext<'_, '_> {
    /// Runs one optimisation with its own bar; `None` when it was interrupted.
    fn run(&self, spec: &RunSpec, bar: ProgressBar) -> Result<Option<RunFile>> {
        let m = &self
            .manoeuvres
            .iter()
            .find(|(b, _)| *b == spec.case.bump)
            .expect("manoeuvre per bump")
            .1;
        bar.set_style(
            ProgressStyle::with_template("{prefix:>28} [{bar:20}] {pos}/{len} sims {msg}")
                .expect("template")
                .progress_chars("=> "),
        );
        bar.set_prefix(spec.id());
        let mut observer = RunBar {
            bar: bar.clone(),
            first: None,
        };
        let settings = case_settings(
            self.model,
            spec.case.criterion,
            spec.case.variables,
            self.opts.definition.manoeuvre.duration,
        );
        let from = StartPoint::of(&spec.case.id(), spec.start, self.opts.definition.starts);
        let run = run_case_from(
            m,
            settings,
            (
                self.opts.definition.optimiser(spec.optimiser).as_ref(),
                &from,
            ),
            self.budget,
            Some(self.opts.interrupt.clone()),
            &mut [&mut observer],
        )
        .within(|| format!("run {}", spec.id()))?;
        bar.finish_and_clear();
        if run.record.termination == Termination::Interrupted {
            return Ok(None);
        }
        Ok(Some(RunFile {
            id: spec.id(),
            spec: spec.clone(),
            key: self.key.to_string(),
            omega_ref_trajectory: run.omega_ref_trajectory,
            names: run.names,
            metrics_before: run.metrics_before,
            metrics_after: run.metrics_after,
            signal_after: run.signal_after,
            record: run.record,
        }))
    }
}

/// Runs the (slice of the) study; finished runs are written as they end.
pub fn run_study(opts: &StudyOptions) -> Result<StudyOutcome> {
    let start = Instant::now();
    let def = &opts.definition;
    let model = load_vehicle(def.vehicle.as_deref())?;
    let budget = budget(opts);
    let key = inputs_key(def, budget);
    let manoeuvres: Vec<(Road, Manoeuvre<'_>)> = def
        .bumps
        .iter()
        .map(|b| Ok((b.clone(), Manoeuvre::new(&model, b, &def.manoeuvre)?)))
        .collect::<Result<_>>()?;
    let runs = opts.out.join("runs");
    std::fs::create_dir_all(&runs).map_err(StudyError::io("creating", &runs))?;
    for (bump, m) in &manoeuvres {
        write_reference(&opts.out, &model, m, bump, &key)?;
    }
    let mine: Vec<RunSpec> = def
        .runs()
        .into_iter()
        .enumerate()
        .filter(|(i, _)| opts.shard.is_none_or(|s| s.contains(*i)))
        .map(|(_, r)| r)
        .collect();
    let pending: Vec<&RunSpec> = mine
        .iter()
        .filter(|r| read_run(&run_path(&opts.out, &r.id()), &key).is_none())
        .collect();
    let terminal = std::io::stderr().is_terminal();
    let (multi, overall) = progress(pending.len(), terminal);
    let context = StudyContext {
        opts,
        model: &model,
        manoeuvres: &manoeuvres,
        budget,
        key: &key,
    };
    let done = AtomicUsize::new(0);
    let interrupted = AtomicUsize::new(0);
    let results: Vec<Result<()>> = pending
        .par_iter()
        .map(|spec| {
            let file = if opts.interrupt.load(Ordering::SeqCst) {
                None
            } else {
                let bar = multi.insert_before(&overall, ProgressBar::new(budget as u64));
                context.run(spec, bar)?
            };
            let Some(file) = file else {
                interrupted.fetch_add(1, Ordering::SeqCst);
                return Ok(());
            };
            write_json_atomic(&run_path(&opts.out, &file.id), &file)?;
            let k = done.fetch_add(1, Ordering::SeqCst) + 1;
            overall.inc(1);
            if !terminal {
                let r = &file.record;
                eprintln!(
                    "[{k}/{}] {}: Δ = {:.2} %, {:.1} simulations, {:.1} CPU s ({})",
                    pending.len(),
                    file.id,
                    r.delta_percent,
                    r.evaluations,
                    r.cpu_seconds,
                    r.termination
                );
            }
            Ok(())
        })
        .collect();
    overall.finish_and_clear();
    results.into_iter().collect::<Result<()>>()?;
    Ok(StudyOutcome {
        finished: done.load(Ordering::SeqCst),
        interrupted: interrupted.load(Ordering::SeqCst),
        skipped: mine.len() - pending.len(),
        total: mine.len(),
        wall_seconds: start.elapsed().as_secs_f64(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::simulation::integrator::IntegratorKind;

    #[test]
    fn a_run_is_keyed_by_its_integrator_and_the_studys_starts() {
        let def = StudyDefinition {
            starts: 3,
            ..StudyDefinition::default_study()
        };
        let key = inputs_key(&def, 150.0);
        assert!(key.contains("integrator=etdrk4-substeps") && key.contains(" starts=3"));
        // The study's optimiser settings are inputs too.
        assert!(key.contains("nelder-mead:[max_restarts=2,relative_sd_tolerance=0.000001]"));
        let mut defaults = def.clone();
        defaults.optimiser_settings.clear();
        assert!(inputs_key(&defaults, 150.0).ends_with("starts=3"));
        let mut other = def.clone();
        other.manoeuvre.integrator = IntegratorKind::Rk4;
        assert_ne!(inputs_key(&other, 150.0), key);
        // The hypercube points depend on the number of starts: so does the key.
        let quick = def.for_quick(true);
        assert_ne!(inputs_key(&quick, 150.0), key);
        // ... but not the key `study certify` extends with its own starts.
        assert_eq!(manoeuvre_key(&quick, 150.0), manoeuvre_key(&def, 150.0));
        assert_ne!(manoeuvre_key(&other, 150.0), manoeuvre_key(&def, 150.0));
    }
}
