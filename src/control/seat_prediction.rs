//! The seat model the controllers predict with: the decoupled seat of docs/limit.md with the
//! cabin axis vertical and the level control's preload balancing gravity, so that
//! z̈ = −(c z + d ż)/m − a_f and the seat's absolute acceleration is a = −(c z + d ż)/m, with
//! the realised (c, d) following the commanded ones through the first-order actuator lag
//! τ ċ = c_cmd − c. State x = (z, ż, c, d), input u = (c_cmd, d_cmd), disturbance a_f (the
//! floor's vertical acceleration, linear between the prediction grid's points). One step is
//! classical RK4; [`SeatPredictor::step_with_tangent`] also returns its exact Jacobians.

use nalgebra::{Matrix4, Matrix4x2, Vector2, Vector4};

/// The prediction model's constants.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SeatPredictor {
    /// Seat + driver mass m, kg.
    pub mass: f64,
    /// Actuator time constant τ, s (0: the command is realised at once).
    pub lag: f64,
    /// Prediction step Δ, s.
    pub step: f64,
}

/// The seat state (z, ż, c, d).
pub type SeatState = Vector4<f64>;

impl SeatPredictor {
    /// ẋ for state `x`, command `u` and floor acceleration `af`.
    fn rate(&self, x: &SeatState, u: &Vector2<f64>, af: f64) -> SeatState {
        let lag = if self.lag > 0.0 {
            (u - Vector2::new(x[2], x[3])) / self.lag
        } else {
            Vector2::zeros()
        };
        Vector4::new(
            x[1],
            -(x[2] * x[0] + x[3] * x[1]) / self.mass - af,
            lag[0],
            lag[1],
        )
    }

    /// ∂ẋ/∂x at `x` (∂ẋ/∂u is constant: [`Self::rate_input`]).
    fn rate_state(&self, x: &SeatState) -> Matrix4<f64> {
        let (m, l) = (self.mass, self.lag_rate());
        Matrix4::new(
            0.0,
            1.0,
            0.0,
            0.0,
            -x[2] / m,
            -x[3] / m,
            -x[0] / m,
            -x[1] / m,
            0.0,
            0.0,
            -l,
            0.0,
            0.0,
            0.0,
            0.0,
            -l,
        )
    }

    fn rate_input(&self) -> Matrix4x2<f64> {
        let l = self.lag_rate();
        Matrix4x2::new(0.0, 0.0, 0.0, 0.0, l, 0.0, 0.0, l)
    }

    fn lag_rate(&self) -> f64 {
        if self.lag > 0.0 {
            1.0 / self.lag
        } else {
            0.0
        }
    }

    /// The state after one step Δ from `x` with the command `u` held and the floor
    /// acceleration going linearly from `af0` to `af1`. Without a lag (τ = 0) the realised
    /// (c, d) are set to `u` at the step's start.
    pub fn step(&self, x: &SeatState, u: &Vector2<f64>, af0: f64, af1: f64) -> SeatState {
        // The state part of [`Self::step_with_tangent`], the same operations in the same
        // order (the same numbers), without the Jacobians.
        let h = self.step;
        let mut x0 = *x;
        if self.lag <= 0.0 {
            x0[2] = u[0];
            x0[3] = u[1];
        }
        let amid = 0.5 * (af0 + af1);
        let k1 = self.rate(&x0, u, af0);
        let k2 = self.rate(&(x0 + 0.5 * h * k1), u, amid);
        let k3 = self.rate(&(x0 + 0.5 * h * k2), u, amid);
        let k4 = self.rate(&(x0 + h * k3), u, af1);
        x0 + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    }

