//! Clipped linear-quadratic control of the decoupled seat, with and without preview
//! (docs/control.md#clipped-lqr): the seat as an active force F on the floor,
//! x = (z, ż, v_f) with z̈ = F/m − a_f and the floor velocity v̇_f = a_f − v_f/T_f (so that
//! the law can feed back the absolute motion, as skyhook does), cost Σ (F/m)² + ω_z⁴ z² +
//! ω_v² ż² per step; the desired force F = −K x (− Σ_j K_j a_f,k+j with the floor forecast
//! as a known disturbance: the preview-LQR feedforward) is realised by the damping (and, when
//! switched, the stiffness) within their bounds.

use nalgebra::{Matrix3, Matrix4, RowVector3, Vector3};

use super::floor::FloorForecast;
use crate::simulation::controller::{Controller, Measurement, SeatCommand};

/// How the stiffness is chosen.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StiffnessMode {
    /// Nominal c; only the damping realises the force.
    Nominal,
    /// The damping first, then the stiffness for what remains.
    Switched,
}

/// What the LQR is built from.
#[derive(Clone, Debug)]
pub struct LqrSetup {
    /// Name in the tables.
    pub name: String,
    /// Seat + driver mass, kg.
    pub mass: f64,
    /// Bounds of c (N/m) and d (N·s/m).
    pub bounds: [(f64, f64); 2],
    /// The nominal seat (c, d).
    pub nominal: [f64; 2],
    /// Discretisation step of the design (the forecast's step with a preview), s.
    pub step: f64,
    /// Travel weight frequency f_z (ω_z = 2π f_z), Hz.
    pub travel_frequency: f64,
    /// Relative-velocity weight frequency f_v, Hz.
    pub velocity_frequency: f64,
    /// Decay time T_f of the floor-velocity state, s.
    pub floor_velocity_time: f64,
    /// Preview length, s (0 without preview).
    pub preview: f64,
    /// Stiffness mode.
    pub stiffness: StiffnessMode,
}

/// The clipped LQR controller.
pub struct Lqr {
    setup: LqrSetup,
    gain: RowVector3<f64>,
    preview_gains: Vec<f64>,
    forecast: Option<Box<dyn FloorForecast>>,
    floor: Vec<f64>,
}

/// The exact zero-order-hold discretisation (A, B, E) of the design model at `setup.step`.
fn discretise(setup: &LqrSetup) -> (Matrix3<f64>, Vector3<f64>, Vector3<f64>) {
    // Continuous: ẋ = A x + B F + E a_f, augmented with the inputs to one 5×5 exponential;
    // F and a_f enter separately, so two 4×4 exponentials suffice.
    let ac = Matrix3::new(
        0.0,
        1.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        -1.0 / setup.floor_velocity_time,
    );
    let hold = |b: Vector3<f64>| {
        let mut m = Matrix4::zeros();
        m.fixed_view_mut::<3, 3>(0, 0).copy_from(&(ac * setup.step));
        m.fixed_view_mut::<3, 1>(0, 3).copy_from(&(b * setup.step));
        let e = m.exp();
        (
            e.fixed_view::<3, 3>(0, 0).into_owned(),
            e.fixed_view::<3, 1>(0, 3).into_owned(),
        )
    };
    let (a, b) = hold(Vector3::new(0.0, 1.0 / setup.mass, 0.0));
    let (_, e) = hold(Vector3::new(0.0, -1.0, 1.0));
    (a, b, e)
}

/// The discrete algebraic Riccati equation's solution P by fixed-point iteration, and the
/// gain K = (R + BᵀPB)⁻¹BᵀPA.
fn riccati(
    a: &Matrix3<f64>,
    b: &Vector3<f64>,
    q: &Matrix3<f64>,
    r: f64,
) -> (Matrix3<f64>, RowVector3<f64>) {
    let mut p = *q;
    for _ in 0..1_000_000 {
        let s = r + (b.transpose() * p * b)[0];
        let k = (b.transpose() * p * a) / s;
        let next = q + a.transpose() * p * a - a.transpose() * p * b * k;
        let change = (next - p).abs().max() / next.abs().max().max(1e-300);
        p = next;
        if change < 1e-13 {
            break;
        }
    }
    let s = r + (b.transpose() * p * b)[0];
    (p, (b.transpose() * p * a) / s)
}

impl Lqr {
    /// The controller; `forecast` is used (and required) when `setup.preview` > 0.
    pub fn new(setup: LqrSetup, forecast: Option<Box<dyn FloorForecast>>) -> Lqr {
        let (a, b, e) = discretise(&setup);
        let wz = 2.0 * std::f64::consts::PI * setup.travel_frequency;
        let wv = 2.0 * std::f64::consts::PI * setup.velocity_frequency;
        let q = Matrix3::from_diagonal(&Vector3::new(wz.powi(4), wv.powi(2), 0.0));
        let r = 1.0 / (setup.mass * setup.mass);
        let (p, gain) = riccati(&a, &b, &q, r);
        let forecast = forecast.filter(|_| setup.preview > 0.0);
        let count = if forecast.is_some() {
            (setup.preview / setup.step).round() as usize
        } else {
            0
        };
        let s = r + (b.transpose() * p * b)[0];
        let closed = a - b * gain;
        let mut v = p * e;
        let mut preview_gains = Vec::with_capacity(count);
        for _ in 0..count {
            preview_gains.push(b.dot(&v) / s);
            v = closed.transpose() * v;
        }
        Lqr {
            floor: vec![0.0; count],
            setup,
            gain,
            preview_gains,
            forecast,
        }
    }

