//! ISO 8608 random roads (docs/design.md#13-robustness-and-real-time-alternatives): two seeded,
//! independent wheel tracks whose height has the displacement PSD G_d(n) = G_d(n₀)·(n/n₀)^(−w),
//! n₀ = 0.1 cycle/m, w = 2.
//!
//! Generator (spectral representation, i.e. Gaussian white noise shaped in the frequency
//! domain): on the wavenumbers n_k = k·Δn, Δn = 1/L, n_min ≤ n_k ≤ n_max,
//!
//!   h(x) = Σ_k a_k cos(2π n_k x) + b_k sin(2π n_k x),  a_k, b_k ~ N(0, G_d(n_k)·Δn),
//!
//! independent, so that `E[h²]` = Σ_k G_d(n_k)·Δn ≈ ∫ G_d(n) dn and the one-sided PSD of h is
//! G_d(n_k) at every n_k; h is Gaussian and L-periodic. It is sampled every `dx` metres over
//! [x_start, x_start + L] and linearly interpolated; before x_start the road is flat and over
//! the first `ramp_in` metres it is faded in by a raised cosine, so the vehicle starts from its
//! flat-road equilibrium. The random numbers come from ChaCha8 seeded with `seed` (the left
//! track) and `seed + 1` (the right one), so a road is reproducible on every platform.
//!
//! The two tracks are uncorrelated (no coherence model); a wheel uses the track on its side
//! of the road's centre line y = 0 (its centre's y), through [`RoadSurface`].

use std::f64::consts::PI;
use std::str::FromStr;

use nalgebra::Vector2;
use rand_chacha::rand_core::{RngCore, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::road::{HeightProfile, RoadSurface};
use crate::error::SimulationError;

/// Reference wavenumber n₀ of ISO 8608, cycle/m.
pub const N0: f64 = 0.1;
/// Waviness w of ISO 8608's fitted spectra.
pub const WAVINESS: f64 = 2.0;

/// Road class of ISO 8608 (the geometric mean of its band).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum RoadClass {
    /// Class A: G_d(n₀) = 16·10⁻⁶ m³ (very good).
    A,
    /// Class B: G_d(n₀) = 64·10⁻⁶ m³ (good).
    B,
    /// Class C: G_d(n₀) = 256·10⁻⁶ m³ (average).
    C,
}

impl RoadClass {
    /// G_d(n₀), m³.
    pub fn g0(self) -> f64 {
        match self {
            Self::A => 16e-6,
            Self::B => 64e-6,
            Self::C => 256e-6,
        }
    }

    /// The class letter.
    pub fn name(self) -> &'static str {
        match self {
            Self::A => "A",
            Self::B => "B",
            Self::C => "C",
        }
    }
}

impl FromStr for RoadClass {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s.trim() {
            "A" | "a" => Ok(Self::A),
            "B" | "b" => Ok(Self::B),
            "C" | "c" => Ok(Self::C),
            _ => Err(format!(
                "unknown ISO 8608 road class '{s}' (expected A, B or C)"
            )),
        }
    }
}

/// Settings of a generated ISO 8608 road.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IsoRoadSettings {
    /// Road class.
    pub class: RoadClass,
    /// Seed of the left track (the right one uses seed + 1).
    pub seed: u64,
    /// World x where the random part starts, m.
    pub x_start: f64,
    /// Length L of the random part, m (also its period).
    pub length: f64,
    /// Sample spacing, m.
    pub dx: f64,
    /// Smallest wavenumber n_min, cycle/m.
    pub n_min: f64,
    /// Largest wavenumber n_max, cycle/m (at most the Nyquist wavenumber 1/(2·dx)).
    pub n_max: f64,
    /// Length of the raised-cosine fade-in, m.
    pub ramp_in: f64,
}

