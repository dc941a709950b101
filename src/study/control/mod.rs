//! `study control` (docs/control.md#the-control-study): every controller — the robustness
//! study's designs as sampled controllers, clipped LQR with and without preview, preview MPC
//! and its oracle — on the robustness study's scenarios and on CSV roads, for each criterion,
//! beside the admissible limit; tables `control.md` / `control.csv` and the fraction figure.
//!
//! Resumable and shardable like the robustness study: the designs of each design case and
//! criterion go to `designs/<bump>_<criterion>.json`, each scenario and criterion's controller
//! runs to `runs/<id>_<criterion>.json` and its admissible limit to
//! `limits/<id>_<criterion>.json`, atomically, when they finish; a rerun into the same folder
//! reuses the files whose inputs key matches (the limits keep theirs when only a controller
//! changes). `--shard k/N` runs every N-th (scenario, criterion) pair; the tables and the
//! figure are written by the run that finds every pair present.

pub mod controllers;
pub mod definition;
pub mod plots;
pub mod report;
pub mod results;
pub mod rows;
pub mod run;
pub mod scenario;
pub mod score;
pub mod simulate;
pub mod summary;

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Instant;

use rayon::prelude::*;

use self::controllers::ControllerKind;
use self::definition::{ControlStudy, LimitScope};
use self::results::{LimitResult, RunResult};
use self::scenario::{scenarios, CsvRoad, Scenario};
use super::definition::Shard;
use super::error::{Context, Result};
use super::io::{read_stored_json, sha256_hex, write_json_atomic};
use crate::objective::CriterionKind;
use crate::study::robustness::definition::Bump;
use crate::study::robustness::designs::{design_key, optimise_designs, DesignSet};

/// How to run the control study.
#[derive(Clone, Debug)]
pub struct ControlOptions {
    /// The validated study (full or quick).
    pub study: ControlStudy,
    /// CSV roads added to the scenarios.
    pub roads: Vec<CsvRoad>,
    /// Results folder.
    pub out: PathBuf,
    /// Only this slice of the (scenario, criterion) pairs.
    pub shard: Option<Shard>,
    /// Raised by Ctrl-C: no new pair starts.
    pub interrupt: Arc<AtomicBool>,
}

/// What a run did.
#[derive(Clone, Debug, Default)]
pub struct ControlOutcome {
    /// Pairs (scenario, criterion) run now.
    pub finished: usize,
    /// Pairs reused from the folder.
    pub reused: usize,
    /// Pairs of the study still missing in the folder (tables not written while > 0).
    pub missing: usize,
    /// Files of tables and figures written, relative to the folder.
    pub written: Vec<String>,
    /// Wall seconds.
    pub wall_seconds: f64,
}

/// One unit of work: a scenario and a criterion.
#[derive(Clone, Debug)]
struct Pair<'s> {
    scenario: &'s Scenario,
    criterion: CriterionKind,
}

impl Pair<'_> {
    fn name(&self) -> String {
        format!("{}_{}", self.scenario.id, self.criterion.name())
    }
}

/// The design set of `bump` optimised for `criterion`, from `out/designs/` or optimised now
/// (and stored there).
pub fn design_set(
    study: &ControlStudy,
    bump: Bump,
    criterion: CriterionKind,
    out: &Path,
) -> Result<DesignSet> {
    let design_study = study.design_study(criterion);
    let path = out
        .join("designs")
        .join(format!("{}_{}.json", bump.name(), criterion.name()));
    let key = design_key(&design_study, bump);
    if let Some(set) = read_stored_json::<DesignSet>(&path).filter(|s| s.key == key) {
        return Ok(set);
    }
    let set = optimise_designs(&design_study, bump).within(|| {
        format!(
            "optimising the designs on the {} bump for {}",
            bump.name(),
            criterion.name()
        )
    })?;
    write_json_atomic(&path, &set)?;
    Ok(set)
}

/// The learned policy's part of the run key: its file's checksum (its weights are an input of
/// its rows), empty when the study runs no policy. Read once per study run.
fn policy_checksum(study: &ControlStudy) -> String {
    if study.controllers.contains(&ControllerKind::Policy) {
        std::fs::read(&study.policy_file)
            .map(|b| sha256_hex(&b))
            .unwrap_or_else(|_| "missing".into())
    } else {
        String::new()
    }
}

/// The inputs key of a run file (`policy`: [`policy_checksum`]).
fn run_key(study: &ControlStudy, set: &DesignSet, policy: &str) -> String {
    format!(
        "v{} | {} | controllers={:?} sampling={:?} end_stop={} road_length={} road_seed={} \
         csv_duration={} | {:?}{policy}",
        env!("CARGO_PKG_VERSION"),
        set.key,
        study.controllers,
        study.sampling,
        study.base.end_stop_m,
        study.base.road_length_m,
        study.base.road_seed,
        study.csv_road_duration_s,
        study.preview_controllers,
    )
}

/// The inputs key of a limit file.
fn limit_key(
    study: &ControlStudy,
    s: &Scenario,
    criterion: CriterionKind,
    set: &DesignSet,
) -> String {
    format!(
        "v{} | {:?} {} sampling={:?} csv_duration={} admissible={:?} | {}",
        env!("CARGO_PKG_VERSION"),
        s,
        criterion.name(),
        study.sampling,
        study.csv_road_duration_s,
        study.admissible,
        set.key,
    )
}

