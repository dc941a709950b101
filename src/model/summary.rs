//! A summary of a vehicle model at q = 0 (docs/design.md#2-the-default-vehicle checks): bodies,
//! coordinates, total mass and centre of mass, and the sprung mass with its centre of mass relative
//! to the front axle line and the wheel-centre height.
//!
//! Sprung and unsprung bodies are told apart from the tree and the tyres alone:
//! - the *vehicle root* of a tyre is the topmost ancestor of its wheel (the body whose
//!   parent is the ground), e.g. the frame;
//! - the *unsprung subtree* of a tyre is the whole subtree of the wheel's ancestor that is a
//!   child of the vehicle root (the axle, with its stub axles, wheels and anything else
//!   hanging from it); a wheel that is itself the vehicle root is unsprung alone;
//! - every body in no unsprung subtree is sprung (the root, its rigid attachments, the
//!   cabin, the seat …). Without tyres there is no sprung/unsprung split.
//!
//! The front axle line is the largest world x of the wheel centres (the wheel bodies'
//! origins) and the wheel-centre height is their mean world z, both at q = 0.

use nalgebra::Vector3;
use serde::Serialize;

use super::inertia::BodyInertia;
use super::joint::JointKind;
use super::tree::Model;

/// One body of the summary.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BodySummary {
    /// Body name.
    pub name: String,
    /// Parent body name, or "ground".
    pub parent: String,
    /// Mass, kg.
    pub mass: f64,
    /// Whether the body has no coordinate of its own (rigidly attached to its parent).
    pub rigid_attachment: bool,
    /// Whether the body is sprung (see the module documentation); true for every body of a
    /// vehicle without tyres.
    pub sprung: bool,
    /// Its centre of mass in the world at q = 0, m.
    pub com: [f64; 3],
}

/// One generalized coordinate of the summary.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CoordinateSummary {
    /// Coordinate name.
    pub name: String,
    /// Its elementary joint.
    pub kind: JointKind,
    /// The body that it moves.
    pub body: String,
}

/// Sprung mass and where its centre of mass lies (docs/design.md#2-the-default-vehicle: 9355 kg,
/// 2.109 m behind the front axle, 1.065 m above the wheel centres for the default vehicle).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SprungSummary {
    /// Sprung mass, kg.
    pub mass: f64,
    /// Sprung centre of mass in the world at q = 0, m.
    pub com: [f64; 3],
    /// World x of the front axle line (the foremost wheel centre), m.
    pub front_axle_x: f64,
    /// Mean world z of the wheel centres, m.
    pub wheel_centre_height: f64,
    /// Distance of the sprung centre of mass behind the front axle line, m.
    pub behind_front_axle: f64,
    /// Height of the sprung centre of mass above the wheel centres, m.
    pub above_wheel_centres: f64,
    /// The unsprung bodies, in file order.
    pub unsprung_bodies: Vec<String>,
}

/// Everything `study model --summary` reports.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ModelSummary {
    /// Vehicle name.
    pub name: String,
    /// Bodies in file order.
    pub bodies: Vec<BodySummary>,
    /// Coordinates in q order.
    pub coordinates: Vec<CoordinateSummary>,
    /// Total mass, kg.
    pub total_mass: f64,
    /// Total centre of mass in the world at q = 0, m.
    pub total_com: [f64; 3],
    /// The sprung mass; None when the vehicle has no tyres.
    pub sprung: Option<SprungSummary>,
}

impl ModelSummary {
    /// Summarises a model at q = 0.
    pub fn of(model: &Model) -> Self {
        let sprung_flags = sprung_flags(model);
        let world: Vec<BodyInertia> = (0..model.bodies.len())
            .map(|i| model.body_inertia_at_zero(i))
            .collect();
        let bodies = model
            .bodies
            .iter()
            .enumerate()
            .map(|(i, b)| BodySummary {
                name: b.name.clone(),
                parent: b
                    .parent
                    .map_or_else(|| "ground".to_string(), |p| model.bodies[p].name.clone()),
                mass: b.inertia.mass,
                rigid_attachment: b.joints.is_empty(),
                sprung: sprung_flags.as_ref().is_none_or(|f| f[i]),
                com: world[i].com.into(),
            })
            .collect();
        let coordinates = model
            .coordinate_link
            .iter()
            .zip(&model.coordinates)
            .map(|(&l, name)| CoordinateSummary {
                name: name.clone(),
                kind: model.links[l].kind,
                body: model.bodies[model.links[l].body].name.clone(),
            })
            .collect();
        let total = combine(world.iter());
        let sprung = sprung_flags.map(|flags| sprung_summary(model, &world, &flags));
        Self {
            name: model.name.clone(),
            bodies,
            coordinates,
            total_mass: total.mass,
            total_com: total.com.into(),
            sprung,
        }
    }
}

/// The combined inertia of several bodies expressed in one frame.
fn combine<'a>(parts: impl Iterator<Item = &'a BodyInertia>) -> BodyInertia {
    parts.fold(BodyInertia::zero(), |acc, b| acc.combined(b))
}

