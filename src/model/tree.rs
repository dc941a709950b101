//! The validated kinematic tree (docs/design.md#1-multibody-formalism): bodies, their elementary
//! joints expanded into single-coordinate links ordered parents-first, and inertias with rigid
//! attachments folded in.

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

    /// For each link, whether nothing the simulation computes depends on its own joint
    /// angle except through its rate (an axisymmetric wheel's spin): a revolute link with no
    /// child, whose carried inertia is axisymmetric about the joint axis with the centre of
    /// mass on it (exactly, as read), whose tyres' centres lie on the axis and spin axes
    /// along it, and that carries no spring–damper point and not the seat (rigid attachments
    /// are in its inertia). Its frame may then leave the joint rotation out
    /// ([`crate::simulation::Workspace::with_symmetric_spins`]).
    pub fn spin_symmetric_links(&self) -> Vec<bool> {
        let mut attached = vec![false; self.links.len()];
        for l in self.links.iter().filter_map(|l| l.parent) {
            attached[l] = true;
        }
        for sd in &self.spring_dampers {
            for l in [sd.a.link, sd.b.link].into_iter().flatten() {
                attached[l] = true;
            }
        }
        if let Some(seat) = &self.seat {
            attached[seat.link] = true;
        }
        self.links
            .iter()
            .enumerate()
            .map(|(i, link)| {
                if !link.kind.is_revolute() || attached[i] {
                    return false;
                }
                let k = link.kind.axis_index();
                let (a, b) = ((k + 1) % 3, (k + 2) % 3);
                let on_axis = |p: &Vector3<f64>| p[a] == 0.0 && p[b] == 0.0;
                let along_axis = |e: &Vector3<f64>| e[a] == 0.0 && e[b] == 0.0;
                let inertia_ok = link.inertia.as_ref().is_none_or(|body| {
                    let j = &body.inertia;
                    on_axis(&body.com)
                        && j[(a, a)] == j[(b, b)]
                        && [(a, b), (b, a), (a, k), (k, a), (b, k), (k, b)]
                            .iter()
                            .all(|&(r, c)| j[(r, c)] == 0.0)
                });
                let tyres_ok = self
                    .tyres
                    .iter()
                    .filter(|t| t.link == i)
                    .all(|t| on_axis(&t.centre) && along_axis(&t.spin_axis));
                inertia_ok && tyres_ok
            })
            .collect()
    }
}
