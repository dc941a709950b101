//! `study robustness` (docs/design.md#13-robustness-and-real-time-alternatives): the designs
//! optimised on their design cases, then every design on every scenario; tables, results JSON and
//! figures.
//!
//! Resumable and shardable like the optimiser comparison: each design set is written to
//! `designs/<bump>.json` and each scenario's results to `scenarios/<id>.json`, atomically, when
//! they finish; a rerun into the same folder reuses the files whose inputs key matches.
//! `--shard k/N` runs every N-th scenario (each shard optimises, or reuses, the designs it
//! needs; they are deterministic); the tables and figures are written by the run that finds
//! every scenario present, e.g. a last unsharded rerun into the shared folder.

pub mod definition;
pub mod designs;
pub mod objectives;
pub mod plots;
pub mod report;
pub mod scenario;

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Instant;

use crate::study::error::{Context, Result};
use rayon::prelude::*;

use self::definition::{Bump, RobustnessStudy};
use self::designs::{design_key, optimise_designs, DesignSet};
use self::scenario::{run_scenario, scenarios, Group, ScenarioResult};
use super::definition::Shard;
use super::io::{read_stored_json, write_json_atomic};

/// How to run the robustness study.
#[derive(Clone, Debug)]
pub struct RobustnessOptions {
    /// The validated study (full or quick).
    pub study: RobustnessStudy,
    /// Results folder.
    pub out: PathBuf,
    /// Only this slice of the scenarios.
    pub shard: Option<Shard>,
    /// Raised by Ctrl-C: no new scenario starts.
    pub interrupt: Arc<AtomicBool>,
}

/// What a run did.
#[derive(Clone, Debug, Default)]
pub struct RobustnessOutcome {
    /// Scenarios run now.
    pub finished: usize,
    /// Scenarios reused from the folder.
    pub skipped: usize,
    /// Scenarios of the study still missing in the folder (tables not written while > 0).
    pub missing: usize,
    /// Files of tables and figures written.
    pub written: Vec<String>,
    /// Wall seconds.
    pub wall_seconds: f64,
}

/// The bumps whose designs the scenarios need.
fn design_cases(study: &RobustnessStudy) -> Vec<Bump> {
    let mut cases = study.bumps.clone();
    if !study.road_classes.is_empty() && !cases.contains(&study.road_design_case) {
        cases.push(study.road_design_case);
    }
    cases
}

/// The design sets, from the folder or optimised now (in parallel over the cases).
fn load_or_optimise_designs(study: &RobustnessStudy, out: &Path) -> Result<Vec<DesignSet>> {
    design_cases(study)
        .into_par_iter()
        .map(|bump| {
            let path = out.join("designs").join(format!("{}.json", bump.name()));
            if let Some(set) =
                read_stored_json::<DesignSet>(&path).filter(|s| s.key == design_key(study, bump))
            {
                return Ok(set);
            }
            let set = optimise_designs(study, bump)
                .within(|| format!("optimising the designs on the {} bump", bump.name()))?;
            write_json_atomic(&path, &set)?;
            Ok(set)
        })
        .collect()
}

/// The inputs key of the scenario files.
fn scenario_key(study: &RobustnessStudy, designs: &[DesignSet]) -> String {
    let keys: Vec<&str> = designs.iter().map(|d| d.key.as_str()).collect();
    let names: Vec<&str> = study.designs.iter().map(|d| d.name()).collect();
    format!(
        "{} | designs={} end_stop={} road_length={} road_seed={} integrators=stable steps=step_for_speed | {:?}",
        keys.join(" | "),
        names.join(","),
        study.end_stop_m,
        study.road_length_m,
        study.road_seed,
        designs
            .iter()
            .map(|d| (&d.passive, &d.schedule))
            .collect::<Vec<_>>()
    )
}

/// Runs the study into `opts.out`.
pub fn run_robustness(opts: &RobustnessOptions) -> Result<RobustnessOutcome> {
    let wall = Instant::now();
    let study = &opts.study;
    let designs = load_or_optimise_designs(study, &opts.out)?;
    let key = scenario_key(study, &designs);
    let all = scenarios(study);
    let path = |id: &str| opts.out.join("scenarios").join(format!("{id}.json"));
    let existing =
        |id: &str| read_stored_json::<ScenarioResult>(&path(id)).filter(|r| r.key == key);
    let mine: Vec<_> = all
        .iter()
        .enumerate()
        .filter(|(i, _)| opts.shard.is_none_or(|s| s.contains(*i)))
        .map(|(_, s)| s)
        .collect();
    let todo: Vec<_> = mine.iter().filter(|s| existing(&s.id).is_none()).collect();
    let skipped = mine.len() - todo.len();
    let finished: Vec<bool> = todo
        .par_iter()
        .map(|s| -> Result<bool> {
            if opts.interrupt.load(Ordering::Relaxed) {
                return Ok(false);
            }
            let result =
                run_scenario(study, s, &designs, &key).within(|| format!("scenario {}", s.id))?;
            write_json_atomic(&path(&s.id), &result)?;
            eprintln!(
                "robustness: {} done ({:.1} CPU s)",
                s.id, result.cpu_seconds
            );
            Ok(true)
        })
        .collect::<Result<_>>()?;
    let results: Vec<ScenarioResult> = all.iter().filter_map(|s| existing(&s.id)).collect();
    let missing = all.len() - results.len();
    let mut written = Vec::new();
    if missing == 0 {
        written = report::write_all(study, &designs, &results, &opts.out)?;
        write_json_atomic(
            &opts.out.join("robustness.json"),
            &serde_json::json!({ "study": study, "designs": designs, "scenarios": results }),
        )?;
        written.push("robustness.json".into());
    }
    Ok(RobustnessOutcome {
        finished: finished.iter().filter(|&&f| f).count(),
        skipped,
        missing,
        written,
        wall_seconds: wall.elapsed().as_secs_f64(),
    })
}

/// The results of one group, in study order.
pub fn group_results(results: &[ScenarioResult], group: Group) -> Vec<&ScenarioResult> {
    results
        .iter()
        .filter(|r| r.scenario.group == group)
        .collect()
}
