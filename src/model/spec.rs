//! The vehicle description file (TOML through serde): bodies of a kinematic tree, force elements,
//! tyres, seat, drive and steering (docs/design.md#1-multibody-formalism to #2-the-default-vehicle,
//! #5-drive-and-steering). Plain data, checked by [`crate::model::Model::from_spec`].

use serde::{Deserialize, Serialize};

use super::tyre::TyreParams;

/// A whole vehicle file.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VehicleSpec {
    /// Descriptive name.
    pub name: String,
    /// Gravitational acceleration magnitude along −z, m/s² (default 9.81).
    #[serde(default = "default_gravity")]
    pub gravity: f64,
    /// Bodies; coordinates are numbered in file order of bodies and their joints.
    #[serde(rename = "body")]
    pub bodies: Vec<BodySpec>,
    /// Spring–dampers between two body points along one body's axis.
    #[serde(default, rename = "spring_damper")]
    pub spring_dampers: Vec<SpringDamperSpec>,
    /// Spring–dampers acting directly on one coordinate.
    #[serde(default, rename = "coordinate_spring")]
    pub coordinate_springs: Vec<CoordinateSpringSpec>,
    /// Tyres, one per wheel.
    #[serde(default, rename = "tyre")]
    pub tyres: Vec<TyreSpec>,
    /// The seat spring with level control.
    #[serde(default)]
    pub seat: Option<SeatSpec>,
    /// Speed controller and differential.
    #[serde(default)]
    pub drive: Option<DriveSpec>,
    /// Prescribed (steering) coordinates.
    #[serde(default)]
    pub steering: Option<SteeringSpec>,
}

fn default_gravity() -> f64 {
    9.81
}

/// One body of the tree.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BodySpec {
    /// Unique name.
    pub name: String,
    /// Parent body name, or "ground".
    pub parent: String,
    /// Constant placement: origin of this body's joint frame in the parent's frame, m.
    #[serde(default)]
    pub origin: [f64; 3],
    /// Constant placement rotation, roll–pitch–yaw (URDF convention), rad.
    #[serde(default)]
    pub rpy: [f64; 3],
    /// Elementary joints in order; empty for a rigid attachment.
    #[serde(default)]
    pub joints: Vec<JointSpec>,
    /// Mass, kg.
    pub mass: f64,
    /// Centre of mass in the body frame, m.
    #[serde(default)]
    pub com: [f64; 3],
    /// Principal-axis moments Ixx, Iyy, Izz about the centre of mass, kg·m².
    pub inertia: [f64; 3],
    /// Products of inertia Ixy, Ixz, Iyz about the centre of mass, kg·m² (default 0).
    #[serde(default)]
    pub products: [f64; 3],
}

/// One elementary joint with the name of its generalized coordinate.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JointSpec {
    /// Tx, Ty, Tz, Rx, Ry or Rz.
    pub kind: String,
    /// Coordinate name, unique in the vehicle.
    pub coordinate: String,
}

/// A linear spring–damper between point A on body A and point B on body B, acting along
/// one axis of body B; unloaded when the points coincide along that axis.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpringDamperSpec {
    /// Element name.
    pub name: String,
    /// Body carrying point A ("ground" for a fixed point).("ground" for a fixed point).
    pub body_a: String,
    /// Point A in body A's frame, m.
    pub point_a: [f64; 3],
    /// Body carrying point B and the direction ("ground": world axes).("ground": world axes).
    pub body_b: String,
    /// Point B in body B's frame, m.
    pub point_b: [f64; 3],
    /// Axis of body B along which the element acts: "x", "y" or "z".
    pub direction: String,
    /// Stiffness, N/m.
    pub stiffness: f64,
    /// Damping, N·s/m.
    pub damping: f64,
}

/// A linear spring–damper on one generalized coordinate (zero force at q = 0).
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CoordinateSpringSpec {
    /// Element name.
    pub name: String,
    /// Coordinate name.
    pub coordinate: String,
    /// Stiffness, N/m or N·m/rad.
    pub stiffness: f64,
    /// Damping, N·s/m or N·m·s/rad.
    pub damping: f64,
}

/// A tyre on a wheel body whose spin axis is the wheel's local y axis.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TyreSpec {
    /// Tyre name.
    pub name: String,
    /// Wheel body.
    pub wheel: String,
    /// Fiala parameters.
    #[serde(flatten)]
    pub params: TyreParams,
}

/// The seat spring–damper on the seat coordinate, with level-control preload.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SeatSpec {
    /// The seat body (its origin's vertical acceleration is the criteria's signal).
    pub body: String,
    /// The seat's slider coordinate.
    pub coordinate: String,
    /// Reference stiffness, N/m.
    pub reference_stiffness: f64,
    /// Reference damping, N·s/m.
    pub reference_damping: f64,
    /// The seat's end stops (optional): `[seat.end_stops]` with `travel` (m), `stiffness`
    /// (N/m) and `progressive_stiffness` (N/m³).
    #[serde(default)]
    pub end_stops: Option<super::elements::EndStops>,
}

/// PID speed control and an open symmetric differential (docs/design.md#5-drive-and-steering).
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DriveSpec {
    /// Coordinate whose rate is the forward speed.
    pub speed_coordinate: String,
    /// Driven wheel spin coordinates (the torque is split equally).
    pub wheel_coordinates: Vec<String>,
    /// Set point, km/h.
    pub speed_kmh: f64,
    /// Proportional gain, N·m·s/m.
    pub kp: f64,
    /// Integral gain, N·m/m.
    pub ki: f64,
    /// Derivative gain, N·m·s²/m.
    #[serde(default)]
    pub kd: f64,
    /// Limit of the total torque, N·m.
    pub torque_limit: f64,
}

/// Prescribed coordinates (stub-axle steering angles), imposed through eq. 12.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SteeringSpec {
    /// The prescribed coordinates; their angle is δ(t) = 0 for the straight manoeuvre.
    pub coordinates: Vec<String>,
}
