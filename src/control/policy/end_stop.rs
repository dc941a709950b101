//! Predictive end-stop protection on top of the learned policy's command
//! (docs/policy.md#the-end-stop-filter): the seat is predicted a short way ahead with the
//! command held, on the policy's own floor forecast, and the damping raised just enough to
//! keep the predicted travel within a limit.

use serde::{Deserialize, Serialize};

use nalgebra::Vector2;

use super::{FORECAST_FEATURES, FORECAST_TIMES_S, INPUTS, STATE_FEATURES};
use crate::control::seat_prediction::{SeatPredictor, SeatState};
use crate::simulation::controller::SeatCommand;

/// Prediction step of the filter, s (the forecast inputs' first spacing).
const STEP_S: f64 = 0.01;
/// Most prediction steps (the forecast inputs' 1 s horizon).
const MAX_STEPS: usize = 100;
/// Bisection steps on the damping (the interval's 2⁻⁶ of the damping range).
const BISECTIONS: usize = 6;

/// The filter's settings, stated in the policy file (`end_stop_filter`): while the seat
/// predicted over `horizon_s` with the command held would travel beyond `limit_m`, the
/// damping is raised to the least (within 1/64 of the range above the network's) that keeps
/// it within, or to the largest if none does. The prediction is the MPC's seat model
/// (z̈ = −(c z + d ż)/m − a_f, the realised (c, d) following the command through the
/// actuator lag) driven by the floor forecast among the policy's inputs, linear between
/// its points; the stiffness stays the network's. Not learned, not used in training.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EndStopFilter {
    /// Travel the predicted seat must stay within, m.
    pub limit_m: f64,
    /// How far ahead the seat is predicted, s (at most the forecast's 1 s).
    pub horizon_s: f64,
}

/// The seat's state for the prediction: travel z (m), relative velocity ż (m/s) and the
/// realised stiffness and damping.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SeatNow {
    /// Travel, m.
    pub travel: f64,
    /// Relative velocity, m/s.
    pub relative_velocity: f64,
    /// Realised stiffness and damping (N/m, N·s/m).
    pub realised: SeatCommand,
    /// Suspended mass, kg.
    pub mass: f64,
    /// Actuator time constant, s (0: realised at once).
    pub lag: f64,
}

impl EndStopFilter {
    /// Checks the settings; the error names the field.
    pub fn validate(&self) -> Result<(), String> {
        if !(self.limit_m.is_finite() && self.limit_m > 0.0) {
            return Err(format!("limit_m must be positive, not {}", self.limit_m));
        }
        let longest = FORECAST_TIMES_S[FORECAST_FEATURES - 1];
        if !(self.horizon_s >= STEP_S && self.horizon_s <= longest) {
            return Err(format!(
                "horizon_s must be within {STEP_S}–{longest} s, not {}",
                self.horizon_s
            ));
        }
        Ok(())
    }

    /// The command `c` with the filter's damping, for the seat `now` and the policy's
    /// features `x` (the floor acceleration now and its forecast); `damping_max` is the
    /// largest damping, N·s/m. Allocates nothing.
    pub fn apply(
        &self,
        c: SeatCommand,
        now: &SeatNow,
        x: &[f64; INPUTS],
        damping_max: f64,
    ) -> SeatCommand {
        let steps = ((self.horizon_s / STEP_S).round() as usize).clamp(1, MAX_STEPS);
        let floor = floor_on_grid(x, steps);
        let within = |d: f64| {
            let command = SeatCommand {
                stiffness: c.stiffness,
                damping: d,
            };
            predicted_peak(now, command, &floor[..=steps]) <= self.limit_m
        };
        if c.damping >= damping_max || within(c.damping) {
            return c;
        }
        let damping = if within(damping_max) {
            // within(lo) is false, within(hi) true.
            let (mut lo, mut hi) = (c.damping, damping_max);
            for _ in 0..BISECTIONS {
                let mid = 0.5 * (lo + hi);
                if within(mid) {
                    hi = mid;
                } else {
                    lo = mid;
                }
            }
            hi
        } else {
            damping_max
        };
        SeatCommand {
            stiffness: c.stiffness,
            damping,
        }
    }
}

