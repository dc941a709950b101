//! Integration tests of the paper's criteria (eq. 16, 17, 22; docs/design.md#8-criteria) on
//! synthetic signals: extrema against an independent brute-force computation, and step-size
//! independence.

use seatopt::objective::criteria::{
    dominant_extrema, lobe_extrema, mean_square, omega1, omega2, omega_ref, trapezoid_weights,
};
use std::f64::consts::PI;

/// Sampled signal on t_k = k·dt, k = 0..=n, with its times.
fn sample(n: usize, dt: f64, f: &impl Fn(f64) -> f64) -> (Vec<f64>, Vec<f64>) {
    let times: Vec<f64> = (0..=n).map(|k| k as f64 * dt).collect();
    let a = times.iter().map(|&t| f(t)).collect();
    (times, a)
}

/// Roots of the continuous `f` on [0, t_e]: sign changes on a grid 20× finer than the
/// sampling, refined by bisection. Independent of the samples' signs.
fn analytic_roots(f: &impl Fn(f64) -> f64, t_e: f64, dt: f64) -> Vec<f64> {
    let m = (t_e / dt).round() as usize * 20;
    let h = t_e / m as f64;
    let mut roots = Vec::new();
    for j in 0..m {
        let (mut lo, mut hi) = (j as f64 * h, (j + 1) as f64 * h);
        if f(lo).signum() == f(hi).signum() {
            continue;
        }
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if f(mid).signum() == f(lo).signum() {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        roots.push(0.5 * (lo + hi));
    }
    roots
}

/// Brute force: lobes are the intervals between analytic roots; each offers the grid sample
/// of largest |a| inside it (first one on ties).
fn brute_force_lobe_extrema(a: &[f64], times: &[f64], roots: &[f64]) -> Vec<usize> {
    let mut edges = vec![f64::NEG_INFINITY];
    edges.extend_from_slice(roots);
    edges.push(f64::INFINITY);
    let mut out = Vec::new();
    for w in edges.windows(2) {
        let inside = (0..a.len()).filter(|&k| times[k] > w[0] && times[k] < w[1]);
        let mut best: Option<usize> = None;
        for k in inside {
            if best.is_none_or(|b| a[k].abs() > a[b].abs()) {
                best = Some(k);
            }
        }
        if let Some(b) = best {
            out.push(b);
        }
    }
    out
}

/// Two sines of commensurate frequencies with phases (no zero on the end samples).
fn two_sines(t: f64) -> f64 {
    1.0 * (2.0 * PI * 1.0 * t + 0.3).sin() + 0.8 * (2.0 * PI * 2.5 * t + 1.1).sin()
}

#[test]
fn two_sines_mean_square_is_the_sum_of_halves() {
    // Over t_e = 2 s both sines (1 Hz, 2.5 Hz) complete whole periods and are orthogonal.
    let t_e = 2.0;
    let n = 2000;
    let (times, a) = sample(n, t_e / n as f64, &two_sines);
    let w = trapezoid_weights(&times);
    let want = (1.0_f64.powi(2) + 0.8_f64.powi(2)) / 2.0;
    let got = mean_square(&a, &w, t_e);
    assert!((got - want).abs() < 1e-12 * want, "{got} vs {want}");
}

#[test]
fn two_sines_extrema_match_brute_force() {
    let t_e = 2.0;
    let n = 2000;
    let dt = t_e / n as f64;
    let (times, a) = sample(n, dt, &two_sines);
    let roots = analytic_roots(&two_sines, t_e, dt);
    let want = brute_force_lobe_extrema(&a, &times, &roots);
    // A lobe per root interval; the 0.8-amplitude 2.5 Hz sine adds crossings to the 1 Hz one.
    assert_eq!(want.len(), roots.len() + 1);
    assert!(want.len() > 4, "expected extra lobes, got {}", want.len());
    assert_eq!(lobe_extrema(&a), want);

    // Each candidate is a sampled local extremum of |a| (within a lobe) unless at an end.
    for &k in &want {
        if k > 0 && k < n {
            assert!(a[k].abs() >= a[k - 1].abs() && a[k].abs() >= a[k + 1].abs());
        }
    }

    // Dominant extrema: the n_e of largest |a| among the brute-force candidates.
    let n_e = 5;
    let mut sorted = want.clone();
    sorted.sort_by(|&i, &j| a[j].abs().partial_cmp(&a[i].abs()).unwrap());
    sorted.truncate(n_e);
    let got = dominant_extrema(&a, n_e);
    assert_eq!(got, sorted);
    let omega1_want: f64 = sorted.iter().map(|&k| a[k] * a[k]).sum();
    assert!((omega1(&a, &got, 2.0) - 2.0 * omega1_want).abs() < 1e-12);
}

/// A lobe train with flat tops: tanh(30 sin 2πft) is exactly ±1.0 in floating point over a
/// large part of each half-wave.
fn flat_top(t: f64) -> f64 {
    (30.0 * (2.0 * PI * 1.5 * t + 0.2).sin()).tanh()
}

#[test]
fn flat_tops_give_one_extremum_per_lobe() {
    let t_e = 3.0;
    for n in [3000, 12000] {
        let dt = t_e / n as f64;
        let (times, a) = sample(n, dt, &flat_top);
        // The plateau is real: many samples are exactly ±1.
        let plateau = a.iter().filter(|v| v.abs() == 1.0).count();
        assert!(plateau > n / 3, "plateau of {plateau} samples");
        // Lobes: the roots of sin(2π·1.5 t + 0.2) on [0, 3] (t = (kπ − 0.2)/(3π)).
        let roots = analytic_roots(&flat_top, t_e, dt);
        assert_eq!(roots.len(), 9);
        let lobes = lobe_extrema(&a);
        assert_eq!(lobes, brute_force_lobe_extrema(&a, &times, &roots));
        assert_eq!(lobes.len(), 10);
        // Nine full lobes peak at |a| = 1; the last, cut at t_e where the phase is 9π + 0.2,
        // peaks there at tanh(30 sin 0.2). Ω1 = 9 + tanh²(30 sin 0.2), whatever the step.
        let ex = dominant_extrema(&a, 10);
        let want = 9.0 + (30.0 * 0.2_f64.sin()).tanh().powi(2);
        assert!((omega1(&a, &ex, 1.0) - want).abs() < 1e-12);
        assert_eq!(ex[9], n);
    }
}

/// A smooth transient, like a seat's response to a bump: decaying 1.3 Hz plus a 3.1 Hz ripple.
fn smooth(t: f64) -> f64 {
    3.0 * (-0.8 * t).exp() * (2.0 * PI * 1.3 * t).sin() + 0.6 * (2.0 * PI * 3.1 * t + 0.4).sin()
}

/// Ω1, Ω2 and Ω_ref of `smooth` at step dt over t_e = 3 s, n_e = 10.
fn criteria_at(dt: f64) -> (f64, f64, f64) {
    let t_e = 3.0;
    let n = (t_e / dt).round() as usize;
    let (times, a) = sample(n, dt, &smooth);
    let w = trapezoid_weights(&times);
    let ex = dominant_extrema(&a, 10);
    (
        omega1(&a, &ex, 1.0),
        omega2(&a, &w, 1.0, t_e),
        omega_ref(&a, &w, &ex, t_e),
    )
}

#[test]
fn criteria_do_not_depend_on_the_step() {
    let (o1, o2, r) = criteria_at(4e-3);
    let (o1_fine, o2_fine, r_fine) = criteria_at(1e-3);
    for (coarse, fine, name) in [
        (o1, o1_fine, "Ω1"),
        (o2, o2_fine, "Ω2"),
        (r, r_fine, "Ω_ref"),
    ] {
        let change = (coarse - fine).abs() / fine;
        assert!(change < 5e-3, "{name}: {coarse} at dt, {fine} at dt/4");
    }
    // The signal really has at least 10 lobes, so n_e = 10 extrema are all used.
    let (_, a) = sample(3000, 1e-3, &smooth);
    assert!(lobe_extrema(&a).len() >= 10);
}
