//! Tests of the benchmark protocol over runs
//! (docs/design.md#11-certified-optima-and-the-benchmark-protocol): targets, hits and merits by
//! hand, the stale optimum, and the 1 %-of-f* table.
use super::*;

/// A run of case "c" (n = 2) from f(x₀) = 10 with history (cpu, sims, best).
fn run(optimiser: &str, history: &[(f64, f64, f64)]) -> BenchRun {
    let last = history[history.len() - 1];
    BenchRun {
        case: "c".into(),
        group: ("smooth".into(), "omega1".into()),
        optimiser: optimiser.into(),
        start: "reference".into(),
        dimension: 2,
        f_start: 10.0,
        f_best: last.2,
        history: history.to_vec(),
        total: Spent {
            cpu_seconds: last.0,
            simulation_equivalents: last.1,
        },
        termination: "converged".into(),
    }
}

#[test]
fn targets_from_f_star_hits_and_merits_by_hand() {
    // f* = 2, f0 = 10: f_0.1 = 2.8, f_0.01 = 2.08, f_0.001 = 2.008.
    let runs = [
        run("a", &[(1.0, 1.0, 10.0), (2.0, 5.0, 2.5), (4.0, 9.0, 2.05)]),
        run("b", &[(1.0, 1.0, 10.0), (3.0, 6.0, 3.0)]),
    ];
    let stored = BTreeMap::from([("c".to_string(), 2.0)]);
    let b = evaluate(&runs, &stored);
    assert!(b.stale.is_empty());
    let hit = |r: usize, t: usize| b.hits[r].hits[t].2.map(|s| s.cpu_seconds);
    assert_eq!(
        (hit(0, 0), hit(0, 1), hit(0, 2)),
        (Some(2.0), Some(4.0), None)
    );
    assert_eq!((hit(1, 0), hit(1, 1)), (None, None));
    // Optimiser a at τ = 1e-1: one run, hit at 2 CPU s / 5 simulations.
    let (_, _, m) = &b.merits[0];
    assert_eq!((m.art_cpu_seconds, m.art_simulations), (2.0, 5.0));
    // Optimiser b never succeeds: aRT ∞.
    let (o, _, m) = &b.merits[3];
    assert_eq!((o.as_str(), m.art_cpu_seconds), ("b", f64::INFINITY));
}

#[test]
fn one_percent_table_times_the_reference_runs_by_hand() {
    // f* = 2: within 1 % means f ≤ 2.02. a gets there at 2.5 CPU s (≤ 3: counted),
    // b at 4 CPU s (not counted), c never; c's Latin-hypercube run is not timed.
    let mut lhs = run("c", &[(0.5, 1.0, 10.0), (1.0, 2.0, 2.0)]);
    lhs.start = "lhs-1".into();
    let mut other = run("a", &[(1.0, 1.0, 10.0)]);
    other.case = "d".into();
    let runs = [
        run("a", &[(1.0, 1.0, 10.0), (2.0, 5.0, 2.03), (2.5, 6.0, 2.02)]),
        other,
        run("b", &[(1.0, 1.0, 10.0), (4.0, 6.0, 2.01)]),
        run("c", &[(1.0, 1.0, 10.0), (3.0, 6.0, 2.1)]),
        lhs,
    ];
    let b = evaluate(
        &runs,
        &BTreeMap::from([("c".to_string(), 2.0), ("d".to_string(), 1.0)]),
    );
    let md = one_percent_table(&runs, &b);
    // One row per case, however its runs are ordered.
    let rows = |id: &str| md.lines().filter(|l| l.starts_with(id)).count();
    assert_eq!((rows("| c |"), rows("| d |")), (1, 1), "{md}");
    assert!(md.contains("| c | 2.50 | 4.00 | — |"), "{md}");
    assert!(
        md.contains("| cases within 3 CPU s | 1 of 2 | 0 of 2 | 0 of 2 |"),
        "{md}"
    );
}

#[test]
fn a_run_below_f_star_makes_it_stale_and_becomes_f_star() {
    let runs = [run("a", &[(1.0, 1.0, 10.0), (2.0, 4.0, 1.0)])];
    let stored = BTreeMap::from([("c".to_string(), 2.0)]);
    let b = evaluate(&runs, &stored);
    assert_eq!(b.stale.len(), 1);
    assert_eq!(
        (b.stale[0].1.value, b.stale[0].1.found_by.as_str()),
        (1.0, "a")
    );
    assert_eq!(b.hits[0].f_star, 1.0);
    // With f* = 1 the run reaches every target at its last point.
    assert!(b.hits[0].hits.iter().all(|h| h.2.is_some()));
}
