//! The paper's Tables 1–2 and the verdicts on its patterns drawn from the certified optima
//! (docs/design.md#11-certified-optima-and-the-benchmark-protocol): Ω_ref after and Δ at x* of each
//! case, the paper's values beside, each optimiser's own Δ (reference start) beside that, with its
//! termination.

use std::fmt::Write as _;

use super::certify::BestKnownFile;
use super::report::PAPER;
use super::runner::RunFile;

/// Δ at x* of `bump`/`criterion`/`variables`, if stored.
fn delta(best: &BestKnownFile, bump: &str, criterion: &str, v: &str) -> Option<f64> {
    best.cases
        .iter()
        .find(|c| c.bump == bump && c.criterion == criterion && c.variables.to_string() == v)
        .map(|c| c.delta_percent)
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len().max(1) as f64
}

/// The Markdown section: one table per bump from f*, then the verdicts.
pub fn certified_tables(best: &BestKnownFile, runs: &[RunFile]) -> String {
    let mut md =
        String::from("## Tables 1–2 from the certified optima (studies/best-known.json)\n\n");
    // Each optimiser once, in the order of its first run (the runs come case by case).
    let mut optimisers: Vec<String> = Vec::new();
    for r in runs {
        let name = r.spec.optimiser.name();
        if !optimisers.iter().any(|o| o == name) {
            optimisers.push(name.to_string());
        }
    }
    for (k, paper) in PAPER.iter().enumerate() {
        let cases: Vec<_> = best.cases.iter().filter(|c| c.bump == paper.bump).collect();
        let Some(first) = cases.first() else { continue };
        let _ = writeln!(
            md,
            "### Table {} — {} bump at f*\n\nΩ_ref of the reference seat: ours {:.2}, paper {:.2}.\n",
            k + 1,
            paper.bump,
            first.omega_ref_reference,
            paper.before
        );
        let own: String = optimisers.iter().map(|o| format!(" Δ % {o} |")).collect();
        let _ = writeln!(
            md,
            "| objective function | Ω_ref at x* | Δ % at x* | Ω_ref (paper) | Δ % (paper) |{own}"
        );
        let _ = writeln!(
            md,
            "|---|---|---|---|---|{}",
            "---|".repeat(optimisers.len())
        );
        for (ci, criterion) in ["omega1", "omega2"].iter().enumerate() {
            for (vi, v) in ["d1", "d2", "d3"].iter().enumerate() {
                let Some(c) = cases
                    .iter()
                    .find(|c| c.criterion == *criterion && c.variables.to_string() == *v)
                else {
                    continue;
                };
                let (pa, pd) = paper.after[ci][vi];
                let cells: String = optimisers
                    .iter()
                    .map(|o| {
                        runs.iter()
                            .find(|r| {
                                r.spec.case.id() == c.case
                                    && r.spec.optimiser.name() == o
                                    && r.spec.start == 0
                            })
                            .map_or(" — |".to_string(), |r| {
                                format!(
                                    " {:.2} ({}) |",
                                    r.record.delta_percent, r.record.termination
                                )
                            })
                    })
                    .collect();
                let name = if ci == 0 { "Ω1" } else { "Ω2" };
                let _ = writeln!(
                    md,
                    "| {name}({v}) | {:.2} | {:.2} | {pa:.2} | {pd:.2} |{cells}",
                    c.omega_ref, c.delta_percent
                );
            }
        }
        md.push('\n');
    }
    md.push_str(&verdicts(best));
    md
}

/// The paper's patterns, judged at f*.
pub fn verdicts(best: &BestKnownFile) -> String {
    let mut md = String::from("### Which of the paper's patterns hold at f*\n\n");
    let holds = |b: bool| if b { "holds" } else { "does not hold" };
    let mut bump_means = Vec::new();
    for paper in &PAPER {
        let mut crit = Vec::new();
        for criterion in ["omega1", "omega2"] {
            let d: Vec<f64> = ["d1", "d2", "d3"]
                .iter()
                .map(|v| delta(best, paper.bump, criterion, v).unwrap_or(f64::NAN))
                .collect();
            let _ = writeln!(
                md,
                "- {} bump, {criterion}: Δ(d1, d2, d3) = {:.1}, {:.1}, {:.1} % — d3 best: **{}**.",
                paper.bump,
                d[0],
                d[1],
                d[2],
                holds(d[2] >= d[0] && d[2] >= d[1])
            );
            crit.push(mean(&d));
        }
        let _ = writeln!(
            md,
            "- {} bump: mean Δ Ω1 {:.1} %, Ω2 {:.1} % — Ω2 better than Ω1: **{}**.",
            paper.bump,
            crit[0],
            crit[1],
            holds(crit[1] > crit[0])
        );
        bump_means.push(mean(&crit));
    }
    if bump_means.len() == 2 {
        let _ = writeln!(
            md,
            "- Mean Δ smooth {:.1} %, sharp {:.1} % — larger improvement on the sharp bump: **{}**.",
            bump_means[0],
            bump_means[1],
            holds(bump_means[1] > bump_means[0])
        );
    }
    md
}
