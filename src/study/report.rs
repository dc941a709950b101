//! The study's tables (docs/design.md#10-outputs; paper Tables 1–2, eq. 23): the paper's Tables 1–2
//! with its values beside ours, the optimiser comparison, the account of which patterns hold and
//! why, tables.csv (reproducible: no timings), timings.csv and results.json.

use std::fmt::Write as _;
use std::path::Path;

use serde::Serialize;

use super::definition::{RunSpec, StudyDefinition};
use super::error::{Result, StudyError};
use super::io::{write_json_atomic, write_text_atomic};
use super::runner::{read_reference, read_run, run_path, ReferenceFile, RunFile};
use super::spectrum::{mean_square_share_below, natural_frequency};
use crate::objective::variables::VariableSet;
use crate::objective::CriterionKind;
use crate::optimise::{OptimiserKind, Termination};
use crate::simulation::road::Road;

/// The paper's values (its Tables 1–2): Ω_ref before, and (after, Δ %) for Ω1 then Ω2 × d1–d3.
pub struct PaperTable {
    /// Road.
    pub bump: &'static str,
    /// Ω_ref of the reference seat.
    pub before: f64,
    /// (Ω_ref after, Δ %) per criterion (Ω1, Ω2) and variable set (d1, d2, d3).
    pub after: [[(f64, f64); 3]; 2],
    /// Mean Δ per criterion, %.
    pub mean: [f64; 2],
}

/// The paper's Tables 1 (smooth) and 2 (sharp).
pub const PAPER: [PaperTable; 2] = [
    PaperTable {
        bump: "smooth",
        before: 13.94,
        after: [
            [(6.88, 50.65), (5.86, 57.96), (5.14, 63.13)],
            [(6.50, 53.37), (4.96, 64.42), (4.66, 66.57)],
        ],
        mean: [57.25, 61.45],
    },
    PaperTable {
        bump: "sharp",
        before: 153.97,
        after: [
            [(71.10, 53.82), (41.19, 73.25), (36.22, 76.22)],
            [(74.18, 51.82), (41.35, 73.14), (24.63, 84.00)],
        ],
        mean: [67.76, 69.65],
    },
];

/// All runs of a study, loaded.
pub struct StudyResults {
    /// The definition.
    pub definition: StudyDefinition,
    /// Runs from the reference design, in definition order (the paper's tables).
    pub runs: Vec<RunFile>,
    /// Every run, every start included (the benchmark protocol).
    pub all_runs: Vec<RunFile>,
    /// One reference per road, in definition order.
    pub references: Vec<ReferenceFile>,
}

impl StudyResults {
    /// Loads every run of `def` from `dir`; errors list the missing ones.
    pub fn load(def: &StudyDefinition, dir: &Path, key: &str) -> Result<Self> {
        let specs = def.runs();
        let mut runs = Vec::new();
        let mut missing = Vec::new();
        for spec in &specs {
            match read_run(&run_path(dir, &spec.id()), key) {
                Some(r) => runs.push(r),
                None => missing.push(spec.id()),
            }
        }
        if !missing.is_empty() {
            return Err(StudyError::Results(format!(
                "{}: {} of {} runs missing or from other inputs: {}",
                dir.display(),
                missing.len(),
                specs.len(),
                missing.join(", ")
            )));
        }
        let references = def
            .bumps
            .iter()
            .map(|b| read_reference(dir, b))
            .collect::<Result<_>>()?;
        Ok(Self {
            definition: def.clone(),
            runs: runs.iter().filter(|r| r.spec.start == 0).cloned().collect(),
            all_runs: runs,
            references,
        })
    }

    /// The run of a case and optimiser.
    pub fn run(
        &self,
        bump: &Road,
        criterion: CriterionKind,
        variables: VariableSet,
        optimiser: OptimiserKind,
    ) -> Option<&RunFile> {
        self.runs.iter().find(|r| {
            r.spec.case.bump == *bump
                && r.spec.case.criterion == criterion
                && r.spec.case.variables == variables
                && r.spec.optimiser == optimiser
        })
    }

    /// The optimiser whose results fill the paper's tables: Hooke–Jeeves if run, else the first.
    pub fn paper_optimiser(&self) -> OptimiserKind {
        let o = &self.definition.optimisers;
        OptimiserKind::named("hooke-jeeves")
            .filter(|hj| o.contains(hj))
            .unwrap_or(o[0])
    }

    /// CPU seconds at which a run's best criterion came within 1 % of the best any optimiser
    /// found for its case.
    pub fn cpu_to_best(&self, run: &RunFile) -> Option<f64> {
        let case = &run.spec.case;
        let best = self
            .runs
            .iter()
            .filter(|r| r.spec.case == *case)
            .map(|r| r.record.criterion_best)
            .fold(f64::INFINITY, f64::min);
        let target = best + 0.01 * best.abs();
        run.record
            .history
            .iter()
            .find(|h| h.best_criterion <= target)
            .map(|h| h.cpu_seconds)
    }
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len() as f64
}

