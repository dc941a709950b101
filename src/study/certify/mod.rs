//! `study certify` (docs/design.md#11-certified-optima-and-the-benchmark-protocol): per case, the
//! best-known optimum f* from several starts (the reference, seeded Latin-hypercube points, and for
//! d3 the embedded d1 and d2 optima and the best constant seat), each optimiser run to its own
//! stopping rule under a generous budget, the best point polished (SCP, then Hooke–Jeeves down to
//! the certificate's step), and its certificate. Each case is written atomically to
//! `<out>/cases/<case>.json` (a rerun skips it); when every case of the study is there,
//! `best-known.json` is assembled. `--shard k/N` takes every N-th (bump, criterion) group, whose d1
//! and d2 are certified before its d3.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Instant;

use crate::study::error::{Context, Result, StudyError};
use rayon::prelude::*;

use super::case::case_settings;
use super::definition::{Case, StudyDefinition};
use super::inputs::load_vehicle;
use super::io::write_json_atomic;
use super::protocol::latin_hypercube;
use super::runner::manoeuvre_key;
use super::starts::{case_seed, embed_in_d3, ConstantSeat, StartedAt};
use crate::objective::variables::VariableSet;
use crate::objective::{Objective, SeatObjective};
use crate::optimise::certificate::{certify, Certificate};
use crate::optimise::{
    Budget, Executor, HookeJeeves, Optimiser, OptimiserKind, RunRecord, Scp, Termination,
};
use crate::simulation::manoeuvre::Manoeuvre;

mod file;
mod settings;
mod starts;
pub use file::{assemble, BestKnown, BestKnownFile, Nesting, StartResult};
pub use settings::{CertifyOptions, CertifyOutcome, CertifySettings};
pub use starts::EXTRA_START_BATCHES;
use starts::{extra_starts, group_by_start, starts};

/// The key a stored case must carry to be reused.
fn case_key(def: &StudyDefinition, settings: &CertifySettings) -> String {
    let s = serde_json::to_string(settings).unwrap_or_default();
    format!("{} certify={s}", manoeuvre_key(def, settings.budget))
}

/// Path of a case file.
pub fn case_path(out: &Path, id: &str) -> PathBuf {
    out.join("cases").join(format!("{id}.json"))
}

/// Reads a stored case if its key matches.
pub fn read_case(out: &Path, id: &str, key: &str) -> Option<BestKnown> {
    let text = std::fs::read_to_string(case_path(out, id)).ok()?;
    let case: BestKnown = serde_json::from_str(&text).ok()?;
    (case.key == key).then_some(case)
}

/// The current commit (`git rev-parse --short HEAD`, "+dirty" with uncommitted changes).
pub fn commit() -> String {
    let git = |args: &[&str]| {
        std::process::Command::new("git")
            .args(args)
            .output()
            .ok()
            .filter(|o| o.status.success())
            .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
    };
    match git(&["rev-parse", "--short", "HEAD"]) {
        Some(c)
            if git(&["status", "--porcelain", "--untracked-files=no"])
                .is_some_and(|s| !s.is_empty()) =>
        {
            format!("{c}+dirty")
        }
        Some(c) => c,
        None => "unknown".into(),
    }
}

/// The closing line of a study's markdown report: the command as typed (`study` and this
/// process's arguments) and [`commit`].
pub fn provenance() -> String {
    let args: Vec<String> = std::env::args().skip(1).collect();
    format!(
        "\nWritten by `study {}` at commit {}.\n",
        args.join(" "),
        commit()
    )
}

