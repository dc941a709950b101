//! The benchmark protocol over a study's runs
//! (docs/design.md#11-certified-optima-and-the-benchmark-protocol): targets f_τ relative to the
//! certified f* of `best-known.json`, each run's runtime to every target, aRT with bootstrap
//! intervals per optimiser and τ (`benchmark.md`, `benchmark.csv`), data profiles against CPU s and
//! simulation-equivalents/(n + 1), gap curves per bump × criterion, and the stale-optimum report
//! when a run beats f*.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

use serde::{Deserialize, Serialize};

use super::certify::BestKnownFile;
use super::definition::Case;
use super::error::Result;
use super::io::{write_json_atomic, write_text_atomic};
use super::protocol::{
    data_profile, runtime_to_target, stale, target, Attempt, Merit, Progress, Spent, Stale, TAUS,
};
use super::runner::RunFile;
use super::starts::StartPoint;
use crate::figures::profiles::{self, GapRun, Profile};
use crate::figures::{write_svg_grid, Figure};
use crate::optimise::HistoryPoint;
use crate::optimise::RunRecord;

/// Stale optima: (case id, what beat its f*).
pub type StaleOptima = Vec<(String, Stale)>;

/// Bootstrap resamples and seed of the intervals.
const RESAMPLES: usize = 2000;
const SEED: u64 = 11;

/// One run as the protocol sees it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BenchRun {
    /// Case id.
    pub case: String,
    /// Road short name and criterion name (for the gap figures).
    pub group: (String, String),
    /// Optimiser name.
    pub optimiser: String,
    /// Start label.
    pub start: String,
    /// Number of variables n.
    pub dimension: usize,
    /// Criterion at the start point.
    pub f_start: f64,
    /// Best criterion reached.
    pub f_best: f64,
    /// History (cost, best so far).
    pub history: Vec<(f64, f64, f64)>,
    /// Everything the run spent.
    pub total: Spent,
    /// Why it stopped.
    pub termination: String,
}

impl BenchRun {
    /// The protocol's view of a study run.
    pub fn of(run: &RunFile) -> Self {
        Self::from_record(
            &run.spec.case,
            run.spec.optimiser.name(),
            run.spec.start,
            &run.record,
        )
    }

    /// The protocol's view of the run of `optimiser` on `case` from start `start`.
    pub fn from_record(case: &Case, optimiser: &str, start: usize, r: &RunRecord) -> Self {
        BenchRun {
            case: case.id(),
            group: (case.bump.short_name(), case.criterion.name().to_string()),
            optimiser: optimiser.to_string(),
            start: StartPoint::of(&case.id(), start, 2).label(),
            dimension: r.x_best.len(),
            f_start: r.criterion_start,
            f_best: r.criterion_best,
            history: Self::history_of(&r.history),
            total: Spent {
                cpu_seconds: r.cpu_seconds,
                simulation_equivalents: r.evaluations,
            },
            termination: r.termination.to_string(),
        }
    }

    /// The history points of a run record.
    pub fn history_of(points: &[HistoryPoint]) -> Vec<(f64, f64, f64)> {
        points
            .iter()
            .map(|p| (p.cpu_seconds, p.simulation_equivalents, p.best_criterion))
            .collect()
    }

    fn progress(&self) -> Vec<Progress> {
        self.history
            .iter()
            .map(|&(c, s, b)| Progress {
                cpu_seconds: c,
                simulation_equivalents: s,
                best: b,
            })
            .collect()
    }
}

/// One run's runtime to each target τ.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TargetHits {
    /// f* used (the stored one, or the better value when stale).
    pub f_star: f64,
    /// Per τ: (τ, f_τ, runtime to f_τ or None).
    pub hits: Vec<(f64, f64, Option<Spent>)>,
}

/// The protocol's results over all runs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Benchmark {
    /// Per run (same order as the input), its target hits.
    pub hits: Vec<TargetHits>,
    /// Per optimiser and τ, the figures of merit.
    pub merits: Vec<(String, f64, Merit)>,
    /// Stale optima: (case, what beat it).
    pub stale: StaleOptima,
}