/// Writes tables.md, tables.csv, timings.csv and results.json into `out`.
pub fn write_tables(
    results: &StudyResults,
    out: &Path,
    budget: f64,
    wall_seconds: Option<f64>,
) -> Result<()> {
    let mut md = String::new();
    writeln!(md, "# Study '{}': results\n", results.definition.name)?;
    let regenerate = if results.definition == StudyDefinition::default_study() {
        "`cargo run --release --bin study -- compare-optimisers`".to_string()
    } else {
        let name = &results.definition.name;
        format!("`study compare-optimisers --study <the definition of \"{name}\"> --out <this results folder>`")
    };
    let manoeuvre = &results.definition.manoeuvre;
    writeln!(md, "Program version {}; budget {budget} simulation-equivalents per run; integrator {}, step {} s. Regenerate with {regenerate}.\n", env!("CARGO_PKG_VERSION"), manoeuvre.integrator.name(), manoeuvre.step)?;
    let rules: Vec<String> = results
        .definition
        .optimiser_settings
        .iter()
        .filter(|(_, s)| !s.is_empty())
        .map(|(name, s)| {
            let list: Vec<String> = s.iter().map(|(k, v)| format!("{k} = {v:e}")).collect();
            format!("{name}: {}", list.join(", "))
        })
        .collect();
    if !rules.is_empty() {
        writeln!(
            md,
            "Optimiser settings of the study (the rest at their documented defaults): {}.\n",
            rules.join("; ")
        )?;
    }
    paper_tables(results, &mut md)?;
    optimiser_table(results, &mut md)?;
    stopping_table(results, &mut md)?;
    patterns(results, &mut md)?;
    if let Some(w) = wall_seconds {
        writeln!(
            md,
            "\nWall time of the run that produced these files: {w:.0} s."
        )?;
    }
    write_text_atomic(&out.join("tables.md"), &md)?;
    write_text_atomic(&out.join("tables.csv"), &tables_csv(results))?;
    write_text_atomic(&out.join("timings.csv"), &timings_csv(results))?;
    write_results_json(results, out, budget)
}

fn paper_tables(results: &StudyResults, md: &mut String) -> Result<()> {
    let method = results.paper_optimiser();
    for (k, paper) in PAPER.iter().enumerate() {
        let Some(bump) = results
            .definition
            .bumps
            .iter()
            .find(|b| b.name() == paper.bump)
        else {
            continue;
        };
        let reference = &results.references[results
            .definition
            .bumps
            .iter()
            .position(|b| b == bump)
            .expect("bump listed")];
        writeln!(
            md,
            "## Table {} — {} bump ({})\n",
            k + 1,
            paper.bump,
            method.name()
        )?;
        writeln!(md, "Ω_ref of the reference seat (c = 90 000 N/m, d = 1500 N·s/m): ours {:.2}, paper {:.2}.\n", reference.metrics.omega_ref, paper.before)?;
        writeln!(md, "| objective function | Ω_ref after (ours) | Δ % (ours) | mean Δ % (ours) | Ω_ref after (paper) | Δ % (paper) | mean Δ % (paper) |")?;
        writeln!(md, "|---|---|---|---|---|---|---|")?;
        for (ci, criterion) in [CriterionKind::Omega1, CriterionKind::Omega2]
            .into_iter()
            .enumerate()
        {
            let deltas: Vec<f64> = VariableSet::ALL
                .iter()
                .filter_map(|&v| results.run(bump, criterion, v, method))
                .map(|r| r.record.delta_percent)
                .collect();
            for (vi, v) in VariableSet::ALL.into_iter().enumerate() {
                let Some(run) = results.run(bump, criterion, v, method) else {
                    continue;
                };
                let mean_cell = if vi == 0 {
                    format!("{:.2}", mean(&deltas))
                } else {
                    String::new()
                };
                let paper_mean = if vi == 0 {
                    format!("{:.2}", paper.mean[ci])
                } else {
                    String::new()
                };
                let (pa, pd) = paper.after[ci][vi];
                let name = if criterion == CriterionKind::Omega1 {
                    "Ω1"
                } else {
                    "Ω2"
                };
                writeln!(md, "| {name}({v}) | {:.2} | {:.2} | {mean_cell} | {pa:.2} | {pd:.2} | {paper_mean} |", run.record.omega_ref_after, run.record.delta_percent)?;
            }
        }
        writeln!(md)?;
    }
    Ok(())
}