/// Runs the certification of the (selected) cases.
pub fn run_certify(opts: &CertifyOptions) -> Result<CertifyOutcome> {
    let start = Instant::now();
    let def = &opts.definition;
    let model = load_vehicle(def.vehicle.as_deref())?;
    let key = case_key(def, &opts.settings);
    let cases = def.cases();
    if let Some(id) = &opts.case {
        if !cases.iter().any(|c| c.id() == *id) {
            let ids: Vec<String> = cases.iter().map(Case::id).collect();
            return Err(StudyError::Input(format!(
                "--case {id}: not a case of study '{}' ({})",
                def.name,
                ids.join(", ")
            )));
        }
    }
    let mut groups: Vec<Vec<Case>> = Vec::new();
    for c in cases {
        match groups.last_mut() {
            Some(g) if g[0].bump == c.bump && g[0].criterion == c.criterion => g.push(c),
            _ => groups.push(vec![c]),
        }
    }
    let mut outcome = CertifyOutcome::default();
    let commit = commit();
    // The file this run will replace, if any: its optima are starts too, so that a change of
    // the simulation (which moves every f* a little) cannot lose a basin an earlier run found.
    let previous = BestKnownFile::read(&opts.best_known).ok();
    for (gi, group) in groups.iter().enumerate() {
        if opts.shard.is_some_and(|s| !s.contains(gi)) {
            continue;
        }
        let manoeuvre = Manoeuvre::new(&model, &group[0].bump, &def.manoeuvre)?;
        let ctx = CaseContext {
            manoeuvre: &manoeuvre,
            model: &model,
            def,
            settings: &opts.settings,
            interrupt: &opts.interrupt,
            previous: previous.as_ref(),
        };
        certify_group(&ctx, opts, group, (&key, &commit), &mut outcome)?;
        if outcome.interrupted {
            break;
        }
    }
    let stored: Vec<Option<BestKnown>> = def
        .cases()
        .iter()
        .map(|c| read_case(&opts.out, &c.id(), &key))
        .collect();
    if stored.iter().all(Option::is_some) && !outcome.interrupted {
        let cases: Vec<BestKnown> = stored.into_iter().flatten().collect();
        write_json_atomic(&opts.best_known, &assemble(cases, &opts.command, &commit))?;
        outcome.assembled = true;
    }
    outcome.wall_seconds = start.elapsed().as_secs_f64();
    Ok(outcome)
}

/// Certifies the cases of one (bump, criterion) group in order (d1 and d2 before d3),
/// skipping stored ones; sets `outcome.interrupted` on an interrupt.
fn certify_group(
    ctx: &CaseContext<'_, '_>,
    opts: &CertifyOptions,
    group: &[Case],
    (key, commit): (&str, &str),
    outcome: &mut CertifyOutcome,
) -> Result<()> {
    let mut done: Vec<BestKnown> = Vec::new();
    for case in group {
        let id = case.id();
        if let Some(stored) = read_case(&opts.out, &id, key) {
            outcome.skipped += 1;
            done.push(stored);
            continue;
        }
        if opts.case.as_ref().is_some_and(|c| *c != id) {
            continue;
        }
        let t0 = Instant::now();
        let Some(mut best) =
            certify_case(ctx, case, &done).within(|| format!("certifying {id}"))?
        else {
            outcome.interrupted = true;
            return Ok(());
        };
        best.key = key.to_string();
        best.command = opts.command.clone();
        best.commit = commit.to_string();
        best.wall_seconds = t0.elapsed().as_secs_f64();
        write_json_atomic(&case_path(&opts.out, &id), &best)?;
        let verdict = if best.certificate.passed {
            "passed"
        } else {
            "FAILED"
        };
        eprintln!(
            "{id}: f* = {:.6} ({} from {}), certificate {verdict} ({:.0} s)",
            best.f_star, best.found_by, best.start, best.wall_seconds
        );
        outcome.certified.push(id);
        done.push(best);
    }
    Ok(())
}

/// A labelled start point.
type Start = (String, Vec<f64>);

/// One finished run: its summary and best point.
type Finished = (StartResult, Vec<f64>);

