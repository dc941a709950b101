//! External optimisers' run files (docs/design.md#14-python-and-cluster-runs): runs written outside
//! the registry, e.g. by `python -m seatopt.external`, read into the benchmark protocol beside the
//! study's own.

use std::path::Path;

use serde::Deserialize;

use super::benchmark::BenchRun;
use super::definition::{Case, StudyDefinition};
use super::error::{Result, StudyError};
use crate::optimise::{OptimiserKind, RunRecord};

/// A run file of an optimiser outside the registry (e.g. scipy's, written by
/// `python -m seatopt.external`): the fields of [`RunFile`] the protocol reads, with the
/// optimiser's name as a plain string.
#[derive(Deserialize)]
struct ExternalRunFile {
    spec: ExternalSpec,
    key: String,
    record: RunRecord,
}

#[derive(Deserialize)]
struct ExternalSpec {
    case: Case,
    optimiser: String,
    #[serde(default)]
    start: usize,
}

/// The external optimisers' runs in `runs_dir` that belong to `definition`'s study: run
/// files with the study's `key`, one of its cases and starts, and an optimiser name the
/// registry does not know (the registered methods' files are read by the study itself).
/// In file-name order; a file that is not a run file is an error naming it.
pub fn external_runs(
    runs_dir: &Path,
    key: &str,
    definition: &StudyDefinition,
) -> Result<Vec<BenchRun>> {
    let cases: Vec<String> = definition.cases().iter().map(|c| c.id()).collect();
    // The study's own run files and its reference files are read by the study itself: skip
    // them by name rather than parse them again.
    let own: Vec<String> = definition.runs().iter().map(|r| r.id()).collect();
    let skipped = |p: &Path| {
        p.file_stem()
            .and_then(|s| s.to_str())
            .is_some_and(|s| s.starts_with("reference-") || own.iter().any(|id| id == s))
    };
    let mut paths: Vec<_> = match std::fs::read_dir(runs_dir) {
        Ok(entries) => entries
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|x| x == "json") && !skipped(p))
            .collect(),
        Err(_) => return Ok(Vec::new()),
    };
    paths.sort();
    let mut runs = Vec::new();
    for path in paths {
        let text = std::fs::read_to_string(&path).map_err(StudyError::io("cannot read", &path))?;
        let value: serde_json::Value =
            serde_json::from_str(&text).map_err(StudyError::json(&path, "not JSON"))?;
        let optimiser = value["spec"]["optimiser"].as_str().unwrap_or_default();
        if optimiser.is_empty() || OptimiserKind::named(optimiser).is_some() {
            continue; // another registered method's run (e.g. of a start beyond K)
        }
        let run: ExternalRunFile =
            serde_json::from_value(value).map_err(StudyError::json(&path, "not a run file"))?;
        if run.key == key
            && run.spec.start < definition.starts
            && cases.contains(&run.spec.case.id())
        {
            runs.push(BenchRun::from_record(
                &run.spec.case,
                &run.spec.optimiser,
                run.spec.start,
                &run.record,
            ));
        }
    }
    Ok(runs)
}