fn optimiser_table(results: &StudyResults, md: &mut String) -> Result<()> {
    writeln!(md, "## Optimiser comparison (equal budget per run)\n")?;
    writeln!(md, "CPU seconds count every thread a run used; \"to 1 %\" is when its best criterion first came within 1 % of the best any optimiser found for the case.\n")?;
    writeln!(md, "| case | optimiser | final Ω_ref | Δ % | criterion | simulations | CPU s | CPU s to 1 % of best |")?;
    writeln!(md, "|---|---|---|---|---|---|---|---|")?;
    for r in &results.runs {
        let to_best = results
            .cpu_to_best(r)
            .map_or("—".to_string(), |c| format!("{c:.1}"));
        writeln!(
            md,
            "| {} | {} | {:.2} | {:.2} | {:.4} | {:.0} | {:.1} | {to_best} |",
            r.spec.case.id(),
            r.spec.optimiser.name(),
            r.record.omega_ref_after,
            r.record.delta_percent,
            r.record.criterion_best,
            r.record.evaluations,
            r.record.cpu_seconds
        )?;
    }
    writeln!(md)?;
    Ok(())
}

/// How a run stopped: on the method's own rule (its step or convergence test), the method
/// giving up (a failed line search or subproblem, a failed objective), or the budget.
fn stopped_by(t: &Termination) -> usize {
    match t {
        Termination::StepTolerance | Termination::Converged(_) => 0,
        Termination::SolverFailed(_)
        | Termination::SubproblemFailed(_)
        | Termination::ObjectiveFailed(_) => 1,
        _ => 2,
    }
}

/// Per optimiser, over every run (all starts): how many stopped on their own rule, how many
/// the method itself ended otherwise, how many the budget stopped; the total in the last row.
fn stopping_table(results: &StudyResults, md: &mut String) -> Result<()> {
    writeln!(md, "## How the runs stopped (every start)\n")?;
    writeln!(md, "\"Own rule\": the method's step or convergence test; \"method gave up\": a line search or convex subproblem that failed; \"budget\": the simulation budget (or an iteration limit) ended the run.\n")?;
    writeln!(md, "| optimiser | runs | own rule | method gave up | budget | share on own rule | median simulations |")?;
    writeln!(md, "|---|---|---|---|---|---|---|")?;
    let mut total = [0usize; 3];
    let row = |md: &mut String, name: &str, counts: [usize; 3], sims: &mut Vec<f64>| {
        let n: usize = counts.iter().sum();
        sims.sort_by(f64::total_cmp);
        let median = sims.get(sims.len() / 2).copied().unwrap_or(0.0);
        writeln!(
            md,
            "| {name} | {n} | {} | {} | {} | {:.0} % | {median:.0} |",
            counts[0],
            counts[1],
            counts[2],
            100.0 * counts[0] as f64 / n.max(1) as f64
        )
    };
    let mut all_sims = Vec::new();
    for &o in &results.definition.optimisers {
        let mut counts = [0usize; 3];
        let mut sims = Vec::new();
        for r in results.all_runs.iter().filter(|r| r.spec.optimiser == o) {
            counts[stopped_by(&r.record.termination)] += 1;
            sims.push(r.record.evaluations);
        }
        (0..3).for_each(|k| total[k] += counts[k]);
        all_sims.extend_from_slice(&sims);
        row(md, o.name(), counts, &mut sims)?;
    }
    row(md, "all", total, &mut all_sims)?;
    writeln!(md)?;
    Ok(())
}

fn patterns(results: &StudyResults, md: &mut String) -> Result<()> {
    let method = results.paper_optimiser();
    writeln!(
        md,
        "## Which of the paper's patterns hold for this vehicle\n"
    )?;
    let mut bump_means = Vec::new();
    for bump in &results.definition.bumps {
        let mut crit_means = Vec::new();
        for criterion in [CriterionKind::Omega1, CriterionKind::Omega2] {
            let d: Vec<f64> = VariableSet::ALL
                .iter()
                .map(|&v| {
                    results
                        .run(bump, criterion, v, method)
                        .map_or(f64::NAN, |r| r.record.delta_percent)
                })
                .collect();
            let d3_best = d[2] >= d[0] && d[2] >= d[1];
            writeln!(
                md,
                "- {} bump, {}: Δ(d1, d2, d3) = {:.1}, {:.1}, {:.1} % — d3 best: **{}**.",
                bump.name(),
                criterion.name(),
                d[0],
                d[1],
                d[2],
                if d3_best { "holds" } else { "does not hold" }
            )?;
            crit_means.push(mean(&d));
        }
        writeln!(
            md,
            "- {} bump: mean Δ Ω1 {:.1} %, Ω2 {:.1} % — Ω2 better than Ω1: **{}**.",
            bump.name(),
            crit_means[0],
            crit_means[1],
            if crit_means[1] > crit_means[0] {
                "holds"
            } else {
                "does not hold"
            }
        )?;
        bump_means.push((bump.name(), mean(&crit_means)));
    }
    if let (Some(s), Some(h)) = (
        bump_means.iter().find(|b| b.0 == "smooth"),
        bump_means.iter().find(|b| b.0 == "sharp"),
    ) {
        writeln!(md, "- Mean Δ smooth {:.1} %, sharp {:.1} % — larger improvement on the sharp bump: **{}**.", s.1, h.1, if h.1 > s.1 { "holds" } else { "does not hold" })?;
    }
    evidence(results, md)
}