impl IsoRoadSettings {
    /// Class `class`, seed `seed`, `length` metres from `x_start`; 5 cm samples, wavenumbers
    /// 0.01–5 cycle/m (wavelengths 0.2–100 m), a 5 m fade-in.
    pub fn new(class: RoadClass, seed: u64, x_start: f64, length: f64) -> Self {
        Self {
            class,
            seed,
            x_start,
            length,
            dx: 0.05,
            n_min: 0.01,
            n_max: 5.0,
            ramp_in: 5.0,
        }
    }

    /// Checks the settings; the error names the field and its value.
    pub fn validate(&self) -> Result<(), SimulationError> {
        let bad = |field: &str, value: f64, rule: &str| {
            Err(SimulationError::Input(format!(
                "ISO 8608 road: field '{field}' = {value} {rule}"
            )))
        };
        if !self.x_start.is_finite() {
            return bad("x_start", self.x_start, "must be finite");
        }
        if !(self.length.is_finite() && self.length > 0.0) {
            return bad("length", self.length, "must be > 0");
        }
        if !(self.dx > 0.0 && self.length / self.dx <= 1e7) {
            return bad("dx", self.dx, "must be > 0 and give at most 1e7 samples");
        }
        if !(self.n_min > 0.0 && self.n_min.is_finite()) {
            return bad("n_min", self.n_min, "must be > 0");
        }
        if !(self.n_max > self.n_min && self.n_max <= 0.5 / self.dx + 1e-12) {
            return bad("n_max", self.n_max, "must lie in (n_min, 1/(2 dx)]");
        }
        if !(self.ramp_in >= 0.0 && self.ramp_in < self.length) {
            return bad("ramp_in", self.ramp_in, "must lie in [0, length)");
        }
        Ok(())
    }

    /// G_d(n) = G_d(n₀)·(n/n₀)^(−w), m³.
    pub fn psd(&self, n: f64) -> f64 {
        self.class.g0() * (n / N0).powf(-WAVINESS)
    }

    /// The wavenumber spacing Δn = 1/L and the index range of the n_k, inclusive.
    fn wavenumbers(&self) -> (f64, usize, usize) {
        let dn = 1.0 / self.length;
        let k0 = ((self.n_min / dn).ceil() as usize).max(1);
        let k1 = (self.n_max / dn).floor() as usize;
        (dn, k0, k1)
    }

    /// Variance of the generated height, Σ_k G_d(n_k)·Δn, m².
    pub fn variance(&self) -> f64 {
        let (dn, k0, k1) = self.wavenumbers();
        (k0..=k1).map(|k| self.psd(k as f64 * dn) * dn).sum()
    }

    /// The heights of one track at x_k = x_start + k·dx, k = 0..=L/dx, without the fade-in.
    pub fn track_samples(&self, seed: u64) -> Result<Vec<f64>, SimulationError> {
        self.validate()?;
        let (dn, k0, k1) = self.wavenumbers();
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let m = (self.length / self.dx).round() as usize;
        let mut h = vec![0.0; m + 1];
        for k in k0..=k1 {
            let n = k as f64 * dn;
            let sigma = (self.psd(n) * dn).sqrt();
            let (a, b) = (sigma * normal(&mut rng), sigma * normal(&mut rng));
            // cos/sin of 2π n x_j by rotation (x_j measured from x_start).
            let (s1, c1) = (2.0 * PI * n * self.dx).sin_cos();
            let (mut c, mut s) = (1.0, 0.0);
            for (j, hj) in h.iter_mut().enumerate() {
                if j % 256 == 0 {
                    (s, c) = (2.0 * PI * n * j as f64 * self.dx).sin_cos();
                }
                *hj += a * c + b * s;
                (c, s) = (c * c1 - s * s1, s * c1 + c * s1);
            }
        }
        Ok(h)
    }

