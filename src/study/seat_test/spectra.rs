//! The standard input spectra of seat test rigs (docs/design.md#16-what-seat-laboratories-measure):
//! ISO 7096 EM1–EM9 (earth-moving machinery), EN 13490 IT1–IT4 (industrial trucks) and ISO 5007
//! AG1–AG3 (agricultural tractors), each a target acceleration PSD G(f) = K·|H(j2πf)|² of a
//! cascade of Butterworth-type sections, with the tolerance band G ± 10 % of its peak (the
//! definitions of the HVLab toolbox's `hvtestspectrum`), and a floor motion generated to it.
//!
//! The generator is a random-phase multisine, periodic in the record length T: one cosine per
//! frequency line k/T up to f_max with amplitude √(2 G(f_k)/T) and a seeded uniform phase; a
//! periodogram over whole periods returns G(f_k) exactly, and the velocity is the exact integral.

use std::f64::consts::PI;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rustfft::{num_complex::Complex, FftPlanner};
use serde::{Deserialize, Serialize};

/// A standard test input class.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum TestClass {
    /// ISO 7096 input spectral classes EM1 … EM9 (index 1–9).
    Em(u8),
    /// EN 13490 classes IT1 … IT4 (index 1–4).
    It(u8),
    /// ISO 5007 classes AG1 … AG3 (index 1–3).
    Ag(u8),
    /// The rig's own transmissibility input: a flat PSD on 0.5–20 Hz of r.m.s. 1 m/s², so that
    /// every law's |H(f)| and resonance are measured where the input excites them all.
    Broadband,
}

/// One analogue stage of a class's shaping filter.
#[derive(Clone, Copy, Debug)]
enum Stage {
    /// Second-order high-pass s²/(s² + ω s/Q + ω²) at f (Hz) with Q.
    High(f64, f64),
    /// Second-order low-pass ω²/(s² + ω s/Q + ω²).
    Low(f64, f64),
    /// First-order low-pass ω/(s + ω).
    Low1(f64),
}

use Stage::{High, Low, Low1};

/// Q of the two sections of a fourth-order Butterworth filter.
const B4: [f64; 2] = [0.541, 1.306];
/// Q of the four sections of an eighth-order Butterworth filter.
const B8: [f64; 4] = [0.510, 0.601, 0.900, 2.563];
/// Q of a second-order Butterworth filter.
const B2: f64 = std::f64::consts::FRAC_1_SQRT_2;

impl TestClass {
    /// Every class, in the standards' order.
    pub const ALL: [TestClass; 16] = [
        TestClass::Em(1),
        TestClass::Em(2),
        TestClass::Em(3),
        TestClass::Em(4),
        TestClass::Em(5),
        TestClass::Em(6),
        TestClass::Em(7),
        TestClass::Em(8),
        TestClass::Em(9),
        TestClass::It(1),
        TestClass::It(2),
        TestClass::It(3),
        TestClass::It(4),
        TestClass::Ag(1),
        TestClass::Ag(2),
        TestClass::Ag(3),
    ];

    /// The class name as the standards write it (`EM6`, `IT2`, `AG1`).
    pub fn name(self) -> String {
        match self {
            TestClass::Em(i) => format!("EM{i}"),
            TestClass::It(i) => format!("IT{i}"),
            TestClass::Ag(i) => format!("AG{i}"),
            TestClass::Broadband => "broadband".into(),
        }
    }

