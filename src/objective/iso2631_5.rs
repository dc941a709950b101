//! ISO 2631-5:2004 multiple shocks, vertical axis (docs/design.md#16-what-seat-laboratories-measure):
//! the lumbar spine's response a_lz(t) to the seat's vertical acceleration a_z(t) by the
//! standard's recurrent neural network (160 Hz), its acceleration dose D_z from the response's
//! positive peaks, and the equivalent static compressive stress S_ed = m_z·D_z (MPa) of one
//! exposure (t_d = t_m; [`daily_dose`] scales it to a day's repetitions).
//!
//! The network (ISO 2631-5 Annex B): x_j(t) = tanh(Σ_{k=1..4} w_kj a_lz(t−k) +
//! Σ_{k=5..12} w_kj a_z(t−k+4) + w_13j), j = 1..7, and a_lz(t) = Σ_j W_j x_j(t) + W_8, on
//! samples 1/160 s apart, from rest (a_z = a_lz = 0 before the record). The dose
//! D_z = (Σ_i A_iz⁶)^{1/6} takes A_iz, the largest positive a_lz between two successive sign
//! changes (compression), over the whole record, the last half-wave included.

use super::iso2631::{AnalogSection, DigitalSection};

/// The network's sample rate, Hz.
pub const SAMPLE_RATE_HZ: f64 = 160.0;
/// Constant m_z of the vertical axis, MPa per m/s² (ISO 2631-5).
pub const M_Z: f64 = 0.032;
/// Corner of the anti-aliasing low-pass applied before resampling to 160 Hz, Hz (a
/// fourth-order Butterworth; skipped when the input's own Nyquist frequency is below it).
pub const ANTI_ALIAS_HZ: f64 = 75.0;

/// Weights w_kj (rows k = 1..13, columns j = 1..7): rows 1–4 act on a_lz(t−1..t−4), rows 5–12
/// on a_z(t−1..t−8), row 13 is the bias.
const W_HIDDEN: [[f64; 7]; 13] = [
    [
        0.00130, 0.01841, -0.00336, 0.01471, 0.00174, 0.00137, 0.00145,
    ],
    [
        -0.00646, -0.00565, -0.00539, 0.01544, -0.00542, 0.00381, 0.00497,
    ],
    [
        -0.00091, -0.02073, 0.00708, -0.00091, 0.00255, -0.00216, 0.01001,
    ],
    [
        0.00898, -0.02626, 0.00438, -0.00595, -0.00774, -0.00034, 0.01280,
    ],
    [
        0.00201, 0.00579, 0.00330, -0.00065, -0.00459, -0.00417, -0.00468,
    ],
    [
        0.00158, 0.00859, 0.00166, 0.00490, -0.00546, 0.00057, -0.00797,
    ],
    [
        0.00361, 0.00490, 0.00452, 0.00079, -0.00604, -0.00638, -0.00529,
    ],
    [
        0.00167, -0.00098, 0.00743, 0.00795, -0.01095, 0.00627, -0.00341,
    ],
    [
        -0.00078, -0.00261, 0.00771, 0.00600, -0.00908, 0.00504, 0.00135,
    ],
    [
        -0.00405, -0.00210, 0.00520, 0.00176, -0.00465, -0.00198, 0.00451,
    ],
    [
        -0.00563, 0.00218, -0.00105, 0.00195, 0.00296, -0.00190, 0.00306,
    ],
    [
        -0.00372, 0.00037, -0.00045, -0.00197, 0.00289, -0.00448, 0.00216,
    ],
    [
        -0.31088, -0.95883, -0.67105, 0.14423, 0.04063, 0.07029, 1.03300,
    ],
];
/// Output weights W_1..W_7 and the output bias W_8.
const W_OUTPUT: [f64; 8] = [
    57.96539, 52.32773, 49.78227, 53.16885, 56.02619, -27.79550, 72.34446, 21.51959,
];