    /// One track as a height profile: flat before x_start, faded in over `ramp_in`.
    fn track(&self, seed: u64) -> Result<HeightProfile, SimulationError> {
        let h = self.track_samples(seed)?;
        let mut xs = Vec::with_capacity(h.len() + 1);
        let mut hs = Vec::with_capacity(h.len() + 1);
        xs.push(self.x_start - 1.0);
        hs.push(0.0);
        for (j, &hj) in h.iter().enumerate() {
            let s = j as f64 * self.dx;
            let fade = if s < self.ramp_in {
                0.5 - 0.5 * (PI * s / self.ramp_in).cos()
            } else {
                1.0
            };
            xs.push(self.x_start + s);
            hs.push(fade * hj);
        }
        HeightProfile::new(xs, hs)
    }
}

/// A standard normal deviate by Box–Muller from two uniforms in (0, 1].
fn normal(rng: &mut ChaCha8Rng) -> f64 {
    let uniform =
        |rng: &mut ChaCha8Rng| ((rng.next_u64() >> 11) as f64 + 1.0) / (1u64 << 53) as f64;
    let (u1, u2) = (uniform(rng), uniform(rng));
    (-2.0 * u1.ln()).sqrt() * (2.0 * PI * u2).cos()
}

/// A road with a left (y > 0) and a right (y ≤ 0) wheel track.
#[derive(Clone, Debug, PartialEq)]
pub struct TwoTrackRoad {
    /// The track under the left wheels.
    pub left: HeightProfile,
    /// The track under the right wheels.
    pub right: HeightProfile,
}

impl TwoTrackRoad {
    /// Generates both tracks of an ISO 8608 road (seeds `seed` and `seed + 1`).
    pub fn iso8608(settings: &IsoRoadSettings) -> Result<Self, SimulationError> {
        Ok(Self {
            left: settings.track(settings.seed)?,
            right: settings.track(settings.seed.wrapping_add(1))?,
        })
    }

    /// The track on the side of y.
    fn track(&self, y: f64) -> &HeightProfile {
        if y > 0.0 {
            &self.left
        } else {
            &self.right
        }
    }
}

impl RoadSurface for TwoTrackRoad {
    fn height(&self, x: f64, y: f64) -> f64 {
        self.track(y).height_at(x)
    }

    /// The section of the track under the section's origin (the wheel centre): a wheel
    /// stays on its track over its contact patch.
    fn visit_section(
        &self,
        origin: Vector2<f64>,
        direction: Vector2<f64>,
        s_min: f64,
        s_max: f64,
        visit: &mut dyn FnMut(f64, f64),
    ) {
        self.track(origin.y)
            .visit_section(origin, direction, s_min, s_max, visit);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn classes_and_settings() {
        assert_eq!("B".parse::<RoadClass>(), Ok(RoadClass::B));
        assert!("D".parse::<RoadClass>().unwrap_err().contains("'D'"));
        let s = IsoRoadSettings::new(RoadClass::A, 1, 0.0, 100.0);
        assert!((s.psd(N0) - 16e-6).abs() < 1e-20);
        assert!((s.psd(0.2) - 4e-6).abs() < 1e-18);
        let mut bad = s.clone();
        bad.n_max = 20.0;
        assert!(bad.validate().unwrap_err().to_string().contains("n_max"));
    }

    #[test]
    fn tracks_are_reproducible_faded_in_and_differ() {
        let s = IsoRoadSettings::new(RoadClass::C, 7, 10.0, 60.0);
        let r1 = TwoTrackRoad::iso8608(&s).unwrap();
        let r2 = TwoTrackRoad::iso8608(&s).unwrap();
        assert_eq!(r1, r2);
        assert_ne!(r1.left, r1.right);
        assert_eq!(r1.height(5.0, 0.8), 0.0);
        assert_eq!(r1.height(10.0, -0.8), 0.0);
        assert_eq!(r1.height(30.0, 0.8), r1.left.height_at(30.0));
        assert_eq!(r1.height(30.0, -0.8), r1.right.height_at(30.0));
    }
}
