//! Force elements, tyres, seat, drive and steering resolved to link indices (DESIGN §2, §5).

use nalgebra::Vector3;

use super::tyre::TyreParams;

/// A point fixed on a body, expressed in the frame of the link that carries the body
/// (`link == None`: fixed to the ground, world coordinates).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PointRef {
    /// Carrying link, or None for the ground.
    pub link: Option<usize>,
    /// The point in that link's frame, m.
    pub point: Vector3<f64>,
}

/// A linear spring–damper between two body points along an axis of body B.
#[derive(Clone, Debug, PartialEq)]
pub struct SpringDamper {
    /// Element name.
    pub name: String,
    /// Point on body A.
    pub a: PointRef,
    /// Point on body B.
    pub b: PointRef,
    /// The axis in body B's link frame (unit).
    pub axis: Vector3<f64>,
    /// Stiffness, N/m.
    pub stiffness: f64,
    /// Damping, N·s/m.
    pub damping: f64,
}

/// A linear spring–damper on one coordinate.
#[derive(Clone, Debug, PartialEq)]
pub struct CoordinateSpring {
    /// Element name.
    pub name: String,
    /// Coordinate index.
    pub coordinate: usize,
    /// Stiffness.
    pub stiffness: f64,
    /// Damping.
    pub damping: f64,
}

/// A tyre on a wheel.
#[derive(Clone, Debug, PartialEq)]
pub struct Tyre {
    /// Tyre name.
    pub name: String,
    /// Wheel body index.
    pub wheel_body: usize,
    /// The link carrying the wheel.
    pub link: usize,
    /// Wheel centre (the wheel body's origin) in the link frame.
    pub centre: Vector3<f64>,
    /// Spin axis (the wheel's local y) in the link frame, unit.
    pub spin_axis: Vector3<f64>,
    /// Fiala parameters.
    pub params: TyreParams,
}

/// The seat spring–damper.
#[derive(Clone, Debug, PartialEq)]
pub struct Seat {
    /// Seat body index.
    pub body: usize,
    /// Link carrying the seat body.
    pub link: usize,
    /// Seat coordinate index.
    pub coordinate: usize,
    /// Reference stiffness, N/m.
    pub reference_stiffness: f64,
    /// Reference damping, N·s/m.
    pub reference_damping: f64,
}

/// PID speed control with an open symmetric differential.
#[derive(Clone, Debug, PartialEq)]
pub struct Drive {
    /// Coordinate whose rate is the forward speed.
    pub speed_coordinate: usize,
    /// Driven wheel spin coordinates.
    pub wheel_coordinates: Vec<usize>,
    /// Set point, m/s.
    pub speed: f64,
    /// Proportional gain.
    pub kp: f64,
    /// Integral gain.
    pub ki: f64,
    /// Derivative gain.
    pub kd: f64,
    /// Total torque limit, N·m.
    pub torque_limit: f64,
}