    /// The feedback gain K on (z, ż, v_f).
    pub fn gain(&self) -> RowVector3<f64> {
        self.gain
    }

    /// The feedforward gains K_j on a_f,k+j.
    pub fn preview_gains(&self) -> &[f64] {
        &self.preview_gains
    }

    /// The (c, d) that realise the force `f` best at travel `z` and relative velocity `zd`.
    pub fn realise(&self, f: f64, z: f64, zd: f64) -> SeatCommand {
        let [(c0, c1), (d0, d1)] = self.setup.bounds;
        let [c_nom, d_nom] = self.setup.nominal;
        let damping = if zd.abs() > 1e-9 {
            (-(f + c_nom * z) / zd).clamp(d0, d1)
        } else {
            d_nom.clamp(d0, d1)
        };
        let stiffness = match self.setup.stiffness {
            StiffnessMode::Switched if z.abs() > 1e-9 => (-(f + damping * zd) / z).clamp(c0, c1),
            _ => c_nom,
        };
        SeatCommand { stiffness, damping }
    }
}

impl Controller for Lqr {
    fn name(&self) -> &str {
        &self.setup.name
    }

    fn reset(&mut self) {
        if let Some(f) = self.forecast.as_mut() {
            f.reset();
        }
    }

    fn command(&mut self, m: &Measurement<'_>) -> SeatCommand {
        let floor_velocity = m.seat_velocity - m.relative_velocity;
        let x = Vector3::new(m.travel, m.relative_velocity, floor_velocity);
        let mut force = -(self.gain * x)[0];
        if let Some(f) = self.forecast.as_mut() {
            f.forecast(m, &mut self.floor);
            force -= self
                .preview_gains
                .iter()
                .zip(&self.floor)
                .map(|(k, w)| k * w)
                .sum::<f64>();
        }
        self.realise(force, m.travel, m.relative_velocity)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn setup() -> LqrSetup {
        LqrSetup {
            name: "lqr-clipped".into(),
            mass: 105.0,
            bounds: [(1e4, 1.5e5), (10.0, 4000.0)],
            nominal: [9e4, 1500.0],
            step: 0.01,
            travel_frequency: 1.0,
            velocity_frequency: 1.0,
            floor_velocity_time: 1.0,
            preview: 0.5,
            stiffness: StiffnessMode::Nominal,
        }
    }

    /// The Riccati solution satisfies the DARE, and the closed loop is stable.
    #[test]
    fn riccati_solves_the_dare_and_stabilises() {
        let s = setup();
        let (a, b, _) = discretise(&s);
        let q = Matrix3::from_diagonal(&Vector3::new(1e2, 10.0, 0.0));
        let r = 1.0 / (s.mass * s.mass);
        let (p, k) = riccati(&a, &b, &q, r);
        let rhs = q + a.transpose() * p * a
            - a.transpose() * p * b * (b.transpose() * p * a) / (r + (b.transpose() * p * b)[0]);
        assert!((rhs - p).abs().max() < 1e-8 * p.abs().max());
        let closed = a - b * k;
        let eig = closed.complex_eigenvalues();
        assert!(eig.iter().all(|l| l.norm() < 1.0), "{eig}");
    }

    /// The discretisation of the double integrator by hand: A = [[1, h], [0, 1]],
    /// B = [h²/2m, h/m], and the floor velocity decays as e^{−h/T}.
    #[test]
    fn discretisation_by_hand() {
        let s = setup();
        let (a, b, e) = discretise(&s);
        let h = s.step;
        assert!((a[(0, 1)] - h).abs() < 1e-14 && (a[(0, 0)] - 1.0).abs() < 1e-14);
        assert!((b[0] - h * h / (2.0 * s.mass)).abs() < 1e-15);
        assert!((b[1] - h / s.mass).abs() < 1e-15);
        assert!((a[(2, 2)] - (-h / s.floor_velocity_time).exp()).abs() < 1e-14);
        assert!((e[1] + h).abs() < 1e-14);
    }

    /// The realised damping gives the desired force when it is within the bounds, and the
    /// nearest bound otherwise.
    #[test]
    fn realise_clips_to_the_bounds() {
        let l = Lqr::new(setup(), None);
        let (z, zd) = (0.01, 0.2);
        let want = -9e4 * z - 2000.0 * zd;
        let cmd = l.realise(want, z, zd);
        assert!((cmd.damping - 2000.0).abs() < 1e-9);
        assert_eq!(l.realise(5000.0, z, zd).damping, 10.0);
        assert_eq!(l.realise(-1e5, z, zd).damping, 4000.0);
        assert!(l.preview_gains().is_empty());
    }
}