/// The spinal response of one record.
#[derive(Clone, Debug, PartialEq)]
pub struct SpinalDose {
    /// The response a_lz at 160 Hz, m/s².
    pub response: Vec<f64>,
    /// Acceleration dose D_z, m/s².
    pub d_z: f64,
    /// Equivalent static compressive stress of one exposure S_ed = m_z·D_z, MPa.
    pub s_ed: f64,
}

/// The spinal response a_lz of `a_z` sampled at 160 Hz (m/s²), from rest.
pub fn spinal_response(a_z: &[f64]) -> Vec<f64> {
    let mut y = vec![0.0; a_z.len()];
    let past = |v: &[f64], t: usize, lag: usize| if t >= lag { v[t - lag] } else { 0.0 };
    for t in 0..a_z.len() {
        let mut out = W_OUTPUT[7];
        for (j, w_out) in W_OUTPUT[..7].iter().enumerate() {
            let mut s = W_HIDDEN[12][j];
            for k in 1..=4 {
                s += W_HIDDEN[k - 1][j] * past(&y, t, k);
            }
            for lag in 1..=8 {
                s += W_HIDDEN[lag + 3][j] * past(a_z, t, lag);
            }
            out += w_out * s.tanh();
        }
        y[t] = out;
    }
    y
}

/// D = (Σ_i A_i⁶)^{1/6} over the largest positive value of each half-wave of `response`
/// (between successive sign changes; the half-waves at the record's ends included).
pub fn peak_dose(response: &[f64]) -> f64 {
    let mut sum = 0.0;
    let mut peak: f64 = 0.0;
    for (i, &v) in response.iter().enumerate() {
        let crossed = i > 0 && (response[i - 1] > 0.0) != (v > 0.0);
        if crossed {
            sum += peak.powi(6);
            peak = 0.0;
        }
        peak = peak.max(v);
    }
    (sum + peak.powi(6)).powf(1.0 / 6.0)
}

/// `a` (uniform step `dt`, s) on the 160 Hz grid t_i = i/160 ≤ (n − 1)·dt: low-passed at
/// [`ANTI_ALIAS_HZ`] (fourth-order Butterworth, from rest) where its sample rate allows, then
/// interpolated linearly.
pub fn resample_to_160(a: &[f64], dt: f64) -> Vec<f64> {
    if a.is_empty() {
        return Vec::new();
    }
    let mut x = a.to_vec();
    if ANTI_ALIAS_HZ < 0.45 / dt {
        let w = 2.0 * std::f64::consts::PI * ANTI_ALIAS_HZ;
        // Butterworth, 4th order: two sections with Q = 1/(2 cos(π/8)), 1/(2 cos(3π/8)).
        for q in [0.541_196_100_146_197, 1.306_562_964_876_376_5] {
            let section = AnalogSection {
                num: [0.0, 0.0, w * w],
                den: [1.0, w / q, w * w],
                match_hz: ANTI_ALIAS_HZ,
            };
            DigitalSection::bilinear(&section, dt).apply(&mut x);
        }
    }
    let duration = (a.len() - 1) as f64 * dt;
    let count = (duration * SAMPLE_RATE_HZ + 1e-9).floor() as usize + 1;
    (0..count)
        .map(|i| {
            let s = i as f64 / SAMPLE_RATE_HZ / dt;
            let k = (s.floor() as usize).min(x.len() - 1);
            let r = s - k as f64;
            if k + 1 < x.len() {
                x[k] + r * (x[k + 1] - x[k])
            } else {
                x[k]
            }
        })
        .collect()
}

/// The spinal dose of the seat's vertical acceleration `a_z` (m/s², uniform step `dt`, s).
pub fn spinal_dose(a_z: &[f64], dt: f64) -> SpinalDose {
    let response = spinal_response(&resample_to_160(a_z, dt));
    let d_z = peak_dose(&response);
    SpinalDose {
        response,
        d_z,
        s_ed: M_Z * d_z,
    }
}

