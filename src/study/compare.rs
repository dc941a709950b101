//! `study compare-optimisers` and `study merge` (issue 6): run (a slice of) a study, then
//! build the tables and figures from the run files of one or more result folders.

use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

use anyhow::{bail, Context, Result};

use super::benchmark::write_benchmark;
use super::definition::{Shard, StudyDefinition};
use super::plots::write_figures;
use super::report::{write_tables, StudyResults};
use super::runner::{inputs_key, run_study, StudyOptions, StudyOutcome};

/// Options of `study compare-optimisers`.
#[derive(Clone, Debug)]
pub struct CompareOptions {
    /// Study file (None: the built-in paper study).
    pub study: Option<PathBuf>,
    /// Small budgets.
    pub quick: bool,
    /// Results folder.
    pub out: PathBuf,
    /// Figures folder.
    pub figures: PathBuf,
    /// Only one slice of the runs.
    pub shard: Option<Shard>,
    /// best-known.json for the benchmark protocol (DESIGN §11); skipped when absent.
    pub best_known: Option<PathBuf>,
}

/// What a compare-optimisers call did.
#[derive(Clone, Debug)]
pub struct CompareOutcome {
    /// The run counts.
    pub outcome: StudyOutcome,
    /// Whether the tables and figures were written.
    pub report_written: bool,
    /// Figure files written.
    pub figures: Vec<String>,
}

/// The study definition of a command.
pub fn load_definition(path: Option<&Path>) -> Result<StudyDefinition> {
    match path {
        None => Ok(StudyDefinition::default_study()),
        Some(p) => StudyDefinition::from_file(p),
    }
}

/// Runs the study (skipping finished runs) and, when every run is there, writes the report.
pub fn compare(opts: &CompareOptions, interrupt: Arc<AtomicBool>) -> Result<CompareOutcome> {
    let definition = load_definition(opts.study.as_deref())?;
    let study = StudyOptions {
        definition: definition.clone(),
        quick: opts.quick,
        out: opts.out.clone(),
        shard: opts.shard,
        interrupt,
    };
    let outcome = run_study(&study)?;
    if outcome.interrupted > 0 {
        return Ok(CompareOutcome {
            outcome,
            report_written: false,
            figures: Vec::new(),
        });
    }
    let budget = super::runner::budget(&study);
    let key = inputs_key(&definition, budget);
    match StudyResults::load(&definition, &opts.out, &key) {
        Ok(results) => {
            write_tables(&results, &opts.out, budget, Some(outcome.wall_seconds))?;
            let mut figures = write_figures(&results, &opts.figures)?;
            if let Some(path) = opts.best_known.as_ref().filter(|p| p.exists()) {
                let (names, stale) =
                    write_benchmark(&results.all_runs, path, &opts.out, &opts.figures)?;
                figures.extend(names);
                for (case, s) in stale {
                    eprintln!(
                        "f* for {case} is stale: {} found by {} (stored {}); rerun `study certify`",
                        s.value, s.found_by, s.f_star
                    );
                }
            }
            Ok(CompareOutcome {
                outcome,
                report_written: true,
                figures,
            })
        }
        Err(e) if opts.shard.is_some() => {
            let _ = e;
            Ok(CompareOutcome {
                outcome,
                report_written: false,
                figures: Vec::new(),
            })
        }
        Err(e) => Err(e),
    }
}

/// Copies the run files of `dirs` into `out/runs` and writes the report there.
pub fn merge(
    dirs: &[PathBuf],
    study: Option<&Path>,
    out: &Path,
    figures_dir: &Path,
) -> Result<Vec<String>> {
    let definition = load_definition(study)?;
    let runs_out = out.join("runs");
    std::fs::create_dir_all(&runs_out)
        .with_context(|| format!("creating {}", runs_out.display()))?;
    for dir in dirs {
        let runs = dir.join("runs");
        let entries =
            std::fs::read_dir(&runs).with_context(|| format!("cannot read {}", runs.display()))?;
        for entry in entries {
            let path = entry
                .with_context(|| format!("reading {}", runs.display()))?
                .path();
            if path.extension().is_some_and(|e| e == "json") {
                let target = runs_out.join(path.file_name().expect("file name"));
                if target != path {
                    std::fs::copy(&path, &target).with_context(|| {
                        format!("copying {} to {}", path.display(), target.display())
                    })?;
                }
            }
        }
    }
    for budget in [definition.budget, definition.quick_budget] {
        let key = inputs_key(&definition, budget);
        if let Ok(results) = StudyResults::load(&definition, out, &key) {
            write_tables(&results, out, budget, None)?;
            return write_figures(&results, figures_dir);
        }
    }
    let key = inputs_key(&definition, definition.budget);
    match StudyResults::load(&definition, out, &key) {
        Err(e) => Err(e.context("merge: the folders do not hold every run of the study")),
        Ok(_) => bail!("merge: inconsistent run files"),
    }
}
