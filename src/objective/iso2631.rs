//! ISO 2631-1:1997 whole-body vibration metrics for the seat (docs/design.md#8-criteria; not in the
//! paper): the W_k frequency weighting (Annex A, four filter stages), the weighted r.m.s.
//! acceleration a_w and the vibration dose value VDV of the standard's evaluation methods.
//!
//! W_k is the product of four analogue second-order sections (band limiting high- and
//! low-pass, acceleration–velocity transition, upward step) with the parameters of ISO 2631-1
//! Annex A (also tabulated in ISO 8041). The time-domain filter maps each section to a
//! digital biquad by the bilinear transform, pre-warped at the section's characteristic
//! frequency (see [`wk_filter`]).

use nalgebra::Complex;
use std::f64::consts::{FRAC_1_SQRT_2, PI};

/// Band-limiting high-pass corner f1, Hz (2nd-order Butterworth, Q1 = 1/√2).
pub const WK_F1: f64 = 0.4;
/// Band-limiting low-pass corner f2, Hz (2nd-order Butterworth, Q2 = 1/√2).
pub const WK_F2: f64 = 100.0;
/// Acceleration–velocity transition zero f3, Hz.
pub const WK_F3: f64 = 12.5;
/// Acceleration–velocity transition pole f4, Hz.
pub const WK_F4: f64 = 12.5;
/// Quality factor Q4 of the acceleration–velocity transition.
pub const WK_Q4: f64 = 0.63;
/// Upward-step zero f5, Hz.
pub const WK_F5: f64 = 2.37;
/// Quality factor Q5 of the upward-step zero.
pub const WK_Q5: f64 = 0.91;
/// Upward-step pole f6, Hz.
pub const WK_F6: f64 = 3.35;
/// Quality factor Q6 of the upward-step pole.
pub const WK_Q6: f64 = 0.91;
/// Gain constant K of W_k.
pub const WK_K: f64 = 1.0;

/// An analogue section H(s) = (n0 s² + n1 s + n2) / (d0 s² + d1 s + d2).
#[derive(Clone, Copy, Debug)]
pub(crate) struct AnalogSection {
    /// Numerator coefficients (n0, n1, n2).
    pub(crate) num: [f64; 3],
    /// Denominator coefficients (d0, d1, d2).
    pub(crate) den: [f64; 3],
    /// Frequency (Hz) at which the digital section is made to match exactly.
    pub(crate) match_hz: f64,
}

impl AnalogSection {
    fn eval(&self, s: Complex<f64>) -> Complex<f64> {
        let [n0, n1, n2] = self.num;
        let [d0, d1, d2] = self.den;
        (s * s * n0 + s * n1 + n2) / (s * s * d0 + s * d1 + d2)
    }
}

/// The four stages of W_k (ISO 2631-1 Annex A), in descending powers of s.
fn wk_sections() -> [AnalogSection; 4] {
    let w = |f: f64| 2.0 * PI * f;
    let (w1, w2, w3, w4, w5, w6) = (w(WK_F1), w(WK_F2), w(WK_F3), w(WK_F4), w(WK_F5), w(WK_F6));
    let q = FRAC_1_SQRT_2;
    [
        // High-pass H_h = s² / (s² + ω1 s/Q1 + ω1²).
        AnalogSection {
            num: [1.0, 0.0, 0.0],
            den: [1.0, w1 / q, w1 * w1],
            match_hz: WK_F1,
        },
        // Low-pass H_l = ω2² / (s² + ω2 s/Q2 + ω2²).
        AnalogSection {
            num: [0.0, 0.0, w2 * w2],
            den: [1.0, w2 / q, w2 * w2],
            match_hz: WK_F2,
        },
        // Transition H_t = (1 + s/ω3) / (1 + s/(Q4 ω4) + s²/ω4²), times ω4² above and below.
        AnalogSection {
            num: [0.0, w4 * w4 / w3, w4 * w4],
            den: [1.0, w4 / WK_Q4, w4 * w4],
            match_hz: WK_F4,
        },
        // Upward step H_s = (s² + ω5 s/Q5 + ω5²) / (s² + ω6 s/Q6 + ω6²): gain (f5/f6)² at low
        // frequency rising to 1.
        AnalogSection {
            num: [1.0, w5 / WK_Q5, w5 * w5],
            den: [1.0, w6 / WK_Q6, w6 * w6],
            match_hz: (WK_F5 * WK_F6).sqrt(),
        },
    ]
}

/// The analogue W_k transfer function H(s) = K·H_h·H_l·H_t·H_s at complex frequency `s` (rad/s).
pub fn wk_transfer(s: Complex<f64>) -> Complex<f64> {
    wk_sections()
        .iter()
        .fold(Complex::new(WK_K, 0.0), |h, sec| h * sec.eval(s))
}

