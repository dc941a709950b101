//! Scoring of one sampled seat acceleration (paper eq. 16, 17, 22; ISO 2631-1 and -5;
//! docs/design.md#8-criteria): the [`Scoring`] of a time grid (n_e, C, duration, quadrature) turns
//! a recorded signal into every criterion at once, the [`Metrics`] that `study evaluate` prints and
//! the tables report; [`CriterionKind`] names the criterion one of its forms minimises.

use std::str::FromStr;

use serde::{Deserialize, Serialize};

use super::criteria::{dominant_extrema, omega1, omega2, omega_ref, trapezoid_weights};
use super::iso2631::{vibration_dose_value, weighted_rms};
use super::iso2631_5::spinal_dose;
use super::problem::{CriterionForm, SampledSignal};
use crate::error::SettingsError;
use crate::simulation::integrator::TimeGrid;

/// Which criterion is minimised.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum CriterionKind {
    /// Ω1: squares of the dominant extrema (eq. 16).
    Omega1,
    /// Ω2: root mean quad as the paper writes it (eq. 17).
    Omega2,
    /// Ω_ref: the common yardstick (eq. 22).
    OmegaRef,
}

impl FromStr for CriterionKind {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "omega1" => Ok(Self::Omega1),
            "omega2" => Ok(Self::Omega2),
            "omega-ref" => Ok(Self::OmegaRef),
            _ => Err(format!(
                "unknown criterion '{s}' (expected omega1, omega2 or omega-ref)"
            )),
        }
    }
}

impl CriterionKind {
    /// The command-line name.
    pub fn name(self) -> &'static str {
        match self {
            Self::Omega1 => "omega1",
            Self::Omega2 => "omega2",
            Self::OmegaRef => "omega-ref",
        }
    }
}

/// The criteria of one signal.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Metrics {
    /// Ω1 (eq. 16, without penalties).
    pub omega1: f64,
    /// Ω2 (eq. 17, without penalties).
    pub omega2: f64,
    /// Ω_ref (eq. 22).
    pub omega_ref: f64,
    /// ISO 2631-1 W_k-weighted RMS acceleration a_w, m/s².
    pub a_w: f64,
    /// Vibration dose value, m/s^1.75.
    pub vdv: f64,
    /// ISO 2631-5 equivalent static spinal compressive stress of the record as one exposure,
    /// S_ed = m_z·D_z, MPa (0 in records written before it was scored).
    #[serde(default)]
    pub s_ed: f64,
    /// Largest |a|, m/s².
    pub peak_acc: f64,
    /// RMS of a, m/s².
    pub rms_acc: f64,
}

/// How a signal sampled on one time grid is scored: the number of dominant extrema n_e
/// and the weight C of the paper's criteria, the duration t_e, the step and the
/// trapezoidal quadrature weights of the grid's samples t_k = k·h, k = 0..N.
#[derive(Clone, Debug, PartialEq)]
pub struct Scoring {
    n_e: usize,
    c: f64,
    step: f64,
    duration: f64,
    weights: Vec<f64>,
}

/// The paper's number of dominant extrema n_e (docs/design.md#8-criteria).
pub const DEFAULT_N_E: usize = 10;
/// The paper's weight C of Ω1 and Ω2.
pub const DEFAULT_C: f64 = 1.0;

impl Scoring {
    /// The scoring of signals on `grid` with `n_e` ≥ 1 extrema and weight `c` > 0.
    pub fn new(n_e: usize, c: f64, grid: &TimeGrid) -> Result<Self, SettingsError> {
        if n_e == 0 {
            return Err(SettingsError::new("n_e", n_e, "must be >= 1"));
        }
        if !(c.is_finite() && c > 0.0) {
            return Err(SettingsError::new("c", c, "must be finite and > 0"));
        }
        let times: Vec<f64> = (0..=grid.steps).map(|k| grid.time(k)).collect();
        Ok(Self {
            n_e,
            c,
            step: grid.step,
            duration: grid.time(grid.steps),
            weights: trapezoid_weights(&times),
        })
    }

    /// The paper's scoring (n_e = 10, C = 1) on `grid`.
    pub fn paper(grid: &TimeGrid) -> Self {
        Self::new(DEFAULT_N_E, DEFAULT_C, grid).expect("the paper's n_e and C are valid")
    }

