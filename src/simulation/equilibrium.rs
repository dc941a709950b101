//! The initial state (docs/design.md#6-initial-state-and-integration): steady rolling on the flat
//! road before the bump — every generalized acceleration zero, solved by Newton's method for the
//! sag coordinates, the seat preload F₀, the drive torque (it initialises the PID integral) and the
//! wheel spin rates.
//!
//! Which quantities are unknown is derived from the model: every coordinate except the
//! prescribed ones, the tyre wheels' spin coordinates, the seat coordinate (its static
//! position is z = 0 by the level control) and the root body's horizontal position and heading
//! (Tx, Ty, Rz: neutral on a flat road). Rows: every non-prescribed coordinate except the
//! root's Ty and Rz. Those two are left out because no unknown can balance them: with the
//! driver's seat off the centre-line the wheel loads differ left/right, load-proportional
//! rolling resistance then gives a small yaw moment (a few N·m) that only a steering
//! correction could cancel, and the steering is prescribed (δ = 0). Their residuals are
//! reported. Standing still (set speed 0), the root's Tx row and the wheel rows hold
//! trivially and are left out with the drive unknowns.

use nalgebra::{DMatrix, DVector};

use super::road::RoadSurface;
use super::seat::SeatSchedule;
use super::vehicle::VehicleDynamics;
use crate::error::SimulationError;
use crate::model::{JointKind, Model};

/// The steady initial state.
#[derive(Clone, Debug)]
pub struct InitialState {
    /// State y = [q, q̇, drive integral].
    pub y: Vec<f64>,
    /// Seat level-control preload F₀, N.
    pub seat_preload: f64,
    /// Drive torque that balances rolling resistance, N·m.
    pub drive_torque: f64,
    /// Largest |Q − bias| over the solved rows, N or N·m.
    pub residual: f64,
    /// Q − bias of every coordinate (prescribed ones: the steering reactions' negatives).
    pub net_forces: Vec<f64>,
    /// Newton iterations used.
    pub iterations: usize,
}

enum Unknown {
    Position(usize),
    Rate(usize),
    Preload,
    DriveTorque,
}

struct Layout {
    unknowns: Vec<Unknown>,
    rows: Vec<usize>,
}

fn root_coordinates(model: &Model, kinds: &[JointKind]) -> Vec<usize> {
    model
        .bodies
        .iter()
        .filter(|b| b.parent.is_none())
        .flat_map(|b| b.joints.iter())
        .filter(|(k, _)| kinds.contains(k))
        .map(|&(_, c)| c)
        .collect()
}

fn layout(model: &Model, speed: f64) -> Layout {
    let wheels: Vec<usize> = model
        .tyres
        .iter()
        .flat_map(|t| model.bodies[t.wheel_body].joints.iter())
        .filter(|(k, _)| *k == JointKind::Ry)
        .map(|&(_, c)| c)
        .collect();
    let root_tx = root_coordinates(model, &[JointKind::Tx]);
    let root_neutral = root_coordinates(model, &[JointKind::Tx, JointKind::Ty, JointKind::Rz]);
    let lateral_yaw = root_coordinates(model, &[JointKind::Ty, JointKind::Rz]);
    let seat = model.seat.as_ref().map(|s| s.coordinate);
    let rolling = speed != 0.0 && model.drive.is_some();
    let mut unknowns: Vec<Unknown> = (0..model.dof())
        .filter(|c| {
            !model.prescribed.contains(c)
                && !wheels.contains(c)
                && !root_neutral.contains(c)
                && Some(*c) != seat
        })
        .map(Unknown::Position)
        .collect();
    if seat.is_some() {
        unknowns.push(Unknown::Preload);
    }
    if rolling {
        unknowns.push(Unknown::DriveTorque);
        unknowns.extend(wheels.iter().map(|&c| Unknown::Rate(c)));
    }
    let rows = (0..model.dof())
        .filter(|c| !model.prescribed.contains(c) && !lateral_yaw.contains(c))
        .filter(|c| rolling || !(root_tx.contains(c) || wheels.contains(c)))
        .collect();
    Layout { unknowns, rows }
}