/// Runs the study into `opts.out`.
pub fn run_control(opts: &ControlOptions) -> Result<ControlOutcome> {
    let wall = Instant::now();
    let study = &opts.study;
    let out = &opts.out;
    // A bad policy file stops the study before any design is optimised.
    if study.controllers.contains(&ControllerKind::Policy) {
        crate::control::policy::PolicyFile::read(&study.policy_file)?;
    }
    let all_scenarios = scenarios(study, &opts.roads);
    let pairs: Vec<Pair> = all_scenarios
        .iter()
        .flat_map(|scenario| {
            study.criteria.iter().map(move |&criterion| Pair {
                scenario,
                criterion,
            })
        })
        .collect();
    let run_path = |p: &Pair| out.join("runs").join(format!("{}.json", p.name()));
    let limit_path = |p: &Pair| out.join("limits").join(format!("{}.json", p.name()));
    let wants_limit = |p: &Pair| match study.limits {
        LimitScope::All => p.scenario.group.has_limit(),
        LimitScope::DesignCases => p.scenario.is_design_case(study),
        LimitScope::None => false,
    };
    // The design sets every pair of this shard needs, optimised in parallel.
    let mine: Vec<&Pair> = pairs
        .iter()
        .enumerate()
        .filter(|(i, _)| opts.shard.is_none_or(|s| s.contains(*i)))
        .map(|(_, p)| p)
        .collect();
    let mut cases: Vec<(Bump, CriterionKind)> = mine
        .iter()
        .map(|p| (p.scenario.design_case(study), p.criterion))
        .collect();
    cases.sort_by_key(|&(b, c)| (b, c.name()));
    cases.dedup();
    let sets: Vec<((Bump, CriterionKind), DesignSet)> = cases
        .into_par_iter()
        .map(|(b, c)| Ok(((b, c), design_set(study, b, c, out)?)))
        .collect::<Result<_>>()?;
    let set_of = |p: &Pair| {
        let case = (p.scenario.design_case(study), p.criterion);
        &sets
            .iter()
            .find(|(c, _)| *c == case)
            .expect("optimised above")
            .1
    };
    let policy = policy_checksum(study);
    let stored_run =
        |p: &Pair, key: &str| read_stored_json::<RunResult>(&run_path(p)).filter(|r| r.key == key);
    let stored_limit = |p: &Pair| {
        read_stored_json::<LimitResult>(&limit_path(p))
            .filter(|l| l.key == limit_key(study, p.scenario, p.criterion, set_of(p)))
    };
    let done = |p: &Pair| {
        stored_run(p, &run_key(study, set_of(p), &policy)).is_some()
            && (!wants_limit(p) || stored_limit(p).is_some())
    };
    let todo: Vec<&&Pair> = mine.iter().filter(|p| !done(p)).collect();
    let reused = mine.len() - todo.len();
    let finished: Vec<bool> = todo
        .par_iter()
        .map(|p| -> Result<bool> {
            if opts.interrupt.load(Ordering::Relaxed) {
                return Ok(false);
            }
            let set = set_of(p);
            let key = run_key(study, set, &policy);
            if stored_run(p, &key).is_none() {
                let r = run::run_scenario(study, p.scenario, p.criterion, set, &key)
                    .within(|| format!("scenario {} ({})", p.scenario.id, p.criterion.name()))?;
                write_json_atomic(&run_path(p), &r)?;
            }
            if wants_limit(p) && stored_limit(p).is_none() {
                let key = limit_key(study, p.scenario, p.criterion, set);
                let l = run::run_limit(study, p.scenario, p.criterion, set, &key)
                    .within(|| format!("the admissible limit on {}", p.name()))?;
                write_json_atomic(&limit_path(p), &l)?;
            }
            eprintln!("control: {} done", p.name());
            Ok(true)
        })
        .collect::<Result<_>>()?;
    // The tables need every pair; a shard's run leaves them to the last unsharded run.
    let mut written = Vec::new();
    let mut missing = 0;
    let mut runs = Vec::new();
    let mut limits = Vec::new();
    for p in &pairs {
        let case = (p.scenario.design_case(study), p.criterion);
        // A pair whose design case this shard did not need is missing here.
        let known = sets.iter().any(|(c, _)| *c == case);
        let run = known
            .then(|| stored_run(p, &run_key(study, set_of(p), &policy)))
            .flatten();
        let limit = match (known, wants_limit(p)) {
            (false, _) => None,
            (true, true) => stored_limit(p).map(Some),
            (true, false) => Some(None),
        };
        match (run, limit) {
            (Some(r), Some(l)) => {
                runs.push(r);
                limits.extend(l);
            }
            _ => missing += 1,
        }
    }
    if missing == 0 {
        written = report::write_all(study, &runs, &limits, out)?;
    }
    Ok(ControlOutcome {
        finished: finished.iter().filter(|&&f| f).count(),
        reused,
        missing,
        written,
        wall_seconds: wall.elapsed().as_secs_f64(),
    })
}