    /// Number of dominant extrema n_e.
    pub fn n_e(&self) -> usize {
        self.n_e
    }

    /// Weight C.
    pub fn c(&self) -> f64 {
        self.c
    }

    /// Duration t_e, s.
    pub fn duration(&self) -> f64 {
        self.duration
    }

    /// Quadrature weights of the samples.
    pub fn weights(&self) -> &[f64] {
        &self.weights
    }

    /// The form of `criterion` under this scoring.
    pub fn form(&self, criterion: CriterionKind) -> CriterionForm {
        match criterion {
            CriterionKind::Omega1 => CriterionForm::Omega1 { c: self.c },
            CriterionKind::Omega2 => CriterionForm::Omega2 {
                c: self.c,
                duration: self.duration,
            },
            CriterionKind::OmegaRef => CriterionForm::OmegaRef {
                duration: self.duration,
            },
        }
    }

    /// Indices of the n_e dominant extrema of `a`.
    pub fn extrema(&self, a: &[f64]) -> Vec<usize> {
        dominant_extrema(a, self.n_e)
    }

    /// `a` with this scoring's weights, extrema and duration.
    pub fn sampled(&self, a: Vec<f64>) -> SampledSignal {
        SampledSignal {
            extrema: self.extrema(&a),
            weights: self.weights.clone(),
            duration: self.duration,
            values: a,
        }
    }

    /// Every criterion of `a`, one sample per grid point.
    ///
    /// # Panics
    /// If `a` does not have one value per sample of the grid.
    pub fn metrics(&self, a: &[f64]) -> Metrics {
        assert_eq!(a.len(), self.weights.len(), "one value per grid sample");
        let (w, duration) = (&self.weights, self.duration);
        let extrema = self.extrema(a);
        let ms: f64 = a.iter().zip(w).map(|(v, w)| w * v * v).sum::<f64>() / duration;
        Metrics {
            omega1: omega1(a, &extrema, self.c),
            omega2: omega2(a, w, self.c, duration),
            omega_ref: omega_ref(a, w, &extrema, duration),
            a_w: weighted_rms(a, self.step),
            vdv: vibration_dose_value(a, self.step),
            s_ed: spinal_dose(a, self.step).s_ed,
            peak_acc: a.iter().fold(0.0, |m: f64, v| m.max(v.abs())),
            rms_acc: ms.sqrt(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn metrics_of_a_constant_signal_by_hand() {
        // a = 2 on t ∈ [0, 1] with h = 0.25: mean square 4, RMS 2, peak 2; one lobe, so
        // one extremum: Ω1 = C·4, Ω_ref = 4 + 2; Ω2 = C (Σ w a⁴)^{1/4} / t_e = 2.
        let grid = TimeGrid::new(0.25, 1.0).unwrap();
        let s = Scoring::new(3, 1.5, &grid).unwrap();
        let m = s.metrics(&[2.0; 5]);
        assert!((m.rms_acc - 2.0).abs() < 1e-12 && (m.peak_acc - 2.0).abs() < 1e-12);
        assert_eq!(s.extrema(&[2.0; 5]).len(), 1);
        assert!((m.omega1 - 6.0).abs() < 1e-12, "{}", m.omega1);
        assert!((m.omega_ref - 6.0).abs() < 1e-12, "{}", m.omega_ref);
        assert!((m.omega2 - 3.0).abs() < 1e-12, "{}", m.omega2);
        let sampled = s.sampled(vec![2.0; 5]);
        assert!((sampled.omega_ref() - m.omega_ref).abs() < 1e-15);
        assert!((sampled.criterion(&s.form(CriterionKind::Omega1)) - m.omega1).abs() < 1e-15);
    }

    #[test]
    fn refused_settings_name_the_field() {
        let grid = TimeGrid::new(0.25, 1.0).unwrap();
        assert_eq!(Scoring::new(0, 1.0, &grid).unwrap_err().field, "n_e");
        assert_eq!(Scoring::new(1, -1.0, &grid).unwrap_err().field, "c");
        let paper = Scoring::paper(&grid);
        assert_eq!((paper.n_e(), paper.c(), paper.duration()), (10, 1.0, 1.0));
    }
}
