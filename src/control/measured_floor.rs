//! A floor-acceleration forecast from the measured floor acceleration alone (no road preview,
//! no drive signal): an autoregressive predictor fitted online, by recursive least squares, to
//! the samples measured so far, iterated over the horizon; before it has data, the present
//! measurement decaying as e^{−t/τ_c}. For a seat on a shaker (`study seat-test`), where there
//! is no road to preview (docs/seat-test.md#the-control-studys-controllers-on-the-rig).

use super::floor::FloorForecast;
use crate::simulation::controller::Measurement;

/// Settings of [`MeasuredFloor`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MeasuredFloorSettings {
    /// Forecast grid step Δ, s (the MPC's prediction step).
    pub step: f64,
    /// Period of the measurements, s (the control period T_c: one sample per call).
    pub period: f64,
    /// AR order p (0: the decaying hold alone).
    pub order: usize,
    /// Memory of the fit: forgetting factor λ = 1 − period / memory, s.
    pub memory: f64,
    /// Samples before the AR is used (the decaying hold until then).
    pub warmup: usize,
    /// Correction time τ_c of the decaying hold, s.
    pub correction_time: f64,
    /// Longest horizon served, s.
    pub horizon: f64,
}

impl Default for MeasuredFloorSettings {
    fn default() -> Self {
        Self {
            step: 0.01,
            period: 0.005,
            order: 16,
            memory: 10.0,
            warmup: 200,
            correction_time: 0.05,
            horizon: 1.5,
        }
    }
}

/// Largest diagonal of the RLS covariance before forgetting pauses (a floor that stops
/// moving would otherwise make P grow as λ^{−k}).
const COVARIANCE_CAP: f64 = 1e8;
/// Initial covariance P₀ = this · I ((m/s²)⁻²).
const INITIAL_COVARIANCE: f64 = 1e4;
/// Iterated predictions are clipped to this many r.m.s. of the measured floor.
const RMS_CLIP: f64 = 4.0;

/// The causal forecast from the floor's own past: a_f(t + jT) = Σ_i θ_i a_f(t + (j − i)T),
/// θ fitted by exponentially weighted RLS on the measured samples (period T), iterated
/// from the newest measured ones; the grid values at t + iΔ by linear interpolation. The
/// predictions are clipped to ±4 r.m.s. of the measured floor (an unstable fit cannot run
/// away). Allocates nothing per call.
#[derive(Clone, Debug)]
pub struct MeasuredFloor {
    settings: MeasuredFloorSettings,
    lambda: f64,
    /// The newest samples, newest first (length p).
    history: Vec<f64>,
    theta: Vec<f64>,
    /// p × p covariance, row-major.
    covariance: Vec<f64>,
    p_phi: Vec<f64>,
    /// Iterated predictions: the p newest samples, then the forecast at T, 2T, ….
    work: Vec<f64>,
    samples: usize,
    mean_square: f64,
}

impl MeasuredFloor {
    /// The forecast with `settings`.
    pub fn new(settings: MeasuredFloorSettings) -> MeasuredFloor {
        let p = settings.order;
        let ahead = (settings.horizon / settings.period).ceil() as usize + 2;
        let mut f = MeasuredFloor {
            lambda: (1.0 - settings.period / settings.memory).clamp(0.5, 1.0),
            history: vec![0.0; p],
            theta: vec![0.0; p],
            covariance: vec![0.0; p * p],
            p_phi: vec![0.0; p],
            work: vec![0.0; p + ahead],
            samples: 0,
            mean_square: 0.0,
            settings,
        };
        f.reset();
        f
    }

    /// The fitted AR coefficients θ_1 … θ_p (newest first).
    pub fn coefficients(&self) -> &[f64] {
        &self.theta
    }

    /// Whether the AR is in use (past its warm-up).
    pub fn fitted(&self) -> bool {
        self.settings.order > 0 && self.samples >= self.settings.warmup.max(self.settings.order)
    }

    /// One RLS update with the new sample `y` regressed on the history, then `y` enters it.
    fn learn(&mut self, y: f64) {
        let p = self.settings.order;
        self.samples += 1;
        let n = self.samples as f64;
        let w = (1.0 - self.lambda).max(1.0 / n);
        self.mean_square += w * (y * y - self.mean_square);
        if p == 0 {
            return;
        }
        if self.samples > p {
            let (phi, cov) = (&self.history, &self.covariance);
            let mut denom = self.lambda;
            let mut predicted = 0.0;
            for i in 0..p {
                let row = &cov[i * p..(i + 1) * p];
                self.p_phi[i] = row.iter().zip(phi).map(|(a, b)| a * b).sum();
                denom += phi[i] * self.p_phi[i];
                predicted += self.theta[i] * phi[i];
            }
            let error = y - predicted;
            let max_diag = (0..p).map(|i| cov[i * p + i]).fold(0.0, f64::max);
            let forget = if max_diag > COVARIANCE_CAP {
                1.0
            } else {
                self.lambda
            };
            for i in 0..p {
                let k = self.p_phi[i] / denom;
                self.theta[i] += k * error;
                for j in 0..p {
                    let c = &mut self.covariance[i * p + j];
                    *c = (*c - k * self.p_phi[j]) / forget;
                }
            }
        }
        self.history.rotate_right(1);
        self.history[0] = y;
    }
}

impl FloorForecast for MeasuredFloor {
    fn reset(&mut self) {
        let p = self.settings.order;
        self.history.fill(0.0);
        self.theta.fill(0.0);
        self.covariance.fill(0.0);
        for i in 0..p {
            self.covariance[i * p + i] = INITIAL_COVARIANCE;
        }
        self.samples = 0;
        self.mean_square = 0.0;
    }

