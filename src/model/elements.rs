//! Force elements, tyres, seat, drive and steering resolved to link indices
//! (docs/design.md#2-the-default-vehicle, #5-drive-and-steering).

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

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
    /// The seat's end stops, if the vehicle has them (a force element of the seat).
    pub end_stops: Option<EndStops>,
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

/// The seat's end stops: a stiff progressive bump stop beyond ±`travel`, zero inside. Its force
/// on the seat coordinate is F = −sign(z)·(k₁·δ + k₃·δ³) with δ = |z| − travel > 0
/// (docs/control.md#end-stops; the fire truck's: `[seat.end_stops]` of its vehicle file).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EndStops {
    /// Free travel either side of the static position, m (the fire truck's 0.075).
    pub travel: f64,
    /// Linear stiffness k₁ of the stop, N/m (the fire truck's 2e5).
    pub stiffness: f64,
    /// Cubic (progressive) stiffness k₃ of the stop, N/m³ (the fire truck's 1e9).
    pub progressive_stiffness: f64,
}

impl EndStops {
    /// The stops' force on the seat coordinate at travel `z`, N: zero for |z| ≤ travel.
    pub fn force(&self, z: f64) -> f64 {
        let delta = z.abs() - self.travel;
        if delta <= 0.0 {
            return 0.0;
        }
        -z.signum() * (self.stiffness * delta + self.progressive_stiffness * delta.powi(3))
    }

    /// dF/dz at travel `z`, N/m (≤ 0): zero inside the free travel, −(k₁ + 3 k₃ δ²) beyond it.
    pub fn force_slope(&self, z: f64) -> f64 {
        let delta = z.abs() - self.travel;
        if delta <= 0.0 {
            return 0.0;
        }
        -(self.stiffness + 3.0 * self.progressive_stiffness * delta * delta)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn end_stop_force_by_hand() {
        let stops = EndStops {
            travel: 0.075,
            stiffness: 2e5,
            progressive_stiffness: 1e9,
        };
        assert_eq!(stops.force(0.0), 0.0);
        assert_eq!(stops.force(0.075), 0.0);
        assert_eq!(stops.force(-0.0749), 0.0);
        // δ = 0.01: 2e5·0.01 + 1e9·1e-6 = 2000 + 1000, against the travel.
        assert!((stops.force(0.085) + 3000.0).abs() < 1e-6);
        assert!((stops.force(-0.085) - 3000.0).abs() < 1e-6);
        // dF/dz = −(2e5 + 3·1e9·1e-4) = −5e5 either side, 0 inside; and a central difference.
        assert_eq!(stops.force_slope(0.07), 0.0);
        assert!((stops.force_slope(0.085) + 5e5).abs() < 1e-6);
        assert!((stops.force_slope(-0.085) + 5e5).abs() < 1e-6);
        let dz = 1e-7;
        let numeric = (stops.force(0.09 + dz) - stops.force(0.09 - dz)) / (2.0 * dz);
        assert!(
            (numeric - stops.force_slope(0.09)).abs() < 1e-2 * 5e5,
            "{numeric}"
        );
    }
}
