//! The validated kinematic tree (DESIGN §1): bodies, their elementary joints expanded into
//! single-coordinate links ordered parents-first, and inertias with rigid attachments folded in.

use nalgebra::{Matrix3, Vector3};

use super::elements::{CoordinateSpring, Drive, Seat, SpringDamper, Tyre};
use super::inertia::BodyInertia;
use super::joint::JointKind;

/// One single-coordinate link: a constant placement, then one elementary joint.
#[derive(Clone, Debug, PartialEq)]
pub struct Link {
    /// Parent link (None: the ground).
    pub parent: Option<usize>,
    /// Placement rotation relative to the parent link's frame.
    pub rotation: Matrix3<f64>,
    /// Placement origin in the parent link's frame, m.
    pub offset: Vector3<f64>,
    /// The elementary joint.
    pub kind: JointKind,
    /// Index of its generalized coordinate in q.
    pub coordinate: usize,
    /// Body this link belongs to.
    pub body: usize,
    /// Inertia carried by this link (the body's, with rigid attachments) in the link frame;
    /// only the last link of a body carries one.
    pub inertia: Option<BodyInertia>,
}

/// Where a body's frame is: a fixed transform from the frame of the link that carries it.
#[derive(Clone, Debug, PartialEq)]
pub struct BodyFrame {
    /// Carrying link (None: fixed to the ground).
    pub link: Option<usize>,
    /// Rotation of the body frame in the link frame.
    pub rotation: Matrix3<f64>,
    /// Origin of the body frame in the link frame, m.
    pub offset: Vector3<f64>,
}

/// One body as described in the file.
#[derive(Clone, Debug, PartialEq)]
pub struct Body {
    /// Name.
    pub name: String,
    /// Parent body (None: the ground).
    pub parent: Option<usize>,
    /// Its own inertia (without attachments) in its own frame.
    pub inertia: BodyInertia,
    /// Elementary joints with their coordinate indices.
    pub joints: Vec<(JointKind, usize)>,
    /// Where its frame is.
    pub frame: BodyFrame,
}

/// The immutable vehicle model: tree, inertias, force elements (Pinocchio's `Model`).
#[derive(Clone, Debug)]
pub struct Model {
    /// Vehicle name.
    pub name: String,
    /// Gravity magnitude, m/s² (acting along −z).
    pub gravity: f64,
    /// Bodies in file order.
    pub bodies: Vec<Body>,
    /// Links ordered parents-first.
    pub links: Vec<Link>,
    /// Coordinate names in q order.
    pub coordinates: Vec<String>,
    /// The link of each coordinate.
    pub coordinate_link: Vec<usize>,
    /// Body-point spring–dampers.
    pub spring_dampers: Vec<SpringDamper>,
    /// Coordinate spring–dampers.
    pub coordinate_springs: Vec<CoordinateSpring>,
    /// Tyres.
    pub tyres: Vec<Tyre>,
    /// The seat.
    pub seat: Option<Seat>,
    /// The drive.
    pub drive: Option<Drive>,
    /// Prescribed coordinates (steering).
    pub prescribed: Vec<usize>,
}

impl Model {
    /// Number of generalized coordinates.
    pub fn dof(&self) -> usize {
        self.coordinates.len()
    }

    /// Index of a body by name.
    pub fn body_index(&self, name: &str) -> Option<usize> {
        self.bodies.iter().position(|b| b.name == name)
    }

    /// Index of a coordinate by name.
    pub fn coordinate_index(&self, name: &str) -> Option<usize> {
        self.coordinates.iter().position(|c| c == name)
    }

    /// Total mass, kg.
    pub fn total_mass(&self) -> f64 {
        self.bodies.iter().map(|b| b.inertia.mass).sum()
    }

    /// A body's own inertia expressed in the world frame at q = 0 (all placements, no motion).
    pub fn body_inertia_at_zero(&self, body: usize) -> BodyInertia {
        let (r, p) = self.body_pose_at_zero(body);
        self.bodies[body].inertia.transformed(&r, &p)
    }

    /// Pose (rotation, origin) of a body frame in the world at q = 0.
    pub fn body_pose_at_zero(&self, body: usize) -> (Matrix3<f64>, Vector3<f64>) {
        let f = &self.bodies[body].frame;
        let (mut r, mut p) = (f.rotation, f.offset);
        let mut link = f.link;
        while let Some(l) = link {
            let lk = &self.links[l];
            p = lk.rotation * p + lk.offset;
            r = lk.rotation * r;
            link = lk.parent;
        }
        (r, p)
    }

    /// Whether `ancestor` lies on the path from `link` to the root (a link is its own ancestor).
    pub fn is_ancestor(&self, ancestor: usize, link: usize) -> bool {
        let mut l = Some(link);
        while let Some(k) = l {
            if k == ancestor {
                return true;
            }
            l = self.links[k].parent;
        }
        false
    }
}