/// What every case of a group shares.
struct CaseContext<'c, 'm> {
    manoeuvre: &'c Manoeuvre<'m>,
    model: &'c crate::model::Model,
    def: &'c StudyDefinition,
    settings: &'c CertifySettings,
    interrupt: &'c Arc<AtomicBool>,
    /// The best-known file being replaced, whose optima are starts ("previous-best-known").
    previous: Option<&'c BestKnownFile>,
}

/// One run of `method` on `problem` from `start`; `None` when interrupted.
fn run_from(
    ctx: &CaseContext<'_, '_>,
    problem: &dyn Objective,
    start: Vec<f64>,
    method: &dyn Optimiser,
    budget: f64,
) -> Result<Option<RunRecord>> {
    let started = StartedAt::new(problem, start)?;
    let exec = Executor::new(Budget::simulations(budget)).with_interrupt(ctx.interrupt.clone());
    let record = exec.run(method, &started, &mut [])?;
    Ok((record.termination != Termination::Interrupted).then_some(record))
}

/// A fresh objective of `case` (each run counts its own cost).
fn objective<'c>(ctx: &CaseContext<'c, '_>, case: &Case) -> Result<SeatObjective<'c>> {
    let s = case_settings(
        ctx.model,
        case.criterion,
        case.variables,
        ctx.def.manoeuvre.duration,
    );
    Ok(SeatObjective::new(ctx.manoeuvre, s)?)
}

/// Certifies one case; `None` when interrupted.
fn certify_case(
    ctx: &CaseContext<'_, '_>,
    case: &Case,
    done: &[BestKnown],
) -> Result<Option<BestKnown>> {
    let Some(starts) = starts(ctx, case, done)? else {
        return Ok(None);
    };
    let Some(mut runs) = run_starts(ctx, case, &starts)? else {
        return Ok(None);
    };
    let Some(mut found) = polish_best(ctx, case, &runs, None)? else {
        return Ok(None);
    };
    let mut next_lhs = ctx.settings.lhs_starts + 1;
    for batch in 1..=EXTRA_START_BATCHES {
        if found.1.starts.passed || ctx.interrupt.load(Ordering::SeqCst) {
            break;
        }
        let extra = extra_starts(ctx, case, done, batch, &mut next_lhs, &found.0)?;
        let Some(more) = run_starts(ctx, case, &extra)? else {
            return Ok(None);
        };
        runs.extend(more);
        let Some(again) = polish_best(ctx, case, &runs, Some(found))? else {
            return Ok(None);
        };
        found = again;
    }
    let Some((best_run, _)) = best_of(&runs) else {
        return Err(StudyError::Results("no runs".into()));
    };
    let best_run = best_run.clone();
    let obj = objective(ctx, case)?;
    let omega_ref = obj.omega_ref(&found.0)?;
    let omega_ref_reference = obj.omega_ref(&obj.start())?;
    Ok(Some(BestKnown::new(
        case,
        obj.variable_names(),
        found,
        (omega_ref, omega_ref_reference),
        &best_run,
        runs.into_iter().map(|r| r.0).collect(),
    )))
}

/// Every configured optimiser from every start, in parallel; `None` when interrupted.
fn run_starts(
    ctx: &CaseContext<'_, '_>,
    case: &Case,
    starts: &[Start],
) -> Result<Option<Vec<Finished>>> {
    let jobs: Vec<(&Start, OptimiserKind)> = starts
        .iter()
        .flat_map(|s| ctx.settings.optimisers.iter().map(move |&k| (s, k)))
        .collect();
    let results: Vec<Result<Option<Finished>>> = jobs
        .par_iter()
        .map(|((label, x0), kind)| {
            let obj = objective(ctx, case)?;
            let method = kind.build();
            let rec = run_from(ctx, &obj, x0.clone(), method.as_ref(), ctx.settings.budget)?;
            Ok(rec.map(|r| (StartResult::of(label, *kind, &r), r.x_best)))
        })
        .collect();
    let mut runs = Vec::new();
    for r in results {
        match r? {
            Some(run) => runs.push(run),
            None => return Ok(None),
        }
    }
    Ok(Some(runs))
}

