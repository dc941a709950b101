//! The initial state (DESIGN §6): steady rolling on the flat road before the bump — every
//! generalized acceleration zero, solved by Newton's method for the sag coordinates, the seat
//! preload F₀, the drive torque (it initialises the PID integral) and the wheel spin rates.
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
        .filter(|c| !model.prescribed.contains(c) && !wheels.contains(c) && !root_neutral.contains(c) && Some(*c) != seat)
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
pub fn solve_equilibrium<R: RoadSurface + ?Sized>(model: &Model, road: &R, seat: &SeatSchedule) -> Result<InitialState, SimulationError> {
    let speed = model.drive.as_ref().map_or(0.0, |d| d.speed);
    let lay = layout(model, speed);
    if lay.rows.len() != lay.unknowns.len() {
        return Err(SimulationError::Input(format!("equilibrium: {} equations for {} unknowns", lay.rows.len(), lay.unknowns.len())));
    }
    let mut dynamics = VehicleDynamics::new(model, road, seat.clone(), 0.0);
    let n = model.dof();
    let mut base = vec![0.0; 2 * n + 1];
    for c in root_coordinates(model, &[JointKind::Tx]) {
        base[n + c] = speed;
    }
    let r0 = model.tyres.iter().map(|t| t.params.r0).fold(0.0, f64::max);
    for c in root_coordinates(model, &[JointKind::Tz]) {
        base[c] = r0 - 0.05;
    }
    let mut u = initial_guess(model, &lay, speed, r0);
    let mut net = vec![0.0; n];
    let mut res = residual(&mut dynamics, &lay, &base, &u, &mut net)?;
    for iteration in 0..60 {
        let norm = res.amax();
        if norm < 1e-8 {
            return Ok(finish(&lay, &base, &u, net, norm, iteration));
        }
        let jac = jacobian(&mut dynamics, &lay, &base, &u, &res, &mut net)?;
        let Some(step) = jac.lu().solve(&(-&res)) else {
            return Err(SimulationError::Equilibrium { residual: norm, iterations: iteration });
        };
        let mut lambda = 1.0;
        loop {
            let trial = &u + &step * lambda;
            let r_trial = residual(&mut dynamics, &lay, &base, &trial, &mut net);
            if let Ok(r) = r_trial {
                if r.amax() < norm || lambda < 1e-3 {
                    u = trial;
                    res = r;
                    break;
                }
            }
            lambda *= 0.5;
            if lambda < 1e-4 {
                return Err(SimulationError::Equilibrium { residual: norm, iterations: iteration });
            }
        }
    }
    residual(&mut dynamics, &lay, &base, &u, &mut net)?;
    Err(SimulationError::Equilibrium { residual: res.amax(), iterations: 60 })
}

fn initial_guess(model: &Model, lay: &Layout, speed: f64, r0: f64) -> DVector<f64> {
    DVector::from_iterator(
        lay.unknowns.len(),
        lay.unknowns.iter().map(|u| match u {
            Unknown::Position(_) => 0.0,
            Unknown::Rate(_) => speed / r0,
            Unknown::Preload => model.seat.as_ref().map_or(0.0, |s| model.bodies[s.body].inertia.mass * model.gravity),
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

fn residual<R: RoadSurface + ?Sized>(d: &mut VehicleDynamics<'_, R>, lay: &Layout, base: &[f64], u: &DVector<f64>, net: &mut [f64]) -> Result<DVector<f64>, SimulationError> {
    let n = d.model.dof();
    let (y, preload, _) = state_of(lay, base, u, n);
    d.seat_preload = preload;
    d.net_forces(0.0, &y, net)?;
    Ok(DVector::from_iterator(lay.rows.len(), lay.rows.iter().map(|&c| net[c])))
}

fn jacobian<R: RoadSurface + ?Sized>(d: &mut VehicleDynamics<'_, R>, lay: &Layout, base: &[f64], u: &DVector<f64>, r0: &DVector<f64>, net: &mut [f64]) -> Result<DMatrix<f64>, SimulationError> {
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

fn finish(lay: &Layout, base: &[f64], u: &DVector<f64>, net: Vec<f64>, residual: f64, iterations: usize) -> InitialState {
    let n = net.len();
    let (y, seat_preload, drive_torque) = state_of(lay, base, u, n);
    InitialState { y, seat_preload, drive_torque, residual, net_forces: net, iterations }
}
