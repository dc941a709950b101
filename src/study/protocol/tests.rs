//! The protocol's arithmetic on synthetic histories with hand-derived values
//! (docs/design.md#11-certified-optima-and-the-benchmark-protocol).

use super::*;

fn history() -> Vec<Progress> {
    // (cpu s, simulations, best so far)
    [
        (0.5, 1.0, 10.0),
        (1.0, 2.0, 8.0),
        (1.6, 3.0, 8.0),
        (2.0, 4.0, 5.0),
    ]
    .iter()
    .map(|&(c, s, b)| Progress {
        cpu_seconds: c,
        simulation_equivalents: s,
        best: b,
    })
    .collect()
}

fn spent(c: f64, s: f64) -> Spent {
    Spent {
        cpu_seconds: c,
        simulation_equivalents: s,
    }
}

#[test]
fn targets_and_runtime_to_target_by_hand() {
    // f* = 4, f(x0) = 10: f_0.5 = 7, f_0.1 = 4.6, f_1e-3 = 4.006.
    assert_eq!(target(4.0, 10.0, 0.5), 7.0);
    assert!((target(4.0, 10.0, 0.1) - 4.6).abs() < 1e-15);
    assert!((target(4.0, 10.0, 1e-3) - 4.006).abs() < 1e-15);
    let h = history();
    // 8 ≤ 7? no; 5 ≤ 7 at the 4th point.
    assert_eq!(runtime_to_target(&h, 7.0), Some(spent(2.0, 4.0)));
    // 8 ≤ 8 at the 2nd point (the first of equal values).
    assert_eq!(runtime_to_target(&h, 8.0), Some(spent(1.0, 2.0)));
    assert_eq!(runtime_to_target(&h, 10.0), Some(spent(0.5, 1.0)));
    assert_eq!(runtime_to_target(&h, 4.6), None);
    assert_eq!(runtime_to_target(&[], 4.6), None);
}

#[test]
fn average_runtime_counts_failures_cost() {
    let runs = [
        Attempt {
            hit: Some(spent(2.0, 20.0)),
            total: spent(10.0, 100.0),
        },
        Attempt {
            hit: Some(spent(4.0, 40.0)),
            total: spent(4.0, 40.0),
        },
        Attempt {
            hit: None,
            total: spent(6.0, 70.0),
        },
    ];
    // (2 + 4 + 6) / 2 successes = 6 CPU s; (20 + 40 + 70) / 2 = 65 simulations.
    assert_eq!(average_runtime(&runs, Measure::CpuSeconds), Some(6.0));
    assert_eq!(
        average_runtime(&runs, Measure::SimulationEquivalents),
        Some(65.0)
    );
    assert_eq!(
        average_runtime(&runs[2..], Measure::CpuSeconds),
        Some(f64::INFINITY)
    );
    assert_eq!(average_runtime(&[], Measure::CpuSeconds), None);
    let m = Merit::of(&runs, 200, 7).unwrap();
    assert_eq!((m.runs, m.successes), (3, 2));
    assert!((m.success_fraction() - 2.0 / 3.0).abs() < 1e-15);
    assert_eq!((m.art_cpu_seconds, m.art_simulations), (6.0, 65.0));
}

/// The exact bootstrap distribution of aRT over all 4⁴ equally likely resamples.
fn exact_distribution(runs: &[Attempt]) -> Vec<f64> {
    let n = runs.len();
    let mut out = Vec::new();
    for code in 0..n.pow(n as u32) {
        let (mut cost, mut succ, mut c) = (0.0, 0, code);
        for _ in 0..n {
            let r = &runs[c % n];
            c /= n;
            cost += r.hit.unwrap_or(r.total).cpu_seconds;
            succ += usize::from(r.hit.is_some());
        }
        out.push(if succ == 0 {
            f64::INFINITY
        } else {
            cost / succ as f64
        });
    }
    out
}

#[test]
fn bootstrap_interval_matches_the_exact_resampling_distribution() {
    let runs = [
        Attempt {
            hit: Some(spent(1.0, 1.0)),
            total: spent(9.0, 9.0),
        },
        Attempt {
            hit: Some(spent(3.0, 3.0)),
            total: spent(3.0, 3.0),
        },
        Attempt {
            hit: Some(spent(2.0, 2.0)),
            total: spent(2.0, 2.0),
        },
        Attempt {
            hit: None,
            total: spent(8.0, 8.0),
        },
    ];
    let (lo, hi) = bootstrap_interval(&runs, Measure::CpuSeconds, 20_000, 42).unwrap();
    // Same seed, same interval; the point estimate (14/3) lies inside.
    assert_eq!(
        bootstrap_interval(&runs, Measure::CpuSeconds, 20_000, 42),
        Some((lo, hi))
    );
    assert!(lo <= 14.0 / 3.0 && 14.0 / 3.0 <= hi);
    // Each bound is a 2.5 % / 97.5 % quantile of the exact distribution, to sampling error.
    let exact = exact_distribution(&runs);
    let cdf_below = |v: f64| exact.iter().filter(|&&x| x < v).count() as f64 / 256.0;
    let cdf_at = |v: f64| exact.iter().filter(|&&x| x <= v).count() as f64 / 256.0;
    for (b, p) in [(lo, 0.025), (hi, 0.975)] {
        assert!(exact.contains(&b), "{b} is not a resample's aRT");
        assert!(
            cdf_below(b) <= p + 0.005 && cdf_at(b) >= p - 0.005,
            "{b} at {p}"
        );
    }
    // All runs alike: the interval collapses to the value.
    let same = [runs[1]; 5];
    assert_eq!(
        bootstrap_interval(&same, Measure::CpuSeconds, 100, 1),
        Some((3.0, 3.0))
    );
}

#[test]
fn data_profile_is_a_step_per_success() {
    let p = data_profile(&[Some(3.0), None, Some(1.0), Some(3.0)]);
    assert_eq!(p, vec![(1.0, 0.25), (3.0, 0.5), (3.0, 0.75)]);
    assert!(data_profile(&[None, None]).is_empty());
}

#[test]
fn latin_hypercube_has_one_point_per_stratum() {
    let (lo, hi) = ([0.0, -2.0, 10.0], [1.0, 2.0, 10.5]);
    let pts = latin_hypercube(&lo, &hi, 7, 3);
    assert_eq!(pts.len(), 7);
    for j in 0..3 {
        let mut strata: Vec<usize> = pts
            .iter()
            .map(|p| ((p[j] - lo[j]) / (hi[j] - lo[j]) * 7.0).floor() as usize)
            .collect();
        strata.sort();
        assert_eq!(strata, (0..7).collect::<Vec<_>>(), "coordinate {j}");
    }
    assert_eq!(latin_hypercube(&lo, &hi, 7, 3), pts);
    assert_ne!(latin_hypercube(&lo, &hi, 7, 4), pts);
}

#[test]
fn stale_optimum_is_the_lowest_value_below_f_star() {
    let found = vec![
        ("hooke-jeeves".to_string(), 10.0),
        ("scp".to_string(), 9.0),
        ("lbfgs".to_string(), 9.5),
    ];
    let s = stale(9.8, &found, 1e-9).unwrap();
    assert_eq!((s.value, s.found_by.as_str()), (9.0, "scp"));
    assert_eq!(stale(9.0, &found, 1e-9), None);
    // A rounding-level improvement does not count.
    assert_eq!(stale(9.0 * (1.0 + 1e-12), &found, 1e-9), None);
}