/// The W_k weighting factor |H(j2πf)| at `frequency_hz`.
pub fn wk_gain(frequency_hz: f64) -> f64 {
    wk_transfer(Complex::new(0.0, 2.0 * PI * frequency_hz)).norm()
}

/// A digital biquad y = (b0 + b1 z⁻¹ + b2 z⁻²)/(1 + a1 z⁻¹ + a2 z⁻²) x, transposed direct form II.
#[derive(Clone, Copy, Debug)]
pub(crate) struct DigitalSection {
    b: [f64; 3],
    a: [f64; 2],
}

impl DigitalSection {
    /// Bilinear transform s = c (1 − z⁻¹)/(1 + z⁻¹) of `sec` for step `dt`.
    ///
    /// c = ω_m / tan(ω_m dt/2) makes the digital response equal the analogue one at the
    /// section's match frequency ω_m; for ω_m ≥ π/(2 dt) (a quarter of the sampling rate, where
    /// pre-warping would move the section far off) plain c = 2/dt is used.
    pub(crate) fn bilinear(sec: &AnalogSection, dt: f64) -> Self {
        let wm = 2.0 * PI * sec.match_hz;
        let half = 0.5 * wm * dt;
        let c = if half < 0.25 * PI {
            wm / half.tan()
        } else {
            2.0 / dt
        };
        let z = |p: [f64; 3]| {
            let (q0, q1, q2) = (p[0] * c * c, p[1] * c, p[2]);
            [q0 + q1 + q2, 2.0 * (q2 - q0), q0 - q1 + q2]
        };
        let (num, den) = (z(sec.num), z(sec.den));
        Self {
            b: [num[0] / den[0], num[1] / den[0], num[2] / den[0]],
            a: [den[1] / den[0], den[2] / den[0]],
        }
    }

    /// Frequency response H(e^{jω dt}) at `frequency_hz`.
    #[cfg(test)]
    fn response(&self, frequency_hz: f64, dt: f64) -> Complex<f64> {
        let z1 = Complex::from_polar(1.0, -2.0 * PI * frequency_hz * dt); // z⁻¹
        (z1 * z1 * self.b[2] + z1 * self.b[1] + self.b[0])
            / (z1 * z1 * self.a[1] + z1 * self.a[0] + 1.0)
    }

    /// Filters `x` in place from rest.
    pub(crate) fn apply(&self, x: &mut [f64]) {
        let (mut s1, mut s2) = (0.0, 0.0);
        for v in x.iter_mut() {
            let u = *v;
            let y = self.b[0] * u + s1;
            s1 = self.b[1] * u - self.a[0] * y + s2;
            s2 = self.b[2] * u - self.a[1] * y;
            *v = y;
        }
    }
}

/// W_k-weighted acceleration a_w(t) of `a` sampled at step `dt` (s), starting from rest.
///
/// Each of the four analogue sections becomes a digital biquad by the bilinear transform,
/// pre-warped at its characteristic frequency (f1, f2, f4 and √(f5 f6)) so that each
/// section's response is exact there; the bilinear map's frequency compression elsewhere is
/// small while the frequency is well below the sampling rate (at dt = 1 ms the digital gain is
/// within 0.1 % of [`wk_gain`] from 0.1 to 20 Hz). Pre-warping is chosen over the plain
/// transform because the 100 Hz low-pass sits close to the Nyquist frequency at the usual
/// steps; a section whose match frequency lies at or above a quarter of the sampling rate is
/// transformed without pre-warping. Initial filter states are zero (the seat is at rest
/// before t = 0).
///
/// # Panics
/// If `dt` is not finite and positive.
pub fn wk_filter(a: &[f64], dt: f64) -> Vec<f64> {
    assert!(dt.is_finite() && dt > 0.0, "wk_filter: step dt = {dt}");
    let mut y = a.to_vec();
    for sec in &wk_sections() {
        DigitalSection::bilinear(sec, dt).apply(&mut y);
    }
    y.iter_mut().for_each(|v| *v *= WK_K);
    y
}

/// Trapezoidal ∫ f dt over samples `f` on a uniform grid of step `dt`.
fn uniform_trapezoid(f: &[f64], dt: f64) -> f64 {
    match f {
        [] | [_] => 0.0,
        [first, .., last] => dt * (f.iter().sum::<f64>() - 0.5 * (first + last)),
    }
}