/// The run with the lowest criterion.
fn best_of(runs: &[Finished]) -> Option<&Finished> {
    runs.iter().min_by(|a, b| a.0.best.total_cmp(&b.0.best))
}

/// The polished, certified best point of `runs`. With `previous` (an earlier polished point
/// and its certificate), a best run no better than it is not polished again: the earlier
/// point is re-certified against the starts of every run.
fn polish_best(
    ctx: &CaseContext<'_, '_>,
    case: &Case,
    runs: &[Finished],
    previous: Option<(Vec<f64>, Certificate)>,
) -> Result<Option<(Vec<f64>, Certificate)>> {
    let Some((best_run, x_best)) = best_of(runs) else {
        return Err(StudyError::Results("no runs".into()));
    };
    match previous {
        Some((x, c)) if c.f <= best_run.best => {
            let obj = objective(ctx, case)?;
            let c = certify(&obj, &x, &group_by_start(runs), &ctx.settings.certificate)?;
            Ok(Some((x, c)))
        }
        _ => polish(ctx, case, x_best.clone(), runs),
    }
}

/// Polishes `x` (SCP with a small trust radius, then Hooke–Jeeves from 16·h down to the
/// certificate's step h) and certifies it, repeated while the local checks fail.
fn polish(
    ctx: &CaseContext<'_, '_>,
    case: &Case,
    mut x: Vec<f64>,
    runs: &[Finished],
) -> Result<Option<(Vec<f64>, Certificate)>> {
    let cs = &ctx.settings.certificate;
    let scp = Scp::default().with_initial_radius(0.05)?;
    let h = cs.coordinate_step;
    let hj = HookeJeeves::default()
        .with_initial_step(16.0 * h)?
        .with_min_step(h)?;
    let mut certificate = None;
    for _ in 0..ctx.settings.polish_rounds.max(1) {
        for method in [&scp as &dyn Optimiser, &hj] {
            let obj = objective(ctx, case)?;
            let Some(r) = run_from(ctx, &obj, x.clone(), method, ctx.settings.polish_budget)?
            else {
                return Ok(None);
            };
            x = r.x_best;
        }
        let obj = objective(ctx, case)?;
        let c = certify(&obj, &x, &group_by_start(runs), cs)?;
        let local = c.coordinate_moves.passed && c.model_decrease.passed;
        certificate = Some(c);
        if local || ctx.interrupt.load(Ordering::SeqCst) {
            break;
        }
    }
    Ok(certificate.map(|c| (x, c)))
}

/// Copies the case files of shard folders `dirs` into `out` and assembles best-known.json;
/// errors naming the missing cases when the folders do not hold them all.
pub fn merge(opts: &CertifyOptions, dirs: &[PathBuf]) -> Result<BestKnownFile> {
    let def = &opts.definition;
    let key = case_key(def, &opts.settings);
    let mut cases = Vec::new();
    let mut missing = Vec::new();
    for case in def.cases() {
        let id = case.id();
        let found = std::iter::once(opts.out.as_path())
            .chain(dirs.iter().map(PathBuf::as_path))
            .find_map(|d| read_case(d, &id, &key));
        match found {
            Some(c) => {
                write_json_atomic(&case_path(&opts.out, &id), &c)?;
                cases.push(c);
            }
            None => missing.push(id),
        }
    }
    if !missing.is_empty() {
        return Err(StudyError::Results(format!(
            "certify --merge: no case file with matching inputs for {} (looked in {} and {})",
            missing.join(", "),
            opts.out.display(),
            dirs.iter()
                .map(|d| d.display().to_string())
                .collect::<Vec<_>>()
                .join(", ")
        )));
    }
    let file = assemble(cases, &opts.command, &commit());
    write_json_atomic(&opts.best_known, &file)?;
    Ok(file)
}