    fn step(&self) -> f64 {
        self.settings.step
    }

    fn forecast(&mut self, m: &Measurement<'_>, out: &mut [f64]) {
        let now = m.floor_acceleration;
        self.learn(now);
        let s = self.settings;
        if !self.fitted() {
            let decay = if s.correction_time > 0.0 {
                (-s.step / s.correction_time).exp()
            } else {
                0.0
            };
            let mut v = now;
            for o in out.iter_mut() {
                *o = v;
                v *= decay;
            }
            return;
        }
        let p = s.order;
        let clip = RMS_CLIP * self.mean_square.sqrt();
        // work[p − 1 − i] = the i-th newest sample; predictions from work[p] on.
        for i in 0..p {
            self.work[p - 1 - i] = self.history[i];
        }
        let reach = (out.len().saturating_sub(1) as f64 * s.step / s.period).ceil() as usize;
        let ahead = reach.min(self.work.len() - p);
        for j in 0..ahead {
            let past = &self.work[j..j + p];
            let v: f64 = self
                .theta
                .iter()
                .zip(past.iter().rev())
                .map(|(a, b)| a * b)
                .sum();
            self.work[p + j] = v.clamp(-clip, clip);
        }
        // Time jT ahead of now ↔ work[p − 1 + j].
        let last = p - 1 + ahead;
        for (i, o) in out.iter_mut().enumerate() {
            let q = i as f64 * s.step / s.period;
            let j = q.floor() as usize;
            let r = q - j as f64;
            let at = |j: usize| self.work[(p - 1 + j).min(last)];
            *o = if r == 0.0 {
                at(j)
            } else {
                at(j) + r * (at(j + 1) - at(j))
            };
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn measurement(t: f64, af: f64) -> Measurement<'static> {
        Measurement {
            time: t,
            speed: 0.0,
            travel: 0.0,
            relative_velocity: 0.0,
            seat_velocity: 0.0,
            seat_acceleration: 0.0,
            floor_acceleration: af,
            preview: &[],
            preview_spacing: 0.0,
        }
    }

    /// Two sines (2 and 7 Hz) are an AR(4) process: after 5 s of samples the fitted predictor
    /// of the default order 16 continues them 0.5 s ahead to 2·10⁻³ m/s² (0.13 % of their
    /// 1.5 m/s² peak; measured 2.4·10⁻⁴). Order 4 or 8 converge far slower at 200 samples/s,
    /// where the lines' regressors are nearly collinear.
    #[test]
    fn ar_forecasts_two_sines() {
        let s = MeasuredFloorSettings::default();
        assert_eq!(s.order, 16);
        let signal = |t: f64| {
            (2.0 * std::f64::consts::PI * 2.0 * t).sin()
                + 0.5 * (2.0 * std::f64::consts::PI * 7.0 * t + 1.0).cos()
        };
        let mut f = MeasuredFloor::new(s);
        let mut out = vec![0.0; 51];
        for k in 0..1000 {
            let t = k as f64 * s.period;
            f.forecast(&measurement(t, signal(t)), &mut out);
        }
        assert!(f.fitted());
        let t = 999.0 * s.period;
        for (i, o) in out.iter().enumerate() {
            let want = signal(t + i as f64 * s.step);
            assert!((o - want).abs() < 2e-3, "{i}: {o} vs {want}");
        }
    }

    /// Before the warm-up the forecast is the present measurement decaying as e^{−t/τ_c}.
    #[test]
    fn decaying_hold_before_the_warmup() {
        let s = MeasuredFloorSettings::default();
        let mut f = MeasuredFloor::new(s);
        let mut out = [0.0; 10];
        f.forecast(&measurement(0.0, 2.0), &mut out);
        for (i, o) in out.iter().enumerate() {
            let want = 2.0 * (-(i as f64) * s.step / s.correction_time).exp();
            assert!((o - want).abs() < 1e-12, "{i}");
        }
        assert!(!f.fitted());
    }

    /// A stable AR(2) process y_k = 1.6 y_{k−1} − 0.8 y_{k−2} + e_k (e uniform, zero mean) is
    /// recovered: the fitted θ of order 2 within 0.02 of (1.6, −0.8) after 20 000 samples
    /// (memory 1000 s: nearly no forgetting), and
    /// the forecast one period ahead is the noise-free prediction θ·(y_k, y_{k−1}) of the
    /// fitted coefficients (the AR iterated from the newest samples).
    #[test]
    fn rls_recovers_a_known_ar_process() {
        let s = MeasuredFloorSettings {
            order: 2,
            step: 0.005,
            memory: 1e3,
            ..MeasuredFloorSettings::default()
        };
        let mut f = MeasuredFloor::new(s);
        let mut state: u64 = 0x9e37_79b9_7f4a_7c15;
        let mut noise = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let (mut y1, mut y2) = (0.0, 0.0);
        let mut out = [0.0; 3];
        for k in 0..20_000 {
            let y = 1.6 * y1 - 0.8 * y2 + noise();
            f.forecast(&measurement(k as f64 * s.period, y), &mut out);
            (y2, y1) = (y1, y);
        }
        let theta = f.coefficients();
        assert!((theta[0] - 1.6).abs() < 0.02, "{theta:?}");
        assert!((theta[1] + 0.8).abs() < 0.02, "{theta:?}");
        assert_eq!(out[0], y1);
        let next = theta[0] * y1 + theta[1] * y2;
        assert!((out[1] - next).abs() < 1e-12, "{} vs {next}", out[1]);
        let after = theta[0] * next + theta[1] * y1;
        assert!((out[2] - after).abs() < 1e-12, "{} vs {after}", out[2]);
    }
}
