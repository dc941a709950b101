//! `study compare-optimisers` and `study merge` (DESIGN §10): run (a slice of) a study, then
//! build the tables and figures from the run files of one or more result folders, and
//! summarise the best improvement Δ (paper eq. 23) per case.

use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

use crate::study::benchmark::{external_runs, write_benchmark};
use crate::study::definition::{Shard, StudyDefinition};
use crate::study::error::{Context, Result, StudyError};
use crate::study::plots::write_figures;
use crate::study::report::{write_tables, StudyResults};
use crate::study::runner::{inputs_key, run_study, StudyOptions, StudyOutcome};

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

/// The folder the figures go to: `figures` when given, else `figures/` for the default
/// results folder (the README's run, which refreshes the committed figures), else
/// `OUT/figures` (so a run into another folder leaves the committed figures alone).
pub fn figures_folder(out: Option<&Path>, figures: Option<&Path>) -> (PathBuf, PathBuf) {
    let default_out = PathBuf::from(DEFAULT_RESULTS);
    match (out, figures) {
        (out, Some(f)) => (out.map_or(default_out, Path::to_path_buf), f.to_path_buf()),
        (None, None) => (default_out, PathBuf::from(DEFAULT_FIGURES)),
        (Some(o), None) => (o.to_path_buf(), o.join("figures")),
    }
}

/// The default results folder.
pub const DEFAULT_RESULTS: &str = "results";
/// The committed figures folder, written by the default run.
pub const DEFAULT_FIGURES: &str = "figures";

/// The best run of one case.
#[derive(Clone, Debug, PartialEq)]
pub struct CaseBest {
    /// Case id, e.g. `sharp-omega2-d3`.
    pub case: String,
    /// Optimiser of the best run.
    pub optimiser: String,
    /// Its Δ, %.
    pub delta_percent: f64,
}

/// What a compare-optimisers (or merge) call did.
#[derive(Clone, Debug)]
pub struct CompareOutcome {
    /// The run counts.
    pub outcome: StudyOutcome,
    /// Whether the tables and figures were written.
    pub report_written: bool,
    /// Figure files written.
    pub figures: Vec<String>,
    /// The best Δ per case (empty when no report was written).
    pub best: Vec<CaseBest>,
}

/// The run with the largest Δ of every case, in definition order.
pub fn best_per_case(results: &StudyResults) -> Vec<CaseBest> {
    results
        .definition
        .cases()
        .iter()
        .filter_map(|case| {
            results
                .runs
                .iter()
                .filter(|r| r.spec.case == *case)
                .max_by(|a, b| a.record.delta_percent.total_cmp(&b.record.delta_percent))
                .map(|r| CaseBest {
                    case: case.id(),
                    optimiser: r.spec.optimiser.name().to_string(),
                    delta_percent: r.record.delta_percent,
                })
        })
        .collect()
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
    let definition = load_definition(opts.study.as_deref())?.for_quick(opts.quick);
    let study = StudyOptions {
        definition: definition.clone(),
        quick: opts.quick,
        out: opts.out.clone(),
        shard: opts.shard,
        interrupt,
    };
    let outcome = run_study(&study)?;
    let unreported = |outcome| CompareOutcome {
        outcome,
        report_written: false,
        figures: Vec::new(),
        best: Vec::new(),
    };
    if outcome.interrupted > 0 {
        return Ok(unreported(outcome));
    }
    let budget = crate::study::runner::budget(&study);
    let key = inputs_key(&definition, budget);
    match StudyResults::load(&definition, &opts.out, &key) {
        Ok(results) => {
            write_tables(&results, &opts.out, budget, Some(outcome.wall_seconds))?;
            let mut figures = write_figures(&results, &opts.figures)?;
            if let Some(path) = opts.best_known.as_ref().filter(|p| p.exists()) {
                let external = external_runs(&opts.out.join("runs"), &key, &definition)?;
                let (names, stale) =
                    write_benchmark(&results.all_runs, &external, path, &opts.out, &opts.figures)?;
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
                best: best_per_case(&results),
            })
        }
        // A slice alone does not hold every run: the tables wait for `merge`.
        Err(_) if opts.shard.is_some() => Ok(unreported(outcome)),
        Err(e) => Err(e),
    }
}

/// Copies the run files of `dirs` into `out/runs` and writes the report there.
pub fn merge(
    dirs: &[PathBuf],
    study: Option<&Path>,
    out: &Path,
    figures_dir: &Path,
) -> Result<CompareOutcome> {
    let definition = load_definition(study)?;
    let runs_out = out.join("runs");
    std::fs::create_dir_all(&runs_out).map_err(StudyError::io("creating", &runs_out))?;
    for dir in dirs {
        let runs = dir.join("runs");
        let entries = std::fs::read_dir(&runs).map_err(StudyError::io("cannot read", &runs))?;
        for entry in entries {
            let path = entry.map_err(StudyError::io("reading", &runs))?.path();
            if path.extension().is_some_and(|e| e == "json") {
                let target = runs_out.join(path.file_name().expect("file name"));
                if target != path {
                    let copying = format!("copying {} to", path.display());
                    std::fs::copy(&path, &target).map_err(StudyError::io(&copying, &target))?;
                }
            }
        }
    }
    for (budget, quick) in [(definition.budget, false), (definition.quick_budget, true)] {
        let definition = definition.for_quick(quick);
        let key = inputs_key(&definition, budget);
        if let Ok(results) = StudyResults::load(&definition, out, &key) {
            write_tables(&results, out, budget, None)?;
            return Ok(CompareOutcome {
                outcome: StudyOutcome {
                    skipped: results.runs.len(),
                    total: results.runs.len(),
                    ..StudyOutcome::default()
                },
                report_written: true,
                figures: write_figures(&results, figures_dir)?,
                best: best_per_case(&results),
            });
        }
    }
    let key = inputs_key(&definition, definition.budget);
    match StudyResults::load(&definition, out, &key) {
        Err(e) => Err(e).within(|| "merge: the folders do not hold every run of the study".into()),
        Ok(_) => Err(StudyError::Results("merge: inconsistent run files".into())),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn figures_go_under_the_results_folder_unless_told_or_the_default_run() {
        let p = |s: &str| PathBuf::from(s);
        let folders =
            |o: Option<&str>, f: Option<&str>| figures_folder(o.map(Path::new), f.map(Path::new));
        assert_eq!(folders(None, None), (p("results"), p("figures")));
        assert_eq!(
            folders(Some("/tmp/r"), None),
            (p("/tmp/r"), p("/tmp/r/figures"))
        );
        assert_eq!(folders(Some("/tmp/r"), Some("f")), (p("/tmp/r"), p("f")));
        assert_eq!(folders(None, Some("f")), (p("results"), p("f")));
    }
}