/// f* of `case` from `stored` (case id → f*), or the better value a run found (then
/// stale); without a stored value, the best of the runs.
fn f_star_of(
    case: &str,
    runs: &[BenchRun],
    stored: &BTreeMap<String, f64>,
) -> (f64, Option<Stale>) {
    let found: Vec<(String, f64)> = runs
        .iter()
        .filter(|r| r.case == case)
        .map(|r| (r.optimiser.clone(), r.f_best))
        .collect();
    match stored.get(case) {
        Some(&f) => match stale(f, &found, 1e-9) {
            Some(s) => (s.value, Some(s)),
            None => (f, None),
        },
        None => {
            let v = found.iter().map(|f| f.1).fold(f64::INFINITY, f64::min);
            (v, None)
        }
    }
}

/// Case id → f* of a best-known file.
pub fn stored_optima(best: &BestKnownFile) -> BTreeMap<String, f64> {
    best.cases
        .iter()
        .map(|c| (c.case.clone(), c.f_star))
        .collect()
}

/// Evaluates the protocol on `runs` against the stored optima (case id → f*).
pub fn evaluate(runs: &[BenchRun], stored: &BTreeMap<String, f64>) -> Benchmark {
    let mut stale_cases = Vec::new();
    let mut stars = BTreeMap::new();
    for r in runs {
        if !stars.contains_key(&r.case) {
            let (f, s) = f_star_of(&r.case, runs, stored);
            if let Some(s) = s {
                stale_cases.push((r.case.clone(), s));
            }
            stars.insert(r.case.clone(), f);
        }
    }
    let hits: Vec<TargetHits> = runs
        .iter()
        .map(|r| {
            let f_star = stars[&r.case];
            let h = r.progress();
            let hits = TAUS
                .iter()
                .map(|&tau| {
                    let ft = target(f_star, r.f_start, tau);
                    (tau, ft, runtime_to_target(&h, ft))
                })
                .collect();
            TargetHits { f_star, hits }
        })
        .collect();
    let mut optimisers: Vec<String> = runs.iter().map(|r| r.optimiser.clone()).collect();
    optimisers.dedup();
    optimisers.sort();
    optimisers.dedup();
    let mut merits = Vec::new();
    for o in &optimisers {
        for (t, &tau) in TAUS.iter().enumerate() {
            let attempts: Vec<Attempt> = runs
                .iter()
                .zip(&hits)
                .filter(|(r, _)| r.optimiser == *o)
                .map(|(r, h)| Attempt {
                    hit: h.hits[t].2,
                    total: r.total,
                })
                .collect();
            if let Some(m) = Merit::of(&attempts, RESAMPLES, SEED) {
                merits.push((o.clone(), tau, m));
            }
        }
    }
    Benchmark {
        hits,
        merits,
        stale: stale_cases,
    }
}

/// A number for the tables: "∞" for infinity, else 3 significant digits.
fn num(v: f64) -> String {
    if v.is_infinite() {
        "∞".into()
    } else {
        format!("{v:.3}")
    }
}