/// The daily dose of `repetitions` identical exposures of stress `s_ed` (MPa):
/// S_ed,day = s_ed·n^{1/6} (ISO 2631-5's sixth-power sum over the day).
pub fn daily_dose(s_ed: f64, repetitions: f64) -> f64 {
    s_ed * repetitions.powf(1.0 / 6.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The standard's test signal (ramps to ±2 m/s² at 160 Hz, as in Project Chrono's unit
    /// test of its implementation).
    fn standard_signal() -> Vec<f64> {
        (0..=320)
            .map(|i| {
                let t = i as f64 / 160.0;
                match t {
                    t if t <= 0.05 => 40.0 * t,
                    t if t <= 0.2 => 2.0,
                    t if t <= 0.4 => -20.0 * t + 6.0,
                    t if t <= 0.5 => -2.0,
                    t if t <= 0.55 => 40.0 * t - 22.0,
                    _ => 0.0,
                }
            })
            .collect()
    }

    /// The response's maximum, minimum and maximum after 0.5 s.
    fn extremes(y: &[f64]) -> [f64; 3] {
        let max = |v: &[f64]| v.iter().cloned().fold(f64::MIN, f64::max);
        let min = y.iter().cloned().fold(f64::MAX, f64::min);
        [max(y), min, max(&y[80..])]
    }

    /// ISO 2631-5 states the response's maximum 1.661, minimum −1.512 and maximum after 0.5 s
    /// 0.308 m/s²; the network reproduces them within 2 % (Chrono's unit test allows 10 %).
    #[test]
    fn standard_test_signal_within_two_percent() {
        let got = extremes(&spinal_response(&standard_signal()));
        for (g, s) in got.iter().zip([1.661, -1.512, 0.308]) {
            assert!((g / s - 1.0).abs() < 0.02, "{got:?}");
        }
    }

    /// Project Chrono's ChISO2631_5_Wz on the same samples prints (6 digits) maximum 1.65116,
    /// minimum −1.48864 (docs/seat-test.md says how it was run): the same network to the
    /// digits printed.
    #[test]
    fn standard_test_signal_as_chrono_prints_it() {
        let got = extremes(&spinal_response(&standard_signal()));
        assert!((got[0] - 1.65116).abs() < 5e-6, "{got:?}");
        assert!((got[1] + 1.48864).abs() < 5e-6, "{got:?}");
    }

    #[test]
    fn peak_dose_by_hand() {
        // Half-waves: [1, 3], [−2], [2], [−1, 0.5 … ] → positive peaks 3, 2, 0.5.
        let r = [1.0, 3.0, -2.0, 2.0, -1.0, 0.5];
        let expected = (3f64.powi(6) + 2f64.powi(6) + 0.5f64.powi(6)).powf(1.0 / 6.0);
        assert!((peak_dose(&r) - expected).abs() < 1e-12);
        assert_eq!(peak_dose(&[-1.0, -2.0]), 0.0);
        assert!((daily_dose(0.5, 64.0) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn resampling_keeps_a_slow_signal_and_the_grid() {
        let dt = 1e-3;
        let a: Vec<f64> = (0..=3000)
            .map(|k| (2.0 * std::f64::consts::PI * 2.0 * k as f64 * dt).sin())
            .collect();
        let r = resample_to_160(&a, dt);
        assert_eq!(r.len(), 481);
        // 2 Hz through a 75 Hz Butterworth: gain ≈ 1, group delay Σ 1/(Q_i ω) = 2.613/ω.
        let delay = 2.613_126 / (2.0 * std::f64::consts::PI * 75.0);
        for (i, v) in r.iter().enumerate().skip(80) {
            let t = i as f64 / 160.0 - delay;
            let exact = (2.0 * std::f64::consts::PI * 2.0 * t).sin();
            assert!((v - exact).abs() < 2e-3, "{i}: {v} vs {exact}");
        }
    }
}