    /// [`Self::step`] and its Jacobians ∂x⁺/∂x (4 × 4) and ∂x⁺/∂u (4 × 2), by forward
    /// tangents through the four stages.
    pub fn step_with_tangent(
        &self,
        x: &SeatState,
        u: &Vector2<f64>,
        af0: f64,
        af1: f64,
    ) -> (SeatState, Matrix4<f64>, Matrix4x2<f64>) {
        let h = self.step;
        let mut x0 = *x;
        let (mut jx0, mut ju0) = (Matrix4::identity(), Matrix4x2::zeros());
        if self.lag <= 0.0 {
            x0[2] = u[0];
            x0[3] = u[1];
            jx0[(2, 2)] = 0.0;
            jx0[(3, 3)] = 0.0;
            ju0[(2, 0)] = 1.0;
            ju0[(3, 1)] = 1.0;
        }
        let amid = 0.5 * (af0 + af1);
        let bu = self.rate_input();
        let k1 = self.rate(&x0, u, af0);
        let (a1, b1) = (self.rate_state(&x0), bu);
        let (j1x, j1u) = (a1 * jx0, a1 * ju0 + b1);
        let x2 = x0 + 0.5 * h * k1;
        let k2 = self.rate(&x2, u, amid);
        let a2 = self.rate_state(&x2);
        let j2x = a2 * (jx0 + 0.5 * h * j1x);
        let j2u = a2 * (ju0 + 0.5 * h * j1u) + bu;
        let x3 = x0 + 0.5 * h * k2;
        let k3 = self.rate(&x3, u, amid);
        let a3 = self.rate_state(&x3);
        let j3x = a3 * (jx0 + 0.5 * h * j2x);
        let j3u = a3 * (ju0 + 0.5 * h * j2u) + bu;
        let x4 = x0 + h * k3;
        let k4 = self.rate(&x4, u, af1);
        let a4 = self.rate_state(&x4);
        let j4x = a4 * (jx0 + h * j3x);
        let j4u = a4 * (ju0 + h * j3u) + bu;
        let next = x0 + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
        let jx = jx0 + h / 6.0 * (j1x + 2.0 * j2x + 2.0 * j3x + j4x);
        let ju = ju0 + h / 6.0 * (j1u + 2.0 * j2u + 2.0 * j3u + j4u);
        (next, jx, ju)
    }

    /// The seat's absolute vertical acceleration a = −(c z + d ż)/m and its gradient in x.
    pub fn acceleration(&self, x: &SeatState) -> (f64, Vector4<f64>) {
        let m = self.mass;
        let a = -(x[2] * x[0] + x[3] * x[1]) / m;
        (a, Vector4::new(-x[2] / m, -x[3] / m, -x[0] / m, -x[1] / m))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn model() -> SeatPredictor {
        SeatPredictor {
            mass: 105.0,
            lag: 0.01,
            step: 0.01,
        }
    }

    /// The tangents agree with central differences of the step.
    #[test]
    fn tangents_match_finite_differences() {
        let p = model();
        let x = Vector4::new(0.02, -0.3, 5e4, 1500.0);
        let u = Vector2::new(2e4, 3000.0);
        let (next, jx, ju) = p.step_with_tangent(&x, &u, 1.0, -2.0);
        // The state-only step is the same numbers.
        assert_eq!(p.step(&x, &u, 1.0, -2.0), next);
        let instant = SeatPredictor { lag: 0.0, ..p };
        assert_eq!(
            instant.step(&x, &u, 1.0, -2.0),
            instant.step_with_tangent(&x, &u, 1.0, -2.0).0
        );
        for i in 0..4 {
            let e = [1e-6, 1e-5, 1.0, 1e-2][i];
            let mut xp = x;
            let mut xm = x;
            xp[i] += e;
            xm[i] -= e;
            let fd = (p.step(&xp, &u, 1.0, -2.0) - p.step(&xm, &u, 1.0, -2.0)) / (2.0 * e);
            for r in 0..4 {
                assert!(
                    (fd[r] - jx[(r, i)]).abs() < 1e-6 * (1.0 + fd[r].abs()),
                    "x {r},{i}"
                );
            }
        }
        for i in 0..2 {
            let mut up = u;
            let mut um = u;
            up[i] += 1.0;
            um[i] -= 1.0;
            let fd = (p.step(&x, &up, 1.0, -2.0) - p.step(&x, &um, 1.0, -2.0)) / 2.0;
            for r in 0..4 {
                assert!(
                    (fd[r] - ju[(r, i)]).abs() < 1e-6 * (1.0 + fd[r].abs()),
                    "u {r},{i}"
                );
            }
        }
    }

    /// A seat at rest on a floor accelerating at a constant 1 m/s² with no spring force:
    /// z = −t²/2 exactly (RK4 integrates the quadratic exactly), and the lag relaxes the
    /// stiffness towards its command as 1 − e^{−t/τ} (to RK4's accuracy).
    #[test]
    fn free_seat_on_an_accelerating_floor() {
        let p = SeatPredictor {
            mass: 100.0,
            lag: 0.01,
            step: 0.001,
        };
        let mut x = Vector4::new(0.0, 0.0, 0.0, 0.0);
        let u = Vector2::new(1.0, 0.0);
        for _ in 0..100 {
            // c grows from 0 but z c stays tiny; compare with the exact free fall closely.
            x = p.step(&x, &u, 1.0, 1.0);
        }
        let t: f64 = 0.1;
        assert!((x[0] + 0.5 * t * t).abs() < 1e-5, "{}", x[0]);
        assert!((x[2] - (1.0 - (-t / 0.01).exp())).abs() < 1e-6, "{}", x[2]);
    }
}
