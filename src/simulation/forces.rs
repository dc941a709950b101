//! External generalized forces Q (docs/design.md#2-the-default-vehicle to #5-drive-and-steering):
//! body-point and coordinate spring–dampers, the seat spring with level-control preload, Fiala
//! tyres at their road contacts, and the drive torque through an open symmetric differential.
//! Allocation-free.
//!
//! Body-point forces are accumulated as spatial forces on their links
//! ([`Workspace::external`]); [`super::recursive::add_external_forces`] turns them into
//! generalized forces Q = Jᵀ F in one backward pass over the tree.

use nalgebra::Vector3;

use super::actuator::Actuator;
use super::contact::{contact_point, ContactPiece};
use super::recursive::point_position;
use super::road::RoadSurface;
use super::seat::SeatSchedule;
use super::spatial::Force;
use super::tyre::{
    fiala, longitudinal_slip_stiffness, tyre_axes, TyreForces, TyreKinematics, V_MIN,
};
use super::workspace::Workspace;
use crate::error::SimulationError;
use crate::model::Model;

/// What one tyre did at the last evaluation.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TyreOutput {
    /// Forces and slips in the tyre axes.
    pub forces: TyreForces,
    /// Contact point (world), m; zero without contact.
    pub contact: Vector3<f64>,
    /// Penetration, m.
    pub penetration: f64,
    /// Longitudinal tyre axis e_x (world), along which the slip velocity v_sx of the
    /// contact point is measured; zero without contact.
    pub slip_direction: Vector3<f64>,
    /// Longitudinal slip damping −∂F_x/∂v_sx = (∂F_x/∂κ) / max(|V_x|, v_min), N·s/m: the
    /// rate of the stiff wheel-spin mode, for a linearly implicit integrator; 0 without
    /// contact.
    pub slip_damping: f64,
    /// The piece of the road polyline the contact point lies on (NaN ends without contact).
    pub contact_piece: ContactPiece,
}

/// Adds the spring–damper forces of the model: body-point elements to `ws.external`,
/// coordinate elements to `q_gen`. Needs the kinematics in `ws`.
pub fn add_spring_dampers(
    model: &Model,
    ws: &mut Workspace,
    q: &[f64],
    qd: &[f64],
    q_gen: &mut [f64],
) {
    for e in &model.spring_dampers {
        let pa = point_position(ws, e.a.link, &e.a.point);
        let pb = point_position(ws, e.b.link, &e.b.point);
        let va =
            e.a.link
                .map_or(Vector3::zeros(), |l| ws.velocity[l].point_velocity(&pa));
        let vb =
            e.b.link
                .map_or(Vector3::zeros(), |l| ws.velocity[l].point_velocity(&pb));
        let axis = match e.b.link {
            Some(l) => ws.rotation[l] * e.axis,
            None => e.axis,
        };
        let stretch = (pa - pb).dot(&axis);
        let rate = (va - vb).dot(&axis);
        let force = axis * (-(e.stiffness * stretch + e.damping * rate));
        if let Some(l) = e.a.link {
            ws.external[l] += Force {
                n: pa.cross(&force),
                f: force,
            };
        }
        if let Some(l) = e.b.link {
            ws.external[l] += Force {
                n: -pb.cross(&force),
                f: -force,
            };
        }
    }
    for s in &model.coordinate_springs {
        let c = s.coordinate;
        q_gen[c] -= s.stiffness * q[c] + s.damping * qd[c];
    }
}

/// The seat element's force on the seat coordinate at one evaluation, with the realised
/// stiffness and damping that made it.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SeatForce {
    /// Force F on the seat coordinate, N.
    pub force: f64,
    /// Realised stiffness c, N/m.
    pub stiffness: f64,
    /// Realised damping d, N·s/m.
    pub damping: f64,
}

