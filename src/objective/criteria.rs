//! The paper's criteria on a sampled seat acceleration (eq. 16, 17, 22; DESIGN §8):
//! dominant extrema (one per lobe), Ω1, Ω2, Ω_ref, and the trapezoidal quadrature.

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

/// One candidate per lobe: split `a` at its sign changes into half-waves and return, for
/// each lobe, the index of its sample of largest |a|, in time order. Exact zeros belong to
/// no lobe (they end the current one).
pub fn lobe_extrema(a: &[f64]) -> Vec<usize> {
    let mut out = Vec::new();
    let mut best: Option<usize> = None;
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
            if let Some(b) = best.take() {
                out.push(b);
            }
            sign = s;
        }
        if s != 0.0 {
            match best {
                Some(b) if a[b].abs() >= v.abs() => {}
                _ => best = Some(k),
            }
        }
    }
    if let Some(b) = best {
        out.push(b);
    }
    out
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