/// The floor acceleration at t = k·STEP_S, k = 0 … steps: the measured one at 0, the
/// forecast inputs at their times, linear between them.
fn floor_on_grid(x: &[f64; INPUTS], steps: usize) -> [f64; MAX_STEPS + 1] {
    let mut grid = [0.0; MAX_STEPS + 1];
    let forecast = &x[STATE_FEATURES..];
    let (mut t0, mut a0) = (0.0, x[5]);
    let mut next = 0;
    for (k, g) in grid.iter_mut().enumerate().take(steps + 1) {
        let t = k as f64 * STEP_S;
        while next < FORECAST_FEATURES && FORECAST_TIMES_S[next] < t - 1e-12 {
            (t0, a0) = (FORECAST_TIMES_S[next], forecast[next]);
            next += 1;
        }
        *g = if next == FORECAST_FEATURES {
            a0
        } else {
            let (t1, a1) = (FORECAST_TIMES_S[next], forecast[next]);
            a0 + (a1 - a0) * (t - t0) / (t1 - t0)
        };
    }
    grid
}

/// The largest |z| of the seat from `now` over the grid's steps with `c` held
/// ([`SeatPredictor::step`]: classical RK4 on (z, ż, c_r, d_r), the floor linear within
/// each step).
fn predicted_peak(now: &SeatNow, c: SeatCommand, floor: &[f64]) -> f64 {
    let model = SeatPredictor {
        mass: now.mass,
        lag: now.lag,
        step: STEP_S,
    };
    let u = Vector2::new(c.stiffness, c.damping);
    let mut x = SeatState::new(
        now.travel,
        now.relative_velocity,
        now.realised.stiffness,
        now.realised.damping,
    );
    let mut peak = x[0].abs();
    for w in floor.windows(2) {
        x = model.step(&x, &u, w[0], w[1]);
        peak = peak.max(x[0].abs());
    }
    peak
}

#[cfg(test)]
mod tests {
    use super::*;

    fn seat(travel: f64, relative_velocity: f64, lag: f64) -> SeatNow {
        SeatNow {
            travel,
            relative_velocity,
            realised: SeatCommand {
                stiffness: 1e4,
                damping: 500.0,
            },
            mass: 140.0,
            lag,
        }
    }

    /// Features whose floor acceleration now and ahead is `a(t)`.
    fn features(a: impl Fn(f64) -> f64) -> [f64; INPUTS] {
        let mut x = [0.0; INPUTS];
        x[5] = a(0.0);
        for (k, t) in FORECAST_TIMES_S.iter().enumerate() {
            x[STATE_FEATURES + k] = a(*t);
        }
        x
    }

    #[test]
    fn the_floor_is_linear_between_the_forecast_points() {
        // A piecewise-linear a(t) with its breaks at forecast points is read exactly.
        let a = |t: f64| {
            if t <= 0.1 {
                2.0 - 10.0 * t
            } else {
                1.0 + 3.0 * (t - 0.1)
            }
        };
        let grid = floor_on_grid(&features(a), 100);
        for (k, g) in grid.iter().enumerate() {
            let t = k as f64 * STEP_S;
            assert!((g - a(t)).abs() < 1e-12, "{t} s: {g} vs {}", a(t));
        }
        // Beyond the last point (1 s) it holds: the grid stops at 100 steps anyway.
        assert_eq!(grid.len(), MAX_STEPS + 1);
    }

