//! Convergence per CPU second of the four optimisers on one case (docs/design.md#9-optimisers,
//! #11-certified-optima-and-the-benchmark-protocol): the sharp bump, Ω2, d3, one equal budget. A
//! bench target (not criterion: one run per method is the measurement) that prints, per method,
//! Ω_ref and the CPU seconds at which it reached given fractions of the best improvement any method
//! found, and the final Δ.
//!
//! `cargo bench --bench optimisers` (budget 200); `SEATOPT_BENCH_BUDGET=400 cargo bench …`.

#[path = "../tests/common/mod.rs"]
mod common;

use common::sharp_bump;
use seatopt::model::Model;
use seatopt::objective::variables::VariableSet;
use seatopt::objective::CriterionKind;
use seatopt::optimise::OptimiserKind;
use seatopt::simulation::manoeuvre::ManoeuvreSettings;
use seatopt::study::case::{case_settings, run_case, CaseRun};

fn main() {
    let budget: f64 = std::env::var("SEATOPT_BENCH_BUDGET")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(200.0);
    let model = Model::default_vehicle();
    let settings = ManoeuvreSettings::default();
    let m = sharp_bump(&model);
    let runs: Vec<(OptimiserKind, CaseRun)> = OptimiserKind::all()
        .map(|k| {
            let s = case_settings(
                &model,
                CriterionKind::Omega2,
                VariableSet::D3,
                settings.duration,
            );
            (k, run_case(&m, s, k, budget, None, &mut []).expect("run"))
        })
        .collect();
    let before = runs[0].1.record.omega_ref_before;
    let best = runs
        .iter()
        .map(|(_, r)| r.record.omega_ref_after)
        .fold(f64::INFINITY, f64::min);
    println!("sharp bump, Ω2, d3, budget {budget} simulation-equivalents; Ω_ref before {before:.3}, best after {best:.3}");
    println!(
        "{:<14} {:>10} {:>8} {:>8} {:>12} {:>12} {:>12}",
        "optimiser", "Ω_ref", "Δ %", "CPU s", "CPU s→50 %", "CPU s→90 %", "Δ % per CPU s"
    );
    for (k, r) in &runs {
        let reach = |share: f64| {
            let target = before - share * (before - best);
            r.record
                .history
                .iter()
                .zip(&r.omega_ref_trajectory)
                .find(|(_, o)| **o <= target)
                .map_or("—".to_string(), |(h, _)| format!("{:.2}", h.cpu_seconds))
        };
        let rec = &r.record;
        println!(
            "{:<14} {:>10.3} {:>8.2} {:>8.2} {:>12} {:>12} {:>12.3}",
            k.name(),
            rec.omega_ref_after,
            rec.delta_percent,
            rec.cpu_seconds,
            reach(0.5),
            reach(0.9),
            rec.delta_percent / rec.cpu_seconds
        );
    }
}