/// benchmark.md and benchmark.csv in `out`.
pub fn write_tables(runs: &[BenchRun], b: &Benchmark, out: &Path) -> Result<()> {
    let mut md = String::from(
        "# Benchmark (docs/design.md#11-certified-optima-and-the-benchmark-protocol)\n\n",
    );
    for (case, s) in &b.stale {
        let _ = writeln!(
            md,
            "**f\\* for {case} is stale: {:.6} found by {} (stored {:.6}); rerun `study certify` \
             and commit studies/best-known.json.**\n",
            s.value, s.found_by, s.f_star
        );
    }
    md.push_str(
        "Targets f_τ = f\\* + τ·(f(x₀) − f\\*). aRT: all cost spent (runtime to target for \
         the successes, everything for the failures) over the number of successes; \
         [95 % bootstrap interval].\n\n",
    );
    md.push_str("| optimiser | τ | runs | reached | aRT CPU s | aRT simulations |\n|---|---|---|---|---|---|\n");
    let mut csv = String::from(
        "optimiser,tau,runs,successes,success_fraction,art_cpu_s,art_cpu_s_lo,art_cpu_s_hi,\
         art_simulations,art_simulations_lo,art_simulations_hi\n",
    );
    for (o, tau, m) in &b.merits {
        let (cl, ch) = m.art_cpu_interval;
        let (sl, sh) = m.art_simulations_interval;
        let _ = writeln!(
            md,
            "| {o} | {tau:e} | {} | {}/{} | {} [{}, {}] | {} [{}, {}] |",
            m.runs,
            m.successes,
            m.runs,
            num(m.art_cpu_seconds),
            num(cl),
            num(ch),
            num(m.art_simulations),
            num(sl),
            num(sh)
        );
        let _ = writeln!(
            csv,
            "{o},{tau:e},{},{},{},{},{cl},{ch},{},{sl},{sh}",
            m.runs,
            m.successes,
            m.success_fraction(),
            m.art_cpu_seconds,
            m.art_simulations
        );
    }
    md.push_str(&one_percent_table(runs, b));
    md.push_str("\n| case | optimiser | start | f(x₀) | f best | f\\* | gap | reached τ | termination |\n|---|---|---|---|---|---|---|---|---|\n");
    for (r, h) in runs.iter().zip(&b.hits) {
        let gap = (r.f_best - h.f_star) / (r.f_start - h.f_star);
        let reached: Vec<String> = h
            .hits
            .iter()
            .filter(|x| x.2.is_some())
            .map(|x| format!("{:e}", x.0))
            .collect();
        let _ = writeln!(
            md,
            "| {} | {} | {} | {:.4} | {:.4} | {:.4} | {:.2e} | {} | {} |",
            r.case,
            r.optimiser,
            r.start,
            r.f_start,
            r.f_best,
            h.f_star,
            gap,
            if reached.is_empty() {
                "—".to_string()
            } else {
                reached.join(", ")
            },
            r.termination
        );
    }
    write_text_atomic(&out.join("benchmark.md"), &md)?;
    write_text_atomic(&out.join("benchmark.csv"), &csv)
}

/// The data profiles (one panel per τ) and the gap curves (one file per bump × criterion,
/// one panel per case); returns the file names written.
pub fn write_figures(runs: &[BenchRun], b: &Benchmark, dir: &Path) -> Result<Vec<String>> {
    let mut written = Vec::new();
    let mut optimisers: Vec<&str> = runs.iter().map(|r| r.optimiser.as_str()).collect();
    optimisers.sort();
    optimisers.dedup();
    for (file, label, per_n) in [
        ("data_profile_cpu.svg", "CPU time [s]", false),
        (
            "data_profile_evaluations.svg",
            "simulation-equivalents / (n + 1) [-]",
            true,
        ),
    ] {
        let panels: Vec<Figure> = TAUS
            .iter()
            .enumerate()
            .map(|(t, tau)| {
                let curves: Vec<Profile> = optimisers
                    .iter()
                    .map(|o| {
                        let costs: Vec<Option<f64>> = runs
                            .iter()
                            .zip(&b.hits)
                            .filter(|(r, _)| r.optimiser == *o)
                            .map(|(r, h)| {
                                h.hits[t].2.map(|s| match per_n {
                                    true => s.simulation_equivalents / (r.dimension + 1) as f64,
                                    false => s.cpu_seconds,
                                })
                            })
                            .collect();
                        Profile {
                            label: o.to_string(),
                            corners: data_profile(&costs),
                        }
                    })
                    .collect();
                profiles::data_profile(&format!("data profile, τ = {tau:e}"), label, &curves)
            })
            .collect();
        write_svg_grid(&panels, 3, &dir.join(file))?;
        written.push(file.to_string());
    }
    for g in first_seen(runs.iter().map(|r| &r.group)) {
        let cases = first_seen(
            runs.iter()
                .filter(|r| r.group == *g)
                .map(|r| r.case.as_str()),
        );
        let panels: Vec<Figure> = cases
            .iter()
            .map(|case| {
                let mut f_star = f64::NAN;
                let gap_runs: Vec<GapRun> = runs
                    .iter()
                    .zip(&b.hits)
                    .filter(|(r, _)| r.case == *case)
                    .map(|(r, h)| {
                        f_star = h.f_star;
                        GapRun {
                            label: r.optimiser.clone(),
                            f_start: r.f_start,
                            history: r.history.iter().map(|p| (p.0, p.2)).collect(),
                        }
                    })
                    .collect();
                profiles::gap_figure(case, "CPU time [s]", f_star, &gap_runs, 1e-6)
            })
            .collect();
        let file = format!("gap_{}_{}.svg", g.0, g.1);
        write_svg_grid(&panels, 3, &dir.join(&file))?;
        written.push(file);
    }
    Ok(written)
}