/// The seat force F = −c(t)·z − d(t)·ż + F₀ (+ the end stops' force beyond their travel,
/// [`crate::model::elements::EndStops`]) on the seat coordinate; returns it with the
/// realised (c, d). With an `actuator` (a controlled run), (c, d) are its realised values at
/// `t` and the schedule is not read; otherwise they come from the schedule, and with a
/// semi-active law d comes from the law, fed the seat origin's vertical velocity (from the
/// kinematics in `ws`) and ż.
#[allow(clippy::too_many_arguments)]
pub fn add_seat_force(
    model: &Model,
    ws: &Workspace,
    seat: &SeatSchedule,
    actuator: Option<&Actuator>,
    preload: f64,
    t: f64,
    q: &[f64],
    qd: &[f64],
    q_gen: &mut [f64],
) -> SeatForce {
    let Some(s) = &model.seat else {
        return SeatForce::default();
    };
    let c = s.coordinate;
    let (stiffness, damping) = match (actuator, seat.semi_active()) {
        (Some(a), _) => {
            let r = a.realised(t);
            (r.stiffness, r.damping)
        }
        (None, None) => (seat.stiffness(t), seat.damping(t)),
        (None, Some(law)) => {
            let origin = &model.bodies[s.body].frame.offset;
            let v = super::recursive::point_velocity(ws, Some(s.link), origin);
            (seat.stiffness(t), law.damping(seat.damping(t), v.z, qd[c]))
        }
    };
    let mut f = -stiffness * q[c] - damping * qd[c] + preload;
    if let Some(stops) = &s.end_stops {
        let stop = stops.force(q[c]);
        if stop != 0.0 {
            f += stop;
        }
    }
    q_gen[c] += f;
    SeatForce {
        force: f,
        stiffness,
        damping,
    }
}

/// Adds the tyre forces to `ws.external`; fills `out` (one entry per tyre). Errors on a
/// penetration beyond R0/2. Needs the kinematics in `ws`.
pub fn add_tyre_forces<R: RoadSurface + ?Sized>(
    model: &Model,
    ws: &mut Workspace,
    road: &R,
    t: f64,
    out: &mut [TyreOutput],
) -> Result<(), SimulationError> {
    for (tyre, o) in model.tyres.iter().zip(out.iter_mut()) {
        *o = TyreOutput::default();
        let l = tyre.link;
        let centre = ws.rotation[l] * tyre.centre + ws.position[l];
        let axis = ws.rotation[l] * tyre.spin_axis;
        let Some(contact) = contact_point(road, &centre, &axis, tyre.params.r0) else {
            continue;
        };
        if contact.penetration > 0.5 * tyre.params.r0 {
            return Err(SimulationError::Diverged {
                time: t,
                body: model.bodies[tyre.wheel_body].name.clone(),
                message: format!(
                    "tyre '{}' penetrates the road by {:.3} m (> R0/2)",
                    tyre.name, contact.penetration
                ),
            });
        }
        let Some((e_x, e_y)) = tyre_axes(&axis, &contact.normal) else {
            continue;
        };
        let v = ws.velocity[l].point_velocity(&centre);
        let kin = TyreKinematics {
            penetration: contact.penetration,
            penetration_rate: -v.dot(&contact.normal),
            vx: v.dot(&e_x),
            vy: v.dot(&e_y),
            omega: ws.velocity[l].w.dot(&axis),
        };
        let f = fiala(&tyre.params, &kin);
        let force = e_x * f.fx + e_y * f.fy + contact.normal * f.fz;
        let moment = axis * f.my + contact.normal * f.mz;
        ws.external[l] += Force::at_point(&force, &contact.point, &moment);
        *o = TyreOutput {
            forces: f,
            contact: contact.point,
            penetration: contact.penetration,
            slip_direction: e_x,
            slip_damping: longitudinal_slip_stiffness(&tyre.params, &f) / kin.vx.abs().max(V_MIN),
            contact_piece: contact.piece,
        };
    }
    Ok(())
}

/// Drive torque of the PID speed controller: Kp·e + integral state, limited; Kd is not
/// supported (it would make the torque depend on the acceleration being solved for).
pub fn drive_torque(model: &Model, qd: &[f64], integral: f64) -> f64 {
    let Some(d) = &model.drive else { return 0.0 };
    let error = d.speed - qd[d.speed_coordinate];
    (d.kp * error + integral).clamp(-d.torque_limit, d.torque_limit)
}

/// Adds the drive torque split equally over the driven wheels (open symmetric differential).
/// The axle's reaction is internal to the wheel's joint: a generalized force on the wheel's
/// spin coordinate alone (docs/design.md#5-drive-and-steering).
pub fn add_drive_torque(model: &Model, torque: f64, q_gen: &mut [f64]) {
    let Some(d) = &model.drive else { return };
    let share = torque / d.wheel_coordinates.len() as f64;
    for &c in &d.wheel_coordinates {
        q_gen[c] += share;
    }
}
