//! The linear truck the causal floor forecast uses: a finite impulse response from the road
//! height under the front axle to the vertical acceleration of the cabin floor under the
//! seat, identified per speed from a full-model run over a random sequence of bumps and
//! dips. The rear axle's response to the same road, a wheelbase later, is inside the FIR:
//! its memory spans the wheelbase's delay plus the truck's settling time.

use nalgebra::{DMatrix, DVector};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::error::SimulationError;
use crate::model::Model;
use crate::simulation::decoupled_seat::FLOOR_COLUMNS;
use crate::simulation::manoeuvre::{
    reference_schedule, step_for_speed, Manoeuvre, ManoeuvreSettings,
};
use crate::simulation::road::HeightProfile;
use crate::simulation::vehicle::VehicleDynamics;

/// The identified impulse response at one speed.
#[derive(Clone, Debug, PartialEq)]
pub struct FloorModel {
    /// Forward speed it was identified at, m/s.
    pub speed: f64,
    /// Grid step Δ, s.
    pub step: f64,
    /// Taps h_j: a_f(t) = Σ_j h_j r(t − jΔ), 1/s² (per metre of road height).
    pub taps: Vec<f64>,
}

/// Settings of the identification.
#[derive(Clone, Debug, PartialEq)]
pub struct IdentificationSettings {
    /// Grid step Δ of the FIR, s (default 0.01).
    pub step: f64,
    /// Memory beyond the wheelbase's delay, s (default 1.5).
    pub settling: f64,
    /// Simulated time of the identification run, s (default 40).
    pub duration: f64,
    /// Seed of the random bumps (default 8608).
    pub seed: u64,
    /// Ridge weight, relative to the mean diagonal of the normal equations (default 1e-6).
    pub ridge: f64,
}

impl Default for IdentificationSettings {
    fn default() -> Self {
        IdentificationSettings {
            step: 0.01,
            settling: 1.5,
            duration: 40.0,
            seed: 8608,
            ridge: 1e-6,
        }
    }
}

impl FloorModel {
    /// The model's floor acceleration on the grid for road heights `road[k]` = r(kΔ) under
    /// the front axle, the road flat (0) before k = 0.
    pub fn response(&self, road: &[f64]) -> Vec<f64> {
        (0..road.len())
            .map(|k| {
                let m = self.taps.len().min(k + 1);
                (0..m).map(|j| self.taps[j] * road[k - j]).sum()
            })
            .collect()
    }
}

/// The x of the front and rear axles' contact points at `model`'s equilibrium on a flat road.
fn axle_positions(model: &Model) -> Result<(f64, f64, Manoeuvre<'_>), SimulationError> {
    let settings = ManoeuvreSettings {
        duration: 0.1,
        ..ManoeuvreSettings::default()
    };
    let flat = HeightProfile::flat(-50.0, 50.0)?;
    let m = Manoeuvre::on_profile(model, &flat, &settings)?;
    let mut d = VehicleDynamics::new(
        model,
        &flat,
        reference_schedule(model),
        m.initial.seat_preload,
    );
    let mut res = vec![0.0; model.dof()];
    d.net_forces(0.0, &m.initial.y, &mut res)?;
    let xs: Vec<f64> = d
        .out
        .tyres
        .iter()
        .filter(|o| o.penetration > 0.0)
        .map(|o| o.contact.x)
        .collect();
    let front = xs.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let rear = xs.iter().copied().fold(f64::INFINITY, f64::min);
    if !front.is_finite() {
        return Err(SimulationError::Input(
            "no tyre touches the road at the initial state".into(),
        ));
    }
    Ok((front, rear, m))
}

/// The identification road: flat for 3 m ahead of the front axle, then random sin² bumps
/// and dips (0.2–3 m long, −3 … +10 cm) and trapezoids, separated by 0.5–6 m of flat road.
pub fn identification_road(
    front: f64,
    length: f64,
    seed: u64,
) -> Result<HeightProfile, SimulationError> {
    let dx = 0.01;
    let (x0, x1) = (front - 60.0, front + length + 60.0);
    let n = ((x1 - x0) / dx).ceil() as usize;
    let xs: Vec<f64> = (0..=n).map(|k| x0 + k as f64 * dx).collect();
    let mut hs = vec![0.0; xs.len()];
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut x = front + 3.0;
    while x < front + length {
        let len: f64 = rng.gen_range(0.2..3.0);
        let height: f64 = rng.gen_range(-0.03..0.10);
        let trapezoid = rng.gen_bool(0.3);
        for (xk, hk) in xs.iter().zip(hs.iter_mut()) {
            let s = (xk - x) / len;
            if (0.0..=1.0).contains(&s) {
                *hk += height
                    * if trapezoid {
                        (4.0 * s.min(1.0 - s)).min(1.0)
                    } else {
                        (std::f64::consts::PI * s).sin().powi(2)
                    };
            }
        }
        x += len + rng.gen_range(0.5..6.0);
    }
    HeightProfile::new(xs, hs)
}