/// The distinct items in first-seen order (the study's runs, then the external ones, repeat
/// the cases and groups).
fn first_seen<T: PartialEq>(items: impl Iterator<Item = T>) -> Vec<T> {
    let mut out: Vec<T> = Vec::new();
    for x in items {
        if !out.contains(&x) {
            out.push(x);
        }
    }
    out
}

/// Relative distance to f* that [`one_percent_table`] times.
const WITHIN: f64 = 0.01;
/// CPU seconds [`one_percent_table`] counts the cases reached within.
const QUICKLY_CPU_S: f64 = 3.0;

/// Markdown: per case and optimiser, the CPU seconds its run from the reference seat took to
/// come within 1 % of f* (f ≤ f* + 0.01·|f*|), "—" if it never did, and per optimiser the
/// number of cases reached within 3 CPU s.
pub fn one_percent_table(runs: &[BenchRun], b: &Benchmark) -> String {
    let mut optimisers: Vec<&str> = runs.iter().map(|r| r.optimiser.as_str()).collect();
    optimisers.sort_unstable();
    optimisers.dedup();
    let cases = first_seen(runs.iter().map(|r| r.case.as_str()));
    let mut md = format!(
        "\nCPU s from the reference seat to within {:.0} % of f\\* (f ≤ f\\* + {WITHIN}·|f\\*|;          — never):\n\n| case |{}\n|---|{}\n",
        WITHIN * 100.0,
        optimisers.iter().map(|o| format!(" {o} |")).collect::<String>(),
        "---|".repeat(optimisers.len())
    );
    let mut quick = vec![0usize; optimisers.len()];
    for case in &cases {
        let _ = write!(md, "| {case} |");
        for (k, o) in optimisers.iter().enumerate() {
            let run = runs
                .iter()
                .zip(&b.hits)
                .find(|(r, _)| r.case == *case && r.optimiser == *o && r.start == "reference");
            let cpu = run.and_then(|(r, h)| {
                runtime_to_target(&r.progress(), h.f_star + WITHIN * h.f_star.abs())
                    .map(|s| s.cpu_seconds)
            });
            if cpu.is_some_and(|c| c <= QUICKLY_CPU_S) {
                quick[k] += 1;
            }
            let _ = write!(
                md,
                " {} |",
                cpu.map_or("—".to_string(), |c| format!("{c:.2}"))
            );
        }
        md.push('\n');
    }
    let _ = writeln!(
        md,
        "| cases within {QUICKLY_CPU_S} CPU s |{}",
        quick
            .iter()
            .map(|q| format!(" {q} of {} |", cases.len()))
            .collect::<String>()
    );
    md
}

/// Runs the protocol on a study's runs and the `external` optimisers' runs (see
/// [`super::external::external_runs`]) against `best_known` (a `best-known.json`): writes
/// benchmark.md, benchmark.csv and benchmark.json (every run's target hits) into `out`,
/// appends Tables 1–2 and the verdicts at f* to `out/tables.md`, and writes the figures into
/// `figures`; returns the figure names and the stale optima.
pub fn write_benchmark(
    runs: &[RunFile],
    external: &[BenchRun],
    best_known: &Path,
    out: &Path,
    figures: &Path,
) -> Result<(Vec<String>, StaleOptima)> {
    let best = BestKnownFile::read(best_known)?;
    let bench: Vec<BenchRun> = runs
        .iter()
        .map(BenchRun::of)
        .chain(external.iter().cloned())
        .collect();
    let b = evaluate(&bench, &stored_optima(&best));
    write_tables(&bench, &b, out)?;
    write_json_atomic(&out.join("benchmark.json"), &b)?;
    let names = write_figures(&bench, &b, figures)?;
    let tables = out.join("tables.md");
    if let Ok(md) = std::fs::read_to_string(&tables) {
        let section = super::certified::certified_tables(&best, runs);
        write_text_atomic(&tables, &format!("{md}\n{section}"))?;
    }
    Ok((names, b.stale))
}

#[cfg(test)]
mod tests;
