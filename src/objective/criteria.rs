//! The paper's criteria on a sampled seat acceleration (eq. 16, 17, 22; docs/design.md#8-criteria):
//! lobes and dominant extrema (one per lobe), Ω1, Ω2, Ω_ref, and the trapezoidal quadrature.

use std::ops::Range;

/// Trapezoidal quadrature weights for samples at `times`: ∫ f dt ≈ Σ w_k f_k.
pub fn trapezoid_weights(times: &[f64]) -> Vec<f64> {
    let n = times.len();
    let mut w = vec![0.0; n];
    for k in 1..n {
        let h = 0.5 * (times[k] - times[k - 1]);
        w[k - 1] += h;
        w[k] += h;
    }
    w
}

/// The lobes of `a`: maximal runs of samples of one strict sign (half-waves), as sample
/// ranges in time order. Exact zeros belong to no lobe (they end the current one).
pub fn lobes(a: &[f64]) -> Vec<Range<usize>> {
    let mut out = Vec::new();
    let mut start = 0;
    let mut sign = 0.0_f64;
    for (k, &v) in a.iter().enumerate() {
        let s = if v > 0.0 {
            1.0
        } else if v < 0.0 {
            -1.0
        } else {
            0.0
        };
        if s != sign {
            if sign != 0.0 {
                out.push(start..k);
            }
            sign = s;
            start = k;
        }
    }
    if sign != 0.0 {
        out.push(start..a.len());
    }
    out
}

/// One candidate per lobe ([`lobes`]): for each lobe, the index of its sample of largest
/// |a| (the first on a flat top), in time order.
pub fn lobe_extrema(a: &[f64]) -> Vec<usize> {
    lobes(a)
        .into_iter()
        .filter_map(|r| r.reduce(|b, k| if a[k].abs() > a[b].abs() { k } else { b }))
        .collect()
}

/// The n_e dominant extrema: of the lobe candidates, the `n_e` of largest |a|, ordered by
/// decreasing |a| (ties broken by time). Fewer if the signal has fewer lobes.
pub fn dominant_extrema(a: &[f64], n_e: usize) -> Vec<usize> {
    let mut c = lobe_extrema(a);
    c.sort_by(|&i, &j| a[j].abs().total_cmp(&a[i].abs()).then(i.cmp(&j)));
    c.truncate(n_e);
    c
}

/// Ω1 = c Σ_{i ∈ extrema} a_i² (eq. 16 without penalties).
pub fn omega1(a: &[f64], extrema: &[usize], c: f64) -> f64 {
    c * extrema.iter().map(|&i| a[i] * a[i]).sum::<f64>()
}

/// Ω2 = (c / t_e) (∫ a⁴ dt)^{1/4} (eq. 17 without penalties, as the paper writes it).
pub fn omega2(a: &[f64], weights: &[f64], c: f64, duration: f64) -> f64 {
    let i4: f64 = a.iter().zip(weights).map(|(v, w)| w * v.powi(4)).sum();
    c / duration * i4.powf(0.25)
}

/// Mean square (1/t_e) ∫ a² dt.
pub fn mean_square(a: &[f64], weights: &[f64], duration: f64) -> f64 {
    a.iter().zip(weights).map(|(v, w)| w * v * v).sum::<f64>() / duration
}