fn evidence(results: &StudyResults, md: &mut String) -> Result<()> {
    writeln!(md, "\n**Why.** A seat spring isolates only above √2·f_n of the seat on its spring. Where the cabin floor's motion lies below that, no seat setting can remove it, and the possible Δ is small:\n")?;
    for r in &results.references {
        let f_ref = 2f64.sqrt() * natural_frequency(r.seat_stiffness, r.seat_mass);
        let f_min = 2f64.sqrt() * natural_frequency(r.stiffness_lower_bound, r.seat_mass);
        let below_ref = mean_square_share_below(&r.cabin_acc, r.step, f_ref) * 100.0;
        let below_min = mean_square_share_below(&r.cabin_acc, r.step, f_min) * 100.0;
        writeln!(md, "- {} bump: {below_ref:.0} % of the cabin floor's mean-square acceleration lies below the reference seat's isolation frequency √2·f_n = {f_ref:.2} Hz, and {below_min:.0} % below {f_min:.2} Hz, the lowest the stiffness bounds allow (figures/cabin_spectrum_{}.svg).", r.bump.name(), r.bump.name())?;
    }
    writeln!(md, "\nThe paper's vehicle and bump shapes are not published, so its cabin motion — and with it how much a seat can gain — differs from ours; the model and the criteria are not tuned towards its numbers.")?;
    Ok(())
}

fn tables_csv(results: &StudyResults) -> String {
    let mut s = String::from("bump,criterion,variables,optimiser,omega_ref_before,omega_ref_after,delta_percent,criterion_before,criterion_after,simulation_equivalents,termination\n");
    for r in &results.runs {
        let c = &r.spec.case;
        let _ = writeln!(
            s,
            "{},{},{},{},{:.6},{:.6},{:.4},{:.6},{:.6},{:.3},{}",
            c.bump.name(),
            c.criterion.name(),
            c.variables,
            r.spec.optimiser.name(),
            r.record.omega_ref_before,
            r.record.omega_ref_after,
            r.record.delta_percent,
            r.record.criterion_start,
            r.record.criterion_best,
            r.record.evaluations,
            r.record.termination.to_string().replace(',', ";")
        );
    }
    s
}

fn timings_csv(results: &StudyResults) -> String {
    let mut s = String::from("run,cpu_seconds,cpu_seconds_to_1pct_of_best\n");
    for r in &results.runs {
        let to_best = results
            .cpu_to_best(r)
            .map_or(String::new(), |c| format!("{c:.3}"));
        let _ = writeln!(s, "{},{:.3},{to_best}", r.id, r.record.cpu_seconds);
    }
    s
}

#[derive(Serialize)]
struct ResultsJson<'a> {
    version: &'static str,
    definition: &'a StudyDefinition,
    budget: f64,
    key: &'a str,
    references: Vec<ReferenceSummary<'a>>,
    runs: Vec<RunSummary<'a>>,
}

#[derive(Serialize)]
struct ReferenceSummary<'a> {
    bump: &'a Road,
    metrics: &'a crate::objective::Metrics,
}

#[derive(Serialize)]
struct RunSummary<'a> {
    id: &'a str,
    spec: &'a RunSpec,
    names: &'a [String],
    record: &'a crate::optimise::RunRecord,
    omega_ref_trajectory: &'a [f64],
    metrics_before: &'a crate::objective::Metrics,
    metrics_after: &'a crate::objective::Metrics,
}

fn write_results_json(results: &StudyResults, out: &Path, budget: f64) -> Result<()> {
    let key = results.runs.first().map_or("", |r| r.key.as_str());
    let json = ResultsJson {
        version: env!("CARGO_PKG_VERSION"),
        definition: &results.definition,
        budget,
        key,
        references: results
            .references
            .iter()
            .map(|r| ReferenceSummary {
                bump: &r.bump,
                metrics: &r.metrics,
            })
            .collect(),
        runs: results
            .runs
            .iter()
            .map(|r| RunSummary {
                id: &r.id,
                spec: &r.spec,
                names: &r.names,
                record: &r.record,
                omega_ref_trajectory: &r.omega_ref_trajectory,
                metrics_before: &r.metrics_before,
                metrics_after: &r.metrics_after,
            })
            .collect(),
    };
    write_json_atomic(&out.join("results.json"), &json)
}