/// Identifies the FIR of `model` at its drive speed: one full run with the reference seat
/// over [`identification_road`], least squares (ridge-regularised normal equations) on the
/// grid Δ.
pub fn identify(
    model: &Model,
    settings: &IdentificationSettings,
) -> Result<FloorModel, SimulationError> {
    let speed = model.drive.as_ref().map_or(0.0, |d| d.speed);
    if speed <= 0.0 {
        return Err(SimulationError::Input(
            "floor identification needs a model with a positive drive speed".into(),
        ));
    }
    let (front, rear, _) = axle_positions(model)?;
    let memory = (front - rear) / speed + settings.settling;
    let taps = (memory / settings.step).ceil() as usize;
    let duration = settings.duration.max(12.0 * memory);
    let road = identification_road(front, speed * duration, settings.seed)?;
    let manoeuvre_settings = ManoeuvreSettings {
        step: step_for_speed(speed * 3.6),
        duration,
        ..ManoeuvreSettings::default()
    };
    let manoeuvre = Manoeuvre::on_profile(model, &road, &manoeuvre_settings)?;
    let run = manoeuvre.simulate(&reference_schedule(model))?;
    let column = run
        .signals
        .index(FLOOR_COLUMNS[2])
        .ok_or_else(|| SimulationError::Input("the run records no floor acceleration".into()))?;
    let floor = run.signals.column(column);
    let h = manoeuvre.grid.step;
    let samples = (duration / settings.step).floor() as usize;
    let at = |t: f64| {
        let p = t / h;
        let k = (p.floor() as usize).min(floor.len() - 2);
        floor[k] + (p - k as f64) * (floor[k + 1] - floor[k])
    };
    let y: Vec<f64> = (0..samples).map(|k| at(k as f64 * settings.step)).collect();
    let r: Vec<f64> = (0..samples)
        .map(|k| road.height_at(front + speed * k as f64 * settings.step))
        .collect();
    Ok(FloorModel {
        speed,
        step: settings.step,
        taps: least_squares_fir(&r, &y, taps, settings.ridge),
    })
}

/// The `taps` FIR taps minimising Σ_k (y_k − Σ_j h_j r_{k−j})² + ridge·(tr R / taps)·‖h‖²,
/// r zero before k = 0. The normal matrix R_ij = Σ_k r_{k−i} r_{k−j} by its Toeplitz-like
/// recursion R_{i+1,j+1} = R_ij − r_{K−1−i} r_{K−1−j}.
pub fn least_squares_fir(r: &[f64], y: &[f64], taps: usize, ridge: f64) -> Vec<f64> {
    let k_len = r.len();
    let mut normal = DMatrix::zeros(taps, taps);
    for j in 0..taps {
        normal[(0, j)] = (j..k_len).map(|k| r[k] * r[k - j]).sum::<f64>();
        normal[(j, 0)] = normal[(0, j)];
    }
    for i in 0..taps - 1 {
        for j in i..taps - 1 {
            let tail = if k_len > j {
                r[k_len - 1 - i] * r[k_len - 1 - j]
            } else {
                0.0
            };
            let v = normal[(i, j)] - tail;
            normal[(i + 1, j + 1)] = v;
            normal[(j + 1, i + 1)] = v;
        }
    }
    let rhs = DVector::from_iterator(
        taps,
        (0..taps).map(|j| (j..k_len).map(|k| y[k] * r[k - j]).sum::<f64>()),
    );
    let scale = normal.trace() / taps as f64;
    for i in 0..taps {
        normal[(i, i)] += ridge * scale;
    }
    match normal.cholesky() {
        Some(c) => c.solve(&rhs).iter().copied().collect(),
        None => vec![0.0; taps],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A known FIR is recovered from its response to a random input.
    #[test]
    fn least_squares_recovers_a_known_fir() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let r: Vec<f64> = (0..600).map(|_| rng.gen_range(-1.0..1.0)).collect();
        let truth = FloorModel {
            speed: 1.0,
            step: 0.01,
            taps: vec![0.5, -1.0, 2.0, 0.0, 0.25],
        };
        let y = truth.response(&r);
        let h = least_squares_fir(&r, &y, 8, 0.0);
        for (j, hj) in h.iter().enumerate() {
            let want = truth.taps.get(j).copied().unwrap_or(0.0);
            assert!((hj - want).abs() < 1e-9, "tap {j}: {hj} vs {want}");
        }
    }
}