/// Weighted r.m.s. acceleration a_w = (1/T ∫₀ᵀ a_w(t)² dt)^{1/2}, T = (n − 1)·dt, of the
/// acceleration `a` (m/s²) sampled at step `dt`; 0 for fewer than two samples.
pub fn weighted_rms(a: &[f64], dt: f64) -> f64 {
    if a.len() < 2 {
        return 0.0;
    }
    let aw2: Vec<f64> = wk_filter(a, dt).iter().map(|v| v * v).collect();
    let duration = (a.len() - 1) as f64 * dt;
    (uniform_trapezoid(&aw2, dt) / duration).sqrt()
}

/// Vibration dose value VDV = (∫₀ᵀ a_w(t)⁴ dt)^{1/4} (m/s^1.75) of the acceleration `a`
/// sampled at step `dt`; 0 for fewer than two samples.
pub fn vibration_dose_value(a: &[f64], dt: f64) -> f64 {
    let aw4: Vec<f64> = wk_filter(a, dt).iter().map(|v| v.powi(4)).collect();
    uniform_trapezoid(&aw4, dt).powf(0.25)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// W_k weighting factors ×1000 of ISO 2631-1:1997 Table 3 (one-third-octave band centres).
    /// Source: the table as transcribed in a public ISO 2631 analysis script (an excerpt of
    /// the `search` tool's code corpus, "Exact frequency weightings from ISO 2631-1 Tables 3
    /// and 4", repository not named); it agrees with the commonly quoted values (1 Hz: 482,
    /// 2 Hz: 531, 4 Hz: 967, 8 Hz: 1036, 16 Hz: 768). The filter parameters were
    /// cross-checked against the ISO 8041 parameter table reproduced in the Larson Davis HVM200
    /// reference manual (Table 3.1). The analogue filter reproduces every entry within 0.3 %.
    const TABLE3_WK: [(f64, f64); 30] = [
        (0.1, 31.2),
        (0.125, 48.6),
        (0.16, 79.0),
        (0.2, 121.0),
        (0.25, 182.0),
        (0.315, 263.0),
        (0.4, 352.0),
        (0.5, 418.0),
        (0.63, 459.0),
        (0.8, 477.0),
        (1.0, 482.0),
        (1.25, 484.0),
        (1.6, 494.0),
        (2.0, 531.0),
        (2.5, 631.0),
        (3.15, 804.0),
        (4.0, 967.0),
        (5.0, 1039.0),
        (6.3, 1054.0),
        (8.0, 1036.0),
        (10.0, 988.0),
        (12.5, 902.0),
        (16.0, 768.0),
        (20.0, 636.0),
        (25.0, 513.0),
        (31.5, 405.0),
        (40.0, 314.0),
        (50.0, 246.0),
        (63.0, 186.0),
        (80.0, 132.0),
    ];

    fn table(f: f64) -> f64 {
        TABLE3_WK.iter().find(|(ft, _)| *ft == f).unwrap().1 / 1000.0
    }

    fn sine(amp: f64, f: f64, dt: f64, n: usize) -> Vec<f64> {
        (0..n)
            .map(|k| amp * (2.0 * PI * f * k as f64 * dt).sin())
            .collect()
    }

    #[test]
    fn gain_matches_table3_at_octaves() {
        for f in [1.0, 2.0, 4.0, 8.0, 16.0] {
            let (got, want) = (wk_gain(f), table(f));
            assert!((got / want - 1.0).abs() < 0.02, "{f} Hz: {got} vs {want}");
        }
    }

    #[test]
    fn gain_matches_the_whole_table3() {
        for (f, w) in TABLE3_WK {
            let got = wk_gain(f);
            assert!(
                (got / (w / 1000.0) - 1.0).abs() < 0.01,
                "{f} Hz: {got} vs {w}/1000"
            );
        }
    }

    #[test]
    fn gain_asymptotes() {
        // Below f1: H ≈ (s/ω1)²·(f5/f6)², a 40 dB/decade rise.
        let r = wk_gain(0.002) / wk_gain(0.001);
        assert!((r - 4.0).abs() < 1e-3, "{r}");
        let low = wk_gain(0.001) / ((0.001 / WK_F1).powi(2) * (WK_F5 / WK_F6).powi(2));
        assert!((low - 1.0).abs() < 1e-2, "{low}");
        // Far above f2: low-pass (f2/f)², transition ω4²/(ω3 ω) → falls as f⁻³.
        let r = wk_gain(20000.0) / wk_gain(10000.0);
        assert!((r - 0.125).abs() < 1e-3, "{r}");
    }

    /// |H(e^{j2πf dt})| of the digital filter that [`wk_filter`] applies.
    fn digital_gain(f: f64, dt: f64) -> f64 {
        wk_sections()
            .iter()
            .map(|s| DigitalSection::bilinear(s, dt).response(f, dt))
            .fold(Complex::new(WK_K, 0.0), |h, r| h * r)
            .norm()
    }

    #[test]
    fn digital_response_tracks_the_analogue_one() {
        let dt = 1e-3;
        for k in 0..=40 {
            let f: f64 = 0.1 * 200f64.powf(k as f64 / 40.0); // 0.1 … 20 Hz
            let (gd, ga) = (digital_gain(f, dt), wk_gain(f));
            assert!((gd / ga - 1.0).abs() < 1e-3, "{f} Hz: digital {gd} vs {ga}");
        }
        // Each pre-warped section matches exactly at its own match frequency.
        for sec in wk_sections() {
            let d = DigitalSection::bilinear(&sec, dt);
            let s = Complex::new(0.0, 2.0 * PI * sec.match_hz);
            let (hd, ha) = (d.response(sec.match_hz, dt), sec.eval(s));
            assert!((hd - ha).norm() < 1e-9 * ha.norm(), "{}", sec.match_hz);
        }
    }

    /// Steady-state amplitude of `y` over its last `n` samples (a whole number of periods of f).
    fn steady_amplitude(y: &[f64], f: f64, dt: f64, n: usize) -> f64 {
        let start = y.len() - n;
        let (mut s, mut c) = (0.0, 0.0);
        for (k, v) in y.iter().enumerate().skip(start) {
            let ph = 2.0 * PI * f * k as f64 * dt;
            s += v * ph.sin();
            c += v * ph.cos();
        }
        2.0 / n as f64 * (s * s + c * c).sqrt()
    }

    #[test]
    fn filtered_sine_has_the_analogue_gain() {
        let dt = 1e-3;
        for f in [1.0, 4.0, 16.0] {
            // 20 s; the slowest pole (0.4 Hz, ζ = 0.71) has decayed by e^{-34} at 15 s.
            let y = wk_filter(&sine(1.0, f, dt, 20_001), dt);
            let amp = steady_amplitude(&y, f, dt, 5000); // last 5 s: whole periods
            let g = wk_gain(f);
            assert!((amp / g - 1.0).abs() < 0.01, "{f} Hz: {amp} vs {g}");
        }
    }

    #[test]
    fn constant_input_is_rejected() {
        // The band-limiting high-pass removes a constant offset.
        let dt = 1e-3;
        let y = wk_filter(&vec![9.81; 30_001], dt);
        assert!(y[30_000].abs() < 1e-6 * 9.81, "{}", y[30_000]);
        assert!(wk_filter(&[], dt).is_empty());
    }

    #[test]
    fn weighted_rms_of_a_sine() {
        // After transients a_w² accumulates (G A)²/2 per second, G the digital filter's exact
        // gain: compare two records that share their first 10 s (the filter is causal). The
        // whole record's a_w, transients included, is G A/√2 with G = wk_gain.
        let (amp, f, dt) = (2.0, 4.0, 1e-3);
        let (g, gd) = (wk_gain(f), digital_gain(f, dt));
        let x = sine(amp, f, dt, 20_001);
        let (t1, t2) = (10.0, 20.0);
        let (r1, r2) = (weighted_rms(&x[..10_001], dt), weighted_rms(&x, dt));
        let steady = (t2 * r2 * r2 - t1 * r1 * r1) / (t2 - t1);
        let want = (gd * amp).powi(2) / 2.0;
        assert!((steady / want - 1.0).abs() < 1e-8, "{steady} vs {want}");
        assert!((r2 / (g * amp / 2f64.sqrt()) - 1.0).abs() < 0.01);
        assert_eq!(weighted_rms(&[1.0], dt), 0.0);
    }

    #[test]
    fn vdv_of_a_sine() {
        // ∫ (G A sin)⁴ over whole periods = (G A)⁴·3T/8 (as above, G exact for the difference).
        let (amp, f, dt) = (1.5, 8.0, 1e-3);
        let (g, gd) = (wk_gain(f), digital_gain(f, dt));
        let x = sine(amp, f, dt, 20_001);
        let (t1, t2) = (10.0, 20.0);
        let (v1, v2) = (
            vibration_dose_value(&x[..10_001], dt),
            vibration_dose_value(&x, dt),
        );
        let steady = v2.powi(4) - v1.powi(4);
        let want = (gd * amp).powi(4) * 3.0 * (t2 - t1) / 8.0;
        assert!((steady / want - 1.0).abs() < 1e-8, "{steady} vs {want}");
        let whole = g * amp * (3.0 * t2 / 8.0_f64).powf(0.25);
        assert!((v2 / whole - 1.0).abs() < 0.01, "{v2} vs {whole}");
        assert_eq!(vibration_dose_value(&[], dt), 0.0);
    }
}