/// Solves the steady state at the drive's set speed (0 without a drive) on `road`, with the
/// vehicle's root at x = 0; `seat` only matters through its (zero) velocity terms.
///
/// Rolling is solved in two stages: first standing still (smooth in the unknowns), then from
/// that sag with pure-rolling wheel rates ω = V/(R0 − δ) and the drive torque that balances
/// the rolling-resistance moments, so that Newton starts inside the tyres' linear slip range.
pub fn solve_equilibrium<R: RoadSurface + ?Sized>(
    model: &Model,
    road: &R,
    seat: &SeatSchedule,
) -> Result<InitialState, SimulationError> {
    let speed = model.drive.as_ref().map_or(0.0, |d| d.speed);
    let mut dynamics = VehicleDynamics::new(model, road, seat.clone(), 0.0);
    let n = model.dof();
    let r0 = model.tyres.iter().map(|t| t.params.r0).fold(0.0, f64::max);
    let mut base = vec![0.0; 2 * n + 1];
    for c in root_coordinates(model, &[JointKind::Tz]) {
        base[c] = r0 - 0.05;
    }
    let standing = layout(model, 0.0);
    let u0 = initial_guess(model, &standing);
    let (u_stand, _, it0) = newton(&mut dynamics, &standing, &base, u0)?;
    let (y_stand, preload, _) = state_of(&standing, &base, &u_stand, n);
    if speed == 0.0 || model.drive.is_none() {
        return finish(&mut dynamics, &standing, &base, &u_stand, it0);
    }
    // Stage 2: rolling, from the standing sag.
    let rolling = layout(model, speed);
    let mut base_roll = y_stand.clone();
    for c in root_coordinates(model, &[JointKind::Tx]) {
        base_roll[n + c] = speed;
    }
    let mut net = vec![0.0; n];
    dynamics.seat_preload = preload;
    dynamics.net_forces(0.0, &base_roll, &mut net)?;
    let rolling_moment: f64 = model
        .tyres
        .iter()
        .zip(&dynamics.out.tyres)
        .map(|(t, o)| t.params.rolling_resistance * o.forces.fz * t.params.r0)
        .sum();
    let wheel_rate: Vec<f64> = model
        .tyres
        .iter()
        .zip(&dynamics.out.tyres)
        .map(|(t, o)| speed / (t.params.r0 - o.penetration))
        .collect();
    for unk in &rolling.unknowns {
        if let Unknown::Position(c) = unk {
            base_roll[*c] = base[*c];
        }
    }
    let mut wheel = 0;
    let u1 = DVector::from_iterator(
        rolling.unknowns.len(),
        rolling.unknowns.iter().map(|unk| match *unk {
            Unknown::Position(c) => y_stand[c] - base[c],
            Unknown::Preload => preload,
            Unknown::DriveTorque => rolling_moment,
            Unknown::Rate(_) => {
                wheel += 1;
                wheel_rate[wheel - 1]
            }
        }),
    );
    let (u, _, it1) = newton(&mut dynamics, &rolling, &base_roll, u1)?;
    finish(&mut dynamics, &rolling, &base_roll, &u, it0 + it1)
}

/// Damped Newton iterations on the layout's residual; returns (u, residual norm, iterations).
fn newton<R: RoadSurface + ?Sized>(
    dynamics: &mut VehicleDynamics<'_, R>,
    lay: &Layout,
    base: &[f64],
    mut u: DVector<f64>,
) -> Result<(DVector<f64>, f64, usize), SimulationError> {
    if lay.rows.len() != lay.unknowns.len() {
        return Err(SimulationError::Input(format!(
            "equilibrium: {} equations for {} unknowns",
            lay.rows.len(),
            lay.unknowns.len()
        )));
    }
    let mut net = vec![0.0; dynamics.model.dof()];
    let mut res = residual(dynamics, lay, base, &u, &mut net)?;
    for iteration in 0..MAX_ITERATIONS {
        let norm = res.amax();
        if norm < TOLERANCE {
            return Ok((u, norm, iteration));
        }
        let jac = jacobian(dynamics, lay, base, &u, &res, &mut net)?;
        let Some(step) = jac.lu().solve(&(-&res)) else {
            return Err(SimulationError::Equilibrium {
                residual: norm,
                iterations: iteration,
            });
        };
        let mut lambda = 1.0;
        loop {
            let trial = &u + &step * lambda;
            if let Ok(r) = residual(dynamics, lay, base, &trial, &mut net) {
                if r.amax() < norm {
                    u = trial;
                    res = r;
                    break;
                }
            }
            lambda *= 0.5;
            if lambda < 1e-6 {
                return Err(SimulationError::Equilibrium {
                    residual: norm,
                    iterations: iteration,
                });
            }
        }
    }
    Err(SimulationError::Equilibrium {
        residual: res.amax(),
        iterations: MAX_ITERATIONS,
    })
}