/// Ω_ref = (1/t_e) ∫ a² dt + Σ_{i ∈ extrema} |a_i| (eq. 22).
pub fn omega_ref(a: &[f64], weights: &[f64], extrema: &[usize], duration: f64) -> f64 {
    mean_square(a, weights, duration) + extrema.iter().map(|&i| a[i].abs()).sum::<f64>()
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    /// Samples of `f` on the uniform grid t_k = k·dt, k = 0..=n.
    fn sample(n: usize, dt: f64, f: impl Fn(f64) -> f64) -> (Vec<f64>, Vec<f64>) {
        let times: Vec<f64> = (0..=n).map(|k| k as f64 * dt).collect();
        let a = times.iter().map(|&t| f(t)).collect();
        (times, a)
    }

    fn assert_rel(got: f64, want: f64, tol: f64) {
        assert!(
            (got - want).abs() <= tol * want.abs(),
            "got {got}, want {want} (relative tolerance {tol})"
        );
    }

    #[test]
    fn trapezoid_weights_by_hand() {
        // Uniform grid: h/2, h, …, h, h/2.
        let w = trapezoid_weights(&[0.0, 0.5, 1.0, 1.5]);
        assert_eq!(w, vec![0.25, 0.5, 0.5, 0.25]);
        // Non-uniform grid 0, 1, 3: w = (1/2, 1/2 + 1, 1).
        let w = trapezoid_weights(&[0.0, 1.0, 3.0]);
        assert_eq!(w, vec![0.5, 1.5, 1.0]);
        // Exact for a linear function: ∫₀³ (2t + 1) dt = 12.
        let i: f64 = w.iter().zip([1.0, 3.0, 7.0]).map(|(w, f)| w * f).sum();
        assert!((i - 12.0).abs() < 1e-14);
        // Degenerate grids.
        assert_eq!(trapezoid_weights(&[2.0]), vec![0.0]);
        assert!(trapezoid_weights(&[]).is_empty());
    }

    #[test]
    fn sine_criteria_have_their_analytic_values() {
        // a = A sin(2π f t), f = 2 Hz over t_e = 3 s: 6 periods, 12 lobes; 100 samples per
        // period so that every peak t = (2j + 1)/(4f) lies on the grid.
        let (amp, freq, t_e, c) = (2.5, 2.0, 3.0, 0.7);
        let n = 600;
        let dt = t_e / n as f64;
        let (times, a) = sample(n, dt, |t| amp * (2.0 * PI * freq * t).sin());
        let w = trapezoid_weights(&times);

        // Trapezoid rule is exact (to rounding) for trigonometric polynomials over whole periods.
        let ms = mean_square(&a, &w, t_e);
        assert_rel(ms, amp * amp / 2.0, 1e-12);
        let omega2_exact = c / t_e * (3.0 * amp.powi(4) * t_e / 8.0).powf(0.25);
        assert_rel(omega2(&a, &w, c, t_e), omega2_exact, 1e-12);

        // One candidate per half-wave, at the peak sample, alternating in sign.
        let lobes: Vec<usize> = lobe_extrema(&a)
            .into_iter()
            .filter(|&k| a[k].abs() > 1e-9 * amp) // a rounding-level tail lobe at t_e
            .collect();
        assert_eq!(lobes.len(), 12);
        for (j, &k) in lobes.iter().enumerate() {
            let t_peak = (2 * j + 1) as f64 / (4.0 * freq);
            assert_eq!(k, (t_peak / dt).round() as usize, "lobe {j}");
            assert_rel(a[k], if j % 2 == 0 { amp } else { -amp }, 1e-12);
        }

        // n_e = 10 ≤ 12 lobes: Ω1 = C·n_e·A², Ω_ref = A²/2 + n_e·A.
        let ex = dominant_extrema(&a, 10);
        assert_eq!(ex.len(), 10);
        assert_rel(omega1(&a, &ex, c), c * 10.0 * amp * amp, 1e-12);
        assert_rel(
            omega_ref(&a, &w, &ex, t_e),
            amp * amp / 2.0 + 10.0 * amp,
            1e-12,
        );
    }

    #[test]
    fn fewer_lobes_than_n_e() {
        // Two periods of a shifted cosine: 5 lobes, n_e = 10 → all 5 are used.
        let (amp, t_e) = (1.5, 2.0);
        let n = 400;
        let dt = t_e / n as f64;
        let (times, a) = sample(n, dt, |t| amp * (2.0 * PI * (t + 0.1)).cos());
        let w = trapezoid_weights(&times);
        let ex = dominant_extrema(&a, 10);
        // cos(2π(t + 0.1)) changes sign at t = 0.15, 0.65, 1.15, 1.65: 5 lobes. The first
        // (t < 0.15) is cut at t = 0, where it peaks at A cos(0.2π); the other four hold their
        // full peaks ±A at t = 0.4, 0.9, 1.4, 1.9 (on the grid).
        assert_eq!(ex.len(), 5);
        let end = amp * (2.0 * PI * 0.1).cos();
        assert_eq!(*ex.last().unwrap(), 0);
        let want = amp * amp / 2.0 + 4.0 * amp + end;
        assert_rel(omega_ref(&a, &w, &ex, t_e), want, 1e-12);
        let want1 = 4.0 * amp * amp + end * end;
        assert_rel(omega1(&a, &ex, 1.0), want1, 1e-12);
    }

    #[test]
    fn dominant_extrema_order_and_ties() {
        let a = [1.0, -3.0, 2.0, -2.0, 0.5];
        // Each sample is its own lobe; by decreasing |a|, ties by time.
        assert_eq!(dominant_extrema(&a, 10), vec![1, 2, 3, 0, 4]);
        assert_eq!(dominant_extrema(&a, 2), vec![1, 2]);
        assert!(dominant_extrema(&a, 0).is_empty());
    }

    #[test]
    fn exact_zeros_end_lobes_and_belong_to_none() {
        let a = [0.0, 0.0, 1.0, 2.0, 0.0, 0.0, -3.0, -1.0, 0.0, 2.0, 0.0];
        assert_eq!(lobe_extrema(&a), vec![3, 6, 9]);
        // A zero between samples of one sign ends the lobe: two lobes.
        assert_eq!(lobe_extrema(&[1.0, 0.0, 2.0]), vec![0, 2]);
        // A flat top keeps its first sample.
        assert_eq!(lobe_extrema(&[1.0, 4.0, 4.0, 4.0, 1.0, -1.0]), vec![1, 5]);
        // The all-zero signal has no lobes and zero criteria.
        let z = [0.0; 5];
        let w = trapezoid_weights(&[0.0, 1.0, 2.0, 3.0, 4.0]);
        let ex = dominant_extrema(&z, 10);
        assert!(ex.is_empty());
        assert_eq!(omega1(&z, &ex, 1.0), 0.0);
        assert_eq!(omega2(&z, &w, 1.0, 4.0), 0.0);
        assert_eq!(omega_ref(&z, &w, &ex, 4.0), 0.0);
        assert!(lobe_extrema(&[]).is_empty());
        assert_eq!(lobes(&a), vec![2..4, 6..8, 9..10]);
        assert_eq!(lobes(&[1.0, 0.0, 2.0]), vec![0..1, 2..3]);
        assert_eq!(lobes(&[-1.0, -2.0]), vec![0..2]);
        assert!(lobes(&z).is_empty());
    }

    #[test]
    fn hand_values_on_a_short_signal() {
        // Samples 0, 1, −2, 1 at t = 0, 1, 2, 3: weights 1/2, 1, 1, 1/2.
        let a = [0.0, 1.0, -2.0, 1.0];
        let w = trapezoid_weights(&[0.0, 1.0, 2.0, 3.0]);
        // ∫ a² ≈ 0 + 1 + 4 + 0.5 = 5.5; ∫ a⁴ ≈ 0 + 1 + 16 + 0.5 = 17.5.
        assert_rel(mean_square(&a, &w, 3.0), 5.5 / 3.0, 1e-15);
        assert_rel(
            omega2(&a, &w, 2.0, 3.0),
            2.0 / 3.0 * 17.5_f64.powf(0.25),
            1e-15,
        );
        let ex = dominant_extrema(&a, 2);
        assert_eq!(ex, vec![2, 1]);
        assert_rel(omega1(&a, &ex, 3.0), 3.0 * (4.0 + 1.0), 1e-15);
        assert_rel(omega_ref(&a, &w, &ex, 3.0), 5.5 / 3.0 + 3.0, 1e-15);
    }
}