    #[test]
    fn the_prediction_follows_the_damped_oscillator() {
        // No lag, no floor motion: z(t) = e^(−ζωt)(z₀ cos ω_d t + (v₀ + ζω z₀)/ω_d sin ω_d t).
        let now = seat(0.01, 0.4, 0.0);
        let c = SeatCommand {
            stiffness: 2e4,
            damping: 800.0,
        };
        let (m, k, d) = (now.mass, c.stiffness, c.damping);
        let w = (k / m).sqrt();
        let zeta = d / (2.0 * (k * m).sqrt());
        let wd = w * (1.0 - zeta * zeta).sqrt();
        let (z0, v0) = (now.travel, now.relative_velocity);
        let z = |t: f64| {
            (-zeta * w * t).exp()
                * (z0 * (wd * t).cos() + (v0 + zeta * w * z0) / wd * (wd * t).sin())
        };
        let steps = 30;
        let want = (0..=steps)
            .map(|k| z(k as f64 * STEP_S).abs())
            .fold(0.0, f64::max);
        let got = predicted_peak(&now, c, &[0.0; 31]);
        // RK4 at ωΔ = 0.12 over 30 steps: ~1e-6 of the peak.
        assert!((got - want).abs() < 1e-5 * want, "{got} vs {want}");
        // A floor accelerating upwards at a constant a pushes the seat down: the static
        // deflection −m a / k is where it settles.
        let a = 3.0;
        let slow = SeatCommand {
            stiffness: 2e4,
            damping: 4000.0,
        };
        let still = seat(-m * a / k, 0.0, 0.0);
        let peak = predicted_peak(&still, slow, &[a; 101]);
        assert!((peak - m * a / k).abs() < 1e-12, "{peak}");
    }

    #[test]
    fn the_filter_raises_the_damping_just_enough_and_only_when_needed() {
        let filter = EndStopFilter {
            limit_m: 0.072,
            horizon_s: 0.2,
        };
        let d_max = 4000.0;
        let c = SeatCommand {
            stiffness: 1e4,
            damping: 100.0,
        };
        let x = features(|_| 0.0);
        // Near the middle and slow: untouched.
        assert_eq!(filter.apply(c, &seat(0.02, 0.1, 0.01), &x, d_max), c);
        // Towards the stop fast: the damping rises, the stiffness stays.
        let fast = seat(0.05, 0.6, 0.01);
        let out = filter.apply(c, &fast, &x, d_max);
        assert_eq!(out.stiffness, c.stiffness);
        assert!(out.damping > c.damping && out.damping < d_max, "{out:?}");
        let peak = |d: f64| {
            let steps = 20;
            predicted_peak(
                &fast,
                SeatCommand {
                    stiffness: c.stiffness,
                    damping: d,
                },
                &floor_on_grid(&x, steps)[..=steps],
            )
        };
        assert!(peak(out.damping) <= filter.limit_m);
        // Within the bisection's resolution of the least damping that keeps it within.
        let resolution = (d_max - c.damping) / 64.0;
        assert!(peak(out.damping - resolution) > filter.limit_m);
        // Where even the largest damping cannot keep it within: the largest.
        let hopeless = seat(0.07, 1.5, 0.01);
        assert_eq!(filter.apply(c, &hopeless, &x, d_max).damping, d_max);
        // A floor pushing the seat towards the stop asks for more damping than a still one.
        let pushed = filter.apply(c, &fast, &features(|_| -8.0), d_max);
        assert!(pushed.damping > out.damping, "{pushed:?} vs {out:?}");
    }

    #[test]
    fn bad_settings_are_refused() {
        for (limit_m, horizon_s) in [(0.0, 0.2), (f64::NAN, 0.2), (0.07, 0.0), (0.07, 2.0)] {
            let f = EndStopFilter { limit_m, horizon_s };
            assert!(f.validate().is_err(), "{f:?}");
        }
        assert!(EndStopFilter {
            limit_m: 0.072,
            horizon_s: 0.2
        }
        .validate()
        .is_ok());
    }
}
