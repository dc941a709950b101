//! Evidence for the study's account: the amplitude spectrum of a sampled acceleration (a
//! plain DFT at chosen frequencies) and the share of its mean square below a frequency — to
//! set the cabin floor's motion against the seat's isolation band (above √2·f_n).

use std::f64::consts::PI;

/// One-sided amplitude |A(f)| of `a` (uniform step `dt`) at frequency `f`, m/s².
pub fn amplitude(a: &[f64], dt: f64, f: f64) -> f64 {
    let n = a.len() as f64;
    let (mut re, mut im) = (0.0, 0.0);
    for (k, v) in a.iter().enumerate() {
        let phase = 2.0 * PI * f * k as f64 * dt;
        re += v * phase.cos();
        im -= v * phase.sin();
    }
    let scale = if f == 0.0 { 1.0 } else { 2.0 };
    scale * (re * re + im * im).sqrt() / n
}

/// Share of the signal's mean square carried by the DFT bins at or below `f` (Parseval).
pub fn mean_square_share_below(a: &[f64], dt: f64, f: f64) -> f64 {
    let n = a.len();
    let total: f64 = a.iter().map(|v| v * v).sum::<f64>() * n as f64;
    if total == 0.0 {
        return 0.0;
    }
    let df = 1.0 / (n as f64 * dt);
    let k_max = ((f / df).floor() as usize).min(n / 2);
    let mut below = 0.0;
    for k in 0..=k_max {
        let fk = k as f64 * df;
        let (mut re, mut im) = (0.0, 0.0);
        for (j, v) in a.iter().enumerate() {
            let phase = 2.0 * PI * fk * j as f64 * dt;
            re += v * phase.cos();
            im -= v * phase.sin();
        }
        let weight = if k == 0 || (n.is_multiple_of(2) && k == n / 2) {
            1.0
        } else {
            2.0
        };
        below += weight * (re * re + im * im);
    }
    (below / total).min(1.0)
}

/// Undamped natural frequency of a mass m on a spring c, Hz.
pub fn natural_frequency(stiffness: f64, mass: f64) -> f64 {
    (stiffness / mass).sqrt() / (2.0 * PI)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_sine_has_its_amplitude_and_all_its_power_at_its_frequency() {
        let dt = 1e-3;
        let a: Vec<f64> = (0..3000)
            .map(|k| 2.0 * (2.0 * PI * 5.0 * k as f64 * dt).sin() + 0.5)
            .collect();
        assert!((amplitude(&a, dt, 5.0) - 2.0).abs() < 1e-9);
        assert!((amplitude(&a, dt, 0.0) - 0.5).abs() < 1e-9);
        // Mean square: 0.25 (mean) + 2 (sine): below 4 Hz only the mean.
        assert!((mean_square_share_below(&a, dt, 4.0) - 0.25 / 2.25).abs() < 1e-9);
        assert!((mean_square_share_below(&a, dt, 6.0) - 1.0).abs() < 1e-9);
        assert!((natural_frequency(4.0 * PI * PI, 1.0) - 1.0).abs() < 1e-12);
    }
}