    /// The standard that defines the class.
    pub fn standard(self) -> &'static str {
        match self {
            TestClass::Em(_) => "ISO 7096",
            TestClass::It(_) => "EN 13490",
            TestClass::Ag(_) => "ISO 5007",
            TestClass::Broadband => "flat 0.5-20 Hz",
        }
    }

    /// The class named `name` (case-insensitive), if it exists.
    pub fn parse(name: &str) -> Option<TestClass> {
        TestClass::ALL
            .into_iter()
            .chain([TestClass::Broadband])
            .find(|c| c.name().eq_ignore_ascii_case(name.trim()))
    }

    /// The shaping stages and the PSD gain K, (m/s²)²/Hz.
    fn definition(self) -> (Vec<Stage>, f64) {
        let band4 = |hp: f64, lp: f64, k: f64| {
            let mut s: Vec<Stage> = B4.iter().map(|&q| High(hp, q)).collect();
            s.extend(B4.iter().map(|&q| Low(lp, q)));
            (s, k)
        };
        let band8 = |hp: f64, lp: f64, k: f64| {
            let mut s: Vec<Stage> = B8.iter().map(|&q| High(hp, q)).collect();
            s.extend(B8.iter().map(|&q| Low(lp, q)));
            (s, k)
        };
        let hp4_lp2 = |hp: f64, lp: f64, k: f64| {
            let mut s: Vec<Stage> = B4.iter().map(|&q| High(hp, q)).collect();
            s.push(Low(lp, B2));
            (s, k)
        };
        match self {
            TestClass::Em(1) => band4(1.5, 2.5, 2.82),
            TestClass::Em(2) => band4(1.5, 3.0, 2.72),
            TestClass::Em(3) => band4(1.5, 3.0, 1.93),
            TestClass::Em(4) => band4(1.5, 3.0, 0.60),
            TestClass::Em(5) => (vec![Low1(3.5), High(1.5, B4[0]), High(1.5, B4[1])], 1.11),
            TestClass::Em(6) => (vec![Low(9.0, B2), High(6.5, B2)], 0.79),
            TestClass::Em(7) => band8(3.0, 3.5, 9.25),
            TestClass::Em(8) => hp4_lp2(3.0, 3.0, 1.45),
            TestClass::Em(9) => hp4_lp2(3.5, 4.0, 2.10),
            TestClass::It(1) => hp4_lp2(4.5, 5.0, 1.66),
            TestClass::It(2) => hp4_lp2(3.0, 3.0, 1.45),
            TestClass::It(3) => band4(1.5, 3.0, 0.60),
            TestClass::It(4) => band4(1.5, 3.0, 1.64),
            TestClass::Ag(1) => band8(3.0, 3.5, 9.25),
            TestClass::Ag(2) => band8(2.1, 2.6, 7.22),
            TestClass::Ag(3) => band8(1.95, 2.45, 5.85),
            _ => (Vec::new(), 0.0),
        }
    }

    /// The target PSD G(f) of the floor's vertical acceleration at `f` Hz, (m/s²)²/Hz.
    pub fn target_psd(self, f: f64) -> f64 {
        if self == TestClass::Broadband {
            return if (0.5..=20.0).contains(&f) {
                1.0 / 19.5
            } else {
                0.0
            };
        }
        let (stages, k) = self.definition();
        let s = Complex::new(0.0, 2.0 * PI * f);
        let h = stages.iter().fold(Complex::new(1.0, 0.0), |h, st| {
            h * match *st {
                High(fc, q) => {
                    let w = 2.0 * PI * fc;
                    s * s / (s * s + s * (w / q) + w * w)
                }
                Low(fc, q) => {
                    let w = 2.0 * PI * fc;
                    Complex::new(w * w, 0.0) / (s * s + s * (w / q) + w * w)
                }
                Low1(fc) => {
                    let w = 2.0 * PI * fc;
                    Complex::new(w, 0.0) / (s + w)
                }
            }
        });
        k * h.norm_sqr()
    }

    /// The largest G(f) on 0.01–100 Hz (scanned at 0.005 Hz), (m/s²)²/Hz.
    pub fn peak_psd(self) -> f64 {
        (1..20_000)
            .map(|i| self.target_psd(i as f64 * 0.005))
            .fold(0.0, f64::max)
    }

    /// The tolerance band (lower, upper) at `f`: G(f) ∓ 10 % of the peak, the lower limit at
    /// least 0.
    pub fn tolerance(self, f: f64, peak: f64) -> (f64, f64) {
        let g = self.target_psd(f);
        ((g - 0.1 * peak).max(0.0), g + 0.1 * peak)
    }

    /// The r.m.s. acceleration of the target spectrum up to `f_max` Hz, √∫G df, m/s².
    pub fn target_rms(self, f_max: f64) -> f64 {
        let df = 0.005;
        let lines = (f_max / df) as usize;
        ((1..=lines)
            .map(|i| self.target_psd(i as f64 * df))
            .sum::<f64>()
            * df)
            .sqrt()
    }
}