/// Newton stops when every solved row's |Q − bias| is below this, N or N·m.
const TOLERANCE: f64 = 1e-8;
const MAX_ITERATIONS: usize = 60;

fn initial_guess(model: &Model, lay: &Layout) -> DVector<f64> {
    DVector::from_iterator(
        lay.unknowns.len(),
        lay.unknowns.iter().map(|u| match u {
            Unknown::Position(_) => 0.0,
            Unknown::Rate(_) => 0.0,
            Unknown::Preload => model
                .seat
                .as_ref()
                .map_or(0.0, |s| model.bodies[s.body].inertia.mass * model.gravity),
            Unknown::DriveTorque => 0.0,
        }),
    )
}

fn state_of(lay: &Layout, base: &[f64], u: &DVector<f64>, n: usize) -> (Vec<f64>, f64, f64) {
    let mut y = base.to_vec();
    let (mut preload, mut torque) = (0.0, 0.0);
    for (k, unk) in lay.unknowns.iter().enumerate() {
        match *unk {
            Unknown::Position(c) => y[c] += u[k],
            Unknown::Rate(c) => y[n + c] = u[k],
            Unknown::Preload => preload = u[k],
            Unknown::DriveTorque => torque = u[k],
        }
    }
    y[2 * n] = torque;
    (y, preload, torque)
}

fn residual<R: RoadSurface + ?Sized>(
    d: &mut VehicleDynamics<'_, R>,
    lay: &Layout,
    base: &[f64],
    u: &DVector<f64>,
    net: &mut [f64],
) -> Result<DVector<f64>, SimulationError> {
    let n = d.model.dof();
    let (y, preload, _) = state_of(lay, base, u, n);
    d.seat_preload = preload;
    d.net_forces(0.0, &y, net)?;
    Ok(DVector::from_iterator(
        lay.rows.len(),
        lay.rows.iter().map(|&c| net[c]),
    ))
}

fn jacobian<R: RoadSurface + ?Sized>(
    d: &mut VehicleDynamics<'_, R>,
    lay: &Layout,
    base: &[f64],
    u: &DVector<f64>,
    r0: &DVector<f64>,
    net: &mut [f64],
) -> Result<DMatrix<f64>, SimulationError> {
    let m = lay.unknowns.len();
    let mut jac = DMatrix::zeros(lay.rows.len(), m);
    for k in 0..m {
        let h = match lay.unknowns[k] {
            Unknown::Position(_) => 1e-7,
            Unknown::Rate(_) => 1e-6,
            Unknown::Preload | Unknown::DriveTorque => 1e-3,
        };
        let mut up = u.clone();
        up[k] += h;
        let r = residual(d, lay, base, &up, net)?;
        jac.set_column(k, &((r - r0) / h));
    }
    Ok(jac)
}

fn finish<R: RoadSurface + ?Sized>(
    d: &mut VehicleDynamics<'_, R>,
    lay: &Layout,
    base: &[f64],
    u: &DVector<f64>,
    iterations: usize,
) -> Result<InitialState, SimulationError> {
    let n = d.model.dof();
    let mut net = vec![0.0; n];
    let r = residual(d, lay, base, u, &mut net)?;
    let (y, seat_preload, drive_torque) = state_of(lay, base, u, n);
    Ok(InitialState {
        y,
        seat_preload,
        drive_torque,
        residual: r.amax(),
        net_forces: net,
        iterations,
    })
}
