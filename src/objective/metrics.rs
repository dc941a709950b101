//! Every criterion of one sampled seat acceleration at once (paper eq. 16, 17, 22; ISO 2631-1):
//! what `study evaluate` prints and the study tables report.

use serde::{Deserialize, Serialize};

use super::criteria::{dominant_extrema, omega1, omega2, omega_ref};
use super::iso2631::{vibration_dose_value, weighted_rms};

/// The criteria of one signal.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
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
    /// Largest |a|, m/s².
    pub peak_acc: f64,
    /// RMS of a, m/s².
    pub rms_acc: f64,
}

impl Metrics {
    /// The criteria of `a` sampled with quadrature `weights` at uniform step `dt` over `duration`.
    pub fn of(a: &[f64], weights: &[f64], dt: f64, duration: f64, n_e: usize, c: f64) -> Self {
        let extrema = dominant_extrema(a, n_e);
        let ms: f64 = a.iter().zip(weights).map(|(v, w)| w * v * v).sum::<f64>() / duration;
        Self {
            omega1: omega1(a, &extrema, c),
            omega2: omega2(a, weights, c, duration),
            omega_ref: omega_ref(a, weights, &extrema, duration),
            a_w: weighted_rms(a, dt),
            vdv: vibration_dose_value(a, dt),
            peak_acc: a.iter().fold(0.0, |m: f64, v| m.max(v.abs())),
            rms_acc: ms.sqrt(),
        }
    }
}