/// A prescribed vertical floor motion, sampled at a uniform step.
#[derive(Clone, Debug, PartialEq)]
pub struct FloorMotion {
    /// Sampling step, s.
    pub step: f64,
    /// Vertical acceleration, m/s².
    pub acceleration: Vec<f64>,
    /// Vertical velocity, m/s.
    pub velocity: Vec<f64>,
}

/// One period of `samples` (even) steps of `step` s of the multisine to `class`'s spectrum, with
/// lines up to `f_max` Hz and phases from `seed`; the record holds `periods` repetitions.
pub fn multisine(
    class: TestClass,
    step: f64,
    samples: usize,
    periods: usize,
    f_max: f64,
    seed: u64,
) -> FloorMotion {
    let n = samples;
    let df = 1.0 / (n as f64 * step);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut acc = vec![Complex::new(0.0, 0.0); n];
    let mut vel = vec![Complex::new(0.0, 0.0); n];
    let lines = ((f_max / df).floor() as usize).min(n / 2 - 1);
    for k in 1..=lines {
        let f = k as f64 * df;
        let amplitude = (2.0 * class.target_psd(f) * df).sqrt();
        let phase = Complex::from_polar(0.5, rng.gen_range(0.0..2.0 * PI));
        acc[k] = phase * amplitude;
        acc[n - k] = acc[k].conj();
        // ∫ A cos(ωt + φ) dt = (A/ω) sin(ωt + φ) = Re(−j (A/ω) e^{j(ωt + φ)}).
        vel[k] = phase * Complex::new(0.0, -amplitude / (2.0 * PI * f));
        vel[n - k] = vel[k].conj();
    }
    let ifft = FftPlanner::new().plan_fft_inverse(n);
    ifft.process(&mut acc);
    ifft.process(&mut vel);
    let repeat =
        |x: &[Complex<f64>]| -> Vec<f64> { (0..n * periods).map(|i| x[i % n].re).collect() };
    FloorMotion {
        step,
        acceleration: repeat(&acc),
        velocity: repeat(&vel),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_parse_back() {
        for c in TestClass::ALL {
            assert_eq!(TestClass::parse(&c.name()), Some(c));
        }
        assert_eq!(TestClass::parse("em6"), Some(TestClass::Em(6)));
        assert_eq!(TestClass::parse("EM10"), None);
    }

    /// EM6 is 0.79·|H_h|²·|H_l|², second-order Butterworth high-pass at 6.5 Hz and low-pass at
    /// 9 Hz: by hand at f = 6.5 Hz, |H_h|² = 1/2 and |H_l|² = 1/((1 − r²)² + 2 r²), r = f/9.
    #[test]
    fn em6_at_its_high_pass_corner_by_hand() {
        let f: f64 = 6.5;
        let r = f / 9.0;
        let low = 1.0 / ((1.0 - r * r).powi(2) + 2.0 * r * r);
        let expected = 0.79 * 0.5 * low;
        assert!((TestClass::Em(6).target_psd(f) - expected).abs() < 1e-12);
    }

    /// The multisine's mean square is Σ A_k²/2 = Σ G(f_k) df, and its velocity differentiates
    /// back to the acceleration (central differences).
    #[test]
    fn multisine_power_and_velocity() {
        let (step, n) = (2e-3, 4096);
        let m = multisine(TestClass::Em(1), step, n, 1, 30.0, 7);
        let df = 1.0 / (n as f64 * step);
        let target: f64 = (1..=(30.0 / df) as usize)
            .map(|k| TestClass::Em(1).target_psd(k as f64 * df) * df)
            .sum();
        let ms = m.acceleration.iter().map(|a| a * a).sum::<f64>() / n as f64;
        assert!((ms / target - 1.0).abs() < 1e-9, "{ms} vs {target}");
        let v = &m.velocity;
        let scale = m.acceleration.iter().fold(0.0, |s: f64, a| s.max(a.abs()));
        for k in 1..n - 1 {
            let d = (v[k + 1] - v[k - 1]) / (2.0 * step);
            assert!((d - m.acceleration[k]).abs() < 2e-3 * scale, "{k}");
        }
    }
}