/// Per body, whether it is sprung; None without tyres.
fn sprung_flags(model: &Model) -> Option<Vec<bool>> {
    if model.tyres.is_empty() {
        return None;
    }
    let mut sprung = vec![true; model.bodies.len()];
    for tyre in &model.tyres {
        let top = unsprung_subtree_root(model, tyre.wheel_body);
        for (i, flag) in sprung.iter_mut().enumerate() {
            if i == top || is_descendant(model, i, top) {
                *flag = false;
            }
        }
    }
    Some(sprung)
}

/// The wheel's ancestor that is a child of the vehicle root (the wheel itself when it is
/// the root or the root's child).
fn unsprung_subtree_root(model: &Model, wheel: usize) -> usize {
    let mut b = wheel;
    while let Some(p) = model.bodies[b].parent {
        if model.bodies[p].parent.is_none() {
            return b;
        }
        b = p;
    }
    b
}

/// Whether `ancestor` is a proper ancestor of `body`.
fn is_descendant(model: &Model, body: usize, ancestor: usize) -> bool {
    let mut b = model.bodies[body].parent;
    while let Some(p) = b {
        if p == ancestor {
            return true;
        }
        b = model.bodies[p].parent;
    }
    false
}

fn sprung_summary(model: &Model, world: &[BodyInertia], sprung: &[bool]) -> SprungSummary {
    let total = combine(world.iter().zip(sprung).filter(|(_, &s)| s).map(|(b, _)| b));
    let centres: Vec<Vector3<f64>> = model
        .tyres
        .iter()
        .map(|t| model.body_pose_at_zero(t.wheel_body).1)
        .collect();
    let front_axle_x = centres
        .iter()
        .map(|c| c.x)
        .fold(f64::NEG_INFINITY, f64::max);
    let wheel_centre_height = centres.iter().map(|c| c.z).sum::<f64>() / centres.len() as f64;
    SprungSummary {
        mass: total.mass,
        com: total.com.into(),
        front_axle_x,
        wheel_centre_height,
        behind_front_axle: front_axle_x - total.com.x,
        above_wheel_centres: total.com.z - wheel_centre_height,
        unsprung_bodies: model
            .bodies
            .iter()
            .zip(sprung)
            .filter(|(_, &s)| !s)
            .map(|(b, _)| b.name.clone())
            .collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A frame with a rigid lump, an axle carrying a wheel and a brake on the axle, and a
    /// cab: only axle, wheel and brake are unsprung.
    const SMALL: &str = r#"
name = "small"
[[body]]
name = "frame"
parent = "ground"
joints = [{ kind = "Tz", coordinate = "z" }]
mass = 100.0
com = [-1.0, 0.0, 0.5]
inertia = [1.0, 1.0, 1.0]
[[body]]
name = "lump"
parent = "frame"
mass = 50.0
com = [-2.0, 0.0, 1.0]
inertia = [1.0, 1.0, 1.0]
[[body]]
name = "axle"
parent = "frame"
origin = [0.5, 0.0, 0.1]
joints = [{ kind = "Tz", coordinate = "za" }]
mass = 20.0
inertia = [1.0, 1.0, 1.0]
[[body]]
name = "wheel"
parent = "axle"
joints = [{ kind = "Ry", coordinate = "spin" }]
mass = 10.0
inertia = [1.0, 1.0, 1.0]
[[body]]
name = "brake"
parent = "axle"
mass = 5.0
inertia = [1.0, 1.0, 1.0]
[[tyre]]
name = "t"
wheel = "wheel"
r0 = 0.5
width = 0.3
kz = 1.0e5
cz = 1.0e3
cslip = 1.0e5
calpha = 1.0e5
u_max = 0.9
u_min = 0.6
rolling_resistance = 0.01
"#;

    #[test]
    fn axle_subtree_is_unsprung_and_the_rest_sprung() {
        let model = Model::from_toml_str(SMALL, "small").unwrap();
        let s = ModelSummary::of(&model);
        let sp = s.sprung.unwrap();
        assert_eq!(sp.unsprung_bodies, ["axle", "wheel", "brake"]);
        assert_eq!(sp.mass, 150.0);
        // Sprung CoM: (100·(−1) + 50·(−2)) / 150 = −4/3; wheel centre at x = 0.5, z = 0.1.
        assert!((sp.com[0] + 4.0 / 3.0).abs() < 1e-12);
        assert!((sp.behind_front_axle - (0.5 + 4.0 / 3.0)).abs() < 1e-12);
        assert!((sp.above_wheel_centres - (2.0 / 3.0 - 0.1)).abs() < 1e-12);
        assert_eq!(s.total_mass, 185.0);
        assert!(s.bodies[1].rigid_attachment && !s.bodies[2].rigid_attachment);
        assert_eq!(s.coordinates[2].body, "wheel");
        assert_eq!(s.coordinates[2].kind, JointKind::Ry);
    }

    #[test]
    fn no_tyres_means_no_sprung_split() {
        let text = SMALL.split("[[tyre]]").next().unwrap();
        let model = Model::from_toml_str(text, "small").unwrap();
        let s = ModelSummary::of(&model);
        assert!(s.sprung.is_none());
        assert!(s.bodies.iter().all(|b| b.sprung));
    }
}
