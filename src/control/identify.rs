//! The linear truck the causal floor forecast uses: a finite impulse response from the road
//! height under the front axle to the vertical acceleration of the cabin floor under the
//! seat, identified per speed from a full-model run over a random sequence of bumps and
//! dips. The rear axle's response to the same road, a wheelbase later, is inside the FIR:
//! its memory spans the wheelbase's delay plus the truck's settling time. Its input is not
//! the road height under the axle but the path of a rigid wheel of the tyre's radius rolling
//! over it ([`wheel_path`]): a tyre meets a bump's edge ahead of its contact point, so the
//! floor answers before the height under the axle changes, and no linear FIR of that height
//! can.

use nalgebra::{DMatrix, DVector};

use super::floor::RecordedFloor;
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
    /// Radius of the wheel whose path is the input r, m (0: r is the road height).
    pub wheel_radius: f64,
    /// The largest bump height of the road it was identified on, m: the model is meant for
    /// roads whose wheel path stays within it.
    pub max_height: f64,
    /// Taps h_j: a_f(t) = Σ_j h_j r(t − jΔ), 1/s² (per metre of road height), r the wheel
    /// path ([`wheel_path`]) under the front axle.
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
    /// Largest bump height of the identification road, m (default 0.10).
    pub max_height: f64,
    /// Ridge weight, relative to the mean diagonal of the normal equations (default 1e-6).
    pub ridge: f64,
    /// Whether the input is the front tyre's wheel path (true, the default) or the road
    /// height under the axle (false).
    pub wheel_path: bool,
}

impl Default for IdentificationSettings {
    fn default() -> Self {
        IdentificationSettings {
            step: 0.01,
            settling: 1.5,
            duration: 40.0,
            seed: 8608,
            max_height: 0.10,
            ridge: 1e-6,
            wheel_path: true,
        }
    }
}

impl FloorModel {
    /// The model's floor acceleration on the grid for inputs `road[k]` = r(kΔ) (the wheel
    /// path under the front axle), r = 0 before k = 0.
    pub fn response(&self, road: &[f64]) -> Vec<f64> {
        (0..road.len())
            .map(|k| {
                let m = self.taps.len().min(k + 1);
                (0..m).map(|j| self.taps[j] * road[k - j]).sum()
            })
            .collect()
    }
}

/// The path of a rigid wheel of `radius` rolling over the road `height` at `x`, less the
/// radius: max over |s| ≤ radius of height(x + s) + √(radius² − s²) − radius, sampled every
/// 2.5 cm (the road itself for radius 0). A tyre meets a bump's edge ahead of its contact
/// point and bridges a dip; this is what the suspension is driven by.
pub fn wheel_path(height: impl Fn(f64) -> f64, x: f64, radius: f64) -> f64 {
    if radius <= 0.0 {
        return height(x);
    }
    let n = (radius / 0.025).ceil() as i32;
    let ds = radius / n as f64;
    (-n..=n)
        .map(|i| {
            let s = i as f64 * ds;
            height(x + s) + (radius * radius - s * s).max(0.0).sqrt() - radius
        })
        .fold(f64::NEG_INFINITY, f64::max)
}

/// The x of the front and rear axles' contact points at `model`'s equilibrium on a flat road,
/// and the unloaded radius of the front tyre (the one touching furthest forward).
fn axle_positions(model: &Model) -> Result<(f64, f64, f64, Manoeuvre<'_>), SimulationError> {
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
    let touching: Vec<(f64, f64)> = d
        .out
        .tyres
        .iter()
        .zip(&model.tyres)
        .filter(|(o, _)| o.penetration > 0.0)
        .map(|(o, t)| (o.contact.x, t.params.r0))
        .collect();
    let Some(&(front, radius)) = touching.iter().max_by(|a, b| a.0.total_cmp(&b.0)) else {
        return Err(SimulationError::Input(
            "no tyre touches the road at the initial state".into(),
        ));
    };
    let rear = touching.iter().map(|t| t.0).fold(f64::INFINITY, f64::min);
    Ok((front, rear, radius, m))
}

/// The identification road: flat for 3 m ahead of the front axle, then random sin² bumps
/// and dips (0.2–3 m long, heights uniform in −3 cm … `max_height`) and trapezoids,
/// separated by 0.5–6 m of flat road.
pub fn identification_road(
    front: f64,
    length: f64,
    max_height: f64,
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
        let height: f64 = rng.gen_range(-0.03..max_height);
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
    let (front, rear, radius, _) = axle_positions(model)?;
    let wheel_radius = if settings.wheel_path { radius } else { 0.0 };
    let memory = (front - rear) / speed + settings.settling;
    let taps = (memory / settings.step).ceil() as usize;
    let duration = settings.duration.max(12.0 * memory);
    let road = identification_road(front, speed * duration, settings.max_height, settings.seed)?;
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
    let floor = RecordedFloor {
        record_step: manoeuvre.grid.step,
        values: run.signals.column(column),
        step: settings.step,
    };
    let samples = (duration / settings.step).floor() as usize;
    let y: Vec<f64> = (0..samples)
        .map(|k| floor.at(k as f64 * settings.step))
        .collect();
    let r: Vec<f64> = (0..samples)
        .map(|k| {
            let x = front + speed * k as f64 * settings.step;
            wheel_path(|x| road.height_at(x), x, wheel_radius)
        })
        .collect();
    Ok(FloorModel {
        speed,
        step: settings.step,
        wheel_radius,
        max_height: settings.max_height,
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

    /// The wheel path over a step of height h at 0, the wheel's centre at x < 0 within its
    /// radius R of the edge: the wheel rests on the edge, h + √(R² − x²) − R when that is
    /// above the road (hand-derived); a narrow pothole is bridged; radius 0 is the road.
    #[test]
    fn wheel_path_rides_over_a_step_and_bridges_a_pothole() {
        let (r, h): (f64, f64) = (0.5, 0.1);
        let step = |x: f64| if x >= 0.0 { h } else { 0.0 };
        for x in [-0.2_f64, -0.1, -0.025] {
            let want = h + (r * r - x * x).sqrt() - r;
            assert!((wheel_path(step, x, r) - want).abs() < 1e-12, "{x}");
        }
        assert_eq!(wheel_path(step, -0.45, r), 0.0);
        assert!((wheel_path(step, 0.3, r) - h).abs() < 1e-12);
        assert_eq!(wheel_path(step, -0.2, 0.0), 0.0);
        let pothole = |x: f64| if x.abs() < 0.05 { -0.1 } else { 0.0 };
        let want = (r * r - 0.05_f64.powi(2)).sqrt() - r; // resting on the rims at ±5 cm
        assert!((wheel_path(pothole, 0.0, r) - want).abs() < 1e-12);
        assert_eq!(wheel_path(pothole, 0.0, 0.0), -0.1);
    }

    /// A known FIR is recovered from its response to a random input.
    #[test]
    fn least_squares_recovers_a_known_fir() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let r: Vec<f64> = (0..600).map(|_| rng.gen_range(-1.0..1.0)).collect();
        let truth = FloorModel {
            speed: 1.0,
            step: 0.01,
            wheel_radius: 0.0,
            max_height: 1.0,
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
