//! Vehicle-file validation, the default vehicle against docs/design.md#2-the-default-vehicle, and
//! the URDF export rebuilt by an independent reader (docs/design.md#1-multibody-formalism to
//! #2-the-default-vehicle).

mod common;

use std::collections::HashMap;

use common::GENERAL_TREE;

use nalgebra::{Matrix3, Rotation3, Vector3};
use seatopt::model::summary::ModelSummary;
use seatopt::model::urdf::to_urdf;
use seatopt::model::{BodyInertia, JointKind, Model};

const FILE: &str = "bad-vehicle.toml";

/// A small valid tree; each validation test breaks one field of it.
const BASE: &str = r#"
name = "base"
[[body]]
name = "chassis"
parent = "ground"
joints = [{ kind = "Tz", coordinate = "z" }]
mass = 100.0
com = [0.5, 0.0, 0.2]
inertia = [1.0, 2.0, 2.5]
[[body]]
name = "arm"
parent = "chassis"
joints = [{ kind = "Ry", coordinate = "pitch" }]
mass = 10.0
inertia = [1.0, 1.0, 1.0]
"#;

/// BASE with `from` replaced by `to` (which must occur), read as FILE; returns the error text.
fn error_for(from: &str, to: &str) -> String {
    assert!(BASE.contains(from), "test bug: '{from}' is not in BASE");
    let text = BASE.replacen(from, to, 1);
    match Model::from_toml_str(&text, FILE) {
        Ok(_) => panic!("accepted a vehicle with '{from}' → '{to}'"),
        Err(e) => e.to_string(),
    }
}

/// The error names the file, the body and the field (and, if given, says what is wrong).
fn assert_names(message: &str, body: &str, field: &str, what: &str) {
    for part in [FILE, &format!("'{body}'"), &format!("'{field}'"), what] {
        assert!(message.contains(part), "'{part}' missing from: {message}");
    }
}

#[test]
fn base_tree_is_valid() {
    assert_eq!(Model::from_toml_str(BASE, FILE).unwrap().dof(), 2);
}

#[test]
fn missing_parent_is_named() {
    let m = error_for("parent = \"chassis\"", "parent = \"chasis\"");
    assert_names(&m, "arm", "parent", "chasis");
}

#[test]
fn a_cycle_is_rejected() {
    let m = error_for("parent = \"ground\"", "parent = \"arm\"");
    assert_names(&m, "chassis", "parent", "cycle");
}

#[test]
fn zero_and_negative_masses_are_rejected() {
    assert_names(
        &error_for("mass = 10.0", "mass = 0.0"),
        "arm",
        "mass",
        "> 0",
    );
    assert_names(
        &error_for("mass = 10.0", "mass = -3.0"),
        "arm",
        "mass",
        "-3",
    );
}

#[test]
fn inertia_that_is_not_positive_definite_is_rejected() {
    let m = error_for("inertia = [1.0, 1.0, 1.0]", "inertia = [1.0, -1.0, 1.0]");
    assert_names(&m, "arm", "inertia", "positive definite");
    // Moments fine, products too large: principal moments 1 ± 2 < 0.
    let m = error_for(
        "inertia = [1.0, 1.0, 1.0]",
        "inertia = [1.0, 1.0, 1.0]\nproducts = [2.0, 0.0, 0.0]",
    );
    assert_names(&m, "arm", "inertia", "positive definite");
}

#[test]
fn inertia_breaking_the_triangle_inequality_is_rejected() {
    let m = error_for("inertia = [1.0, 2.0, 2.5]", "inertia = [1.0, 1.0, 3.0]");
    assert_names(&m, "chassis", "inertia", "triangle");
}

#[test]
fn duplicate_coordinate_name_is_rejected() {
    let m = error_for("coordinate = \"pitch\"", "coordinate = \"z\"");
    assert_names(&m, "arm", "joints[0].coordinate", "duplicate");
}

#[test]
fn duplicate_body_name_is_rejected() {
    let m = error_for("name = \"arm\"", "name = \"chassis\"");
    assert_names(&m, "chassis", "name", "duplicate");
}

#[test]
fn non_finite_numbers_are_rejected() {
    assert_names(
        &error_for("mass = 10.0", "mass = nan"),
        "arm",
        "mass",
        "NaN",
    );
    let m = error_for("com = [0.5, 0.0, 0.2]", "com = [inf, 0.0, 0.2]");
    assert_names(&m, "chassis", "com", "inf");
    let m = error_for("inertia = [1.0, 1.0, 1.0]", "inertia = [1.0, -inf, 1.0]");
    assert_names(&m, "arm", "inertia", "inf");
}

#[test]
fn unknown_joint_kind_is_rejected() {
    let m = error_for("kind = \"Ry\"", "kind = \"Rq\"");
    assert_names(&m, "arm", "joints[0].kind", "'Rq'");
}

#[test]
fn errors_from_a_file_name_its_path() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join(FILE);
    std::fs::write(&path, BASE.replacen("mass = 10.0", "mass = -1.0", 1)).unwrap();
    let m = Model::from_file(&path).unwrap_err().to_string();
    assert!(m.contains(&path.display().to_string()), "{m}");
    assert_names(&m, "arm", "mass", "-1");
}

const PAPER_ORDER: [&str; 20] = [
    "x1", "y1", "z1", "psi1", "theta1", "phi1", "y4", "z4", "theta4", "psi6", "psi7", "theta8",
    "theta9", "y5", "z5", "theta5", "theta10", "theta11", "theta2", "z3",
];

#[test]
fn default_vehicle_has_the_papers_coordinates_and_bodies() {
    let model = Model::default_vehicle();
    assert_eq!(model.coordinates, PAPER_ORDER);
    assert_eq!(model.bodies.len(), 13);
    let rigid: Vec<&str> = model
        .bodies
        .iter()
        .filter(|b| b.joints.is_empty())
        .map(|b| b.name.as_str())
        .collect();
    assert_eq!(rigid, ["fire_body", "engine"]);
    assert!((model.total_mass() - 11845.0).abs() < 1e-9);
}

#[test]
fn frame_link_carries_the_rigid_attachments() {
    let model = Model::default_vehicle();
    let frame = model.body_index("frame").unwrap();
    let link = model.bodies[frame].frame.link.unwrap();
    assert_eq!(
        link, model.coordinate_link[5],
        "the frame's last link is phi1's"
    );
    let b = model.links[link].inertia.unwrap();
    // rails 1500 at (−2.2, 0, 0.45), fire body 5600 at (−2.9, 0, 1.25), engine 1100 at
    // (−0.3, 0, 0.55): m = 8200, x = −19870 / 8200, z = 8280 / 8200.
    assert!((b.mass - 8200.0).abs() < 1e-9);
    let com = Vector3::new(-19870.0 / 8200.0, 0.0, 8280.0 / 8200.0);
    assert!((b.com - com).norm() < 1e-12, "{}", b.com);
    // Steiner by hand about the combined CoM.
    let parts = [
        (1500.0, -2.2, 0.45, [600.0, 6000.0, 6400.0]),
        (5600.0, -2.9, 1.25, [5200.0, 14000.0, 13500.0]),
        (1100.0, -0.3, 0.55, [150.0, 400.0, 400.0]),
    ];
    let mut expected = [0.0; 3];
    for (m, x, z, i) in parts {
        let (dx, dz) = (x - com.x, z - com.z);
        expected[0] += i[0] + m * dz * dz;
        expected[1] += i[1] + m * (dx * dx + dz * dz);
        expected[2] += i[2] + m * dx * dx;
    }
    for (k, e) in expected.iter().enumerate() {
        assert!((b.inertia[(k, k)] - e).abs() < 1e-9 * e, "I[{k}{k}]");
    }
}

fn assert_close(name: &str, value: f64, expected: f64) {
    let rel = ((value - expected) / expected).abs();
    assert!(
        rel < 1e-3,
        "{name}: {value} vs {expected} (docs/design.md#2-the-default-vehicle)"
    );
}

#[test]
fn default_vehicle_summary_matches_design_section_2() {
    let s = ModelSummary::of(&Model::default_vehicle());
    assert_close("total mass", s.total_mass, 11845.0);
    let sp = s.sprung.expect("the default vehicle has tyres");
    assert_close("sprung mass", sp.mass, 9355.0);
    assert_close("CoM behind the front axle", sp.behind_front_axle, 2.109);
    assert_close("CoM above the wheel centres", sp.above_wheel_centres, 1.065);
    assert_eq!(
        sp.unsprung_bodies,
        [
            "front_axle",
            "stub_axle_left",
            "stub_axle_right",
            "wheel_front_left",
            "wheel_front_right",
            "rear_axle",
            "wheel_rear_left",
            "wheel_rear_right"
        ]
    );
    assert_eq!(s.coordinates.len(), 20);
    assert_eq!(s.coordinates[19].body, "seat");
    assert_eq!(s.coordinates[19].kind, JointKind::Tz);
}

// ---------------------------------------------------------------------------------------
// URDF: a minimal XML reader, independent of the exporter, and a rebuild of the tree.

/// One XML element.
#[derive(Debug, Default)]
struct Element {
    name: String,
    attrs: HashMap<String, String>,
    children: Vec<Element>,
}

impl Element {
    fn attr(&self, key: &str) -> &str {
        self.attrs
            .get(key)
            .unwrap_or_else(|| panic!("<{}> has no {key}", self.name))
    }
    fn child(&self, name: &str) -> Option<&Element> {
        self.children.iter().find(|c| c.name == name)
    }
    fn all<'a>(&'a self, name: &'a str) -> impl Iterator<Item = &'a Element> + 'a {
        self.children.iter().filter(move |c| c.name == name)
    }
}

fn unescape(s: &str) -> String {
    s.replace("&lt;", "<")
        .replace("&gt;", ">")
        .replace("&quot;", "\"")
        .replace("&apos;", "'")
        .replace("&amp;", "&")
}

fn parse_tag(tag: &str) -> Element {
    let (name, mut rest) = tag.split_once(char::is_whitespace).unwrap_or((tag, ""));
    let mut attrs = HashMap::new();
    while let Some((key, after)) = rest.split_once("=\"") {
        let (value, tail) = after.split_once('"').expect("closing quote");
        attrs.insert(key.trim().to_string(), unescape(value));
        rest = tail;
    }
    Element {
        name: name.to_string(),
        attrs,
        children: Vec::new(),
    }
}

/// Parses elements and attributes (no text content, no CDATA): enough for URDF.
fn parse_xml(text: &str) -> Element {
    let mut stack = vec![Element::default()];
    let mut rest = text;
    while let Some(start) = rest.find('<') {
        rest = &rest[start..];
        if let Some(r) = rest.strip_prefix("<!--") {
            rest = &r[r.find("-->").expect("comment end") + 3..];
            continue;
        }
        let end = rest.find('>').expect("tag end");
        let tag = &rest[1..end];
        rest = &rest[end + 1..];
        if tag.starts_with('?') {
            continue;
        }
        if let Some(name) = tag.strip_prefix('/') {
            let done = stack.pop().unwrap();
            assert_eq!(done.name, name.trim(), "mismatched closing tag");
            stack.last_mut().unwrap().children.push(done);
        } else if let Some(body) = tag.strip_suffix('/') {
            let e = parse_tag(body.trim());
            stack.last_mut().unwrap().children.push(e);
        } else {
            stack.push(parse_tag(tag.trim()));
        }
    }
    assert_eq!(stack.len(), 1, "unclosed element");
    stack.pop().unwrap().children.pop().expect("a root element")
}

fn numbers(s: &str) -> Vector3<f64> {
    let v: Vec<f64> = s.split_whitespace().map(|t| t.parse().unwrap()).collect();
    assert_eq!(v.len(), 3, "'{s}'");
    Vector3::new(v[0], v[1], v[2])
}

/// (rotation, position) of an `<origin xyz rpy>`; URDF's rpy: R = Rz(y) Ry(p) Rx(r).
fn origin(e: Option<&Element>) -> (Matrix3<f64>, Vector3<f64>) {
    let Some(e) = e else {
        return (Matrix3::identity(), Vector3::zeros());
    };
    let rpy = e.attrs.get("rpy").map_or(Vector3::zeros(), |s| numbers(s));
    let xyz = e.attrs.get("xyz").map_or(Vector3::zeros(), |s| numbers(s));
    let r = Rotation3::from_euler_angles(rpy.x, rpy.y, rpy.z);
    (*r.matrix(), xyz)
}

/// World poses of every URDF link at zero joint positions, from the joints alone.
fn link_poses(robot: &Element) -> HashMap<String, (Matrix3<f64>, Vector3<f64>)> {
    let mut poses = HashMap::from([(
        "ground".to_string(),
        (Matrix3::identity(), Vector3::zeros()),
    )]);
    let joints: Vec<&Element> = robot.all("joint").collect();
    while poses.len() < joints.len() + 1 {
        let before = poses.len();
        for j in &joints {
            let parent = j.child("parent").unwrap().attr("link");
            let child = j.child("child").unwrap().attr("link");
            if let (Some(&(rp, pp)), false) = (poses.get(parent), poses.contains_key(child)) {
                let (r, p) = origin(j.child("origin"));
                poses.insert(child.to_string(), (rp * r, pp + rp * p));
            }
        }
        assert!(
            poses.len() > before,
            "joints do not form a tree from 'ground'"
        );
    }
    poses
}

/// Total mass, composite CoM and inertia about it (world, zero joint positions) from the URDF.
fn urdf_composite(robot: &Element) -> (f64, Vector3<f64>, Matrix3<f64>) {
    let poses = link_poses(robot);
    let mut parts = Vec::new();
    for link in robot.all("link") {
        let Some(inertial) = link.child("inertial") else {
            continue;
        };
        let (rl, pl) = poses[link.attr("name")];
        let (ri, pi) = origin(inertial.child("origin"));
        let m: f64 = inertial
            .child("mass")
            .unwrap()
            .attr("value")
            .parse()
            .unwrap();
        let t = inertial.child("inertia").unwrap();
        let g = |k: &str| -> f64 { t.attr(k).parse().unwrap() };
        let i_local = Matrix3::new(
            g("ixx"),
            g("ixy"),
            g("ixz"),
            g("ixy"),
            g("iyy"),
            g("iyz"),
            g("ixz"),
            g("iyz"),
            g("izz"),
        );
        let r = rl * ri;
        parts.push((m, pl + rl * pi, r * i_local * r.transpose()));
    }
    let mass: f64 = parts.iter().map(|p| p.0).sum();
    let com = parts.iter().map(|p| p.1 * p.0).sum::<Vector3<f64>>() / mass;
    let inertia = parts
        .iter()
        .map(|(m, c, i)| {
            let d = c - com;
            i + (Matrix3::identity() * d.dot(&d) - d * d.transpose()) * *m
        })
        .sum();
    (mass, com, inertia)
}

/// Rebuilds `model`'s tree from its URDF and checks joints, chain and mass properties.
fn assert_urdf_rebuilds(model: &Model) {
    let robot = parse_xml(&to_urdf(model));
    assert_eq!(robot.name, "robot");
    let joints: Vec<&Element> = robot.all("joint").collect();
    let names: Vec<&str> = joints.iter().map(|j| j.attr("name")).collect();
    assert_eq!(
        names, model.coordinates,
        "one joint per coordinate, in q order"
    );
    let child_of: HashMap<&str, &str> = joints
        .iter()
        .map(|j| (j.attr("name"), j.child("child").unwrap().attr("link")))
        .collect();
    for (c, j) in joints.iter().enumerate() {
        let link = &model.links[model.coordinate_link[c]];
        let expected_type = if link.kind.is_revolute() {
            "continuous"
        } else {
            "prismatic"
        };
        assert_eq!(j.attr("type"), expected_type, "{}", names[c]);
        let axis = numbers(j.child("axis").unwrap().attr("xyz"));
        assert_eq!(axis, link.kind.axis(), "{}", names[c]);
        let parent = link.parent.map_or("ground", |p| {
            child_of[model.coordinates[model.links[p].coordinate].as_str()]
        });
        assert_eq!(j.child("parent").unwrap().attr("link"), parent);
    }
    for body in model.bodies.iter().filter(|b| !b.joints.is_empty()) {
        let last = &model.coordinates[body.joints.last().unwrap().1];
        assert_eq!(
            child_of[last.as_str()],
            body.name,
            "last link of {}",
            body.name
        );
    }
    let links: Vec<&str> = robot.all("link").map(|l| l.attr("name")).collect();
    assert_eq!(links.len(), model.dof() + 1, "ground + one link per joint");
    let (mass, com, inertia) = urdf_composite(&robot);
    let reference = (0..model.bodies.len())
        .map(|i| model.body_inertia_at_zero(i))
        .fold(BodyInertia::zero(), |a, b| a.combined(&b));
    assert!((mass - model.total_mass()).abs() < 1e-9 * mass);
    assert!(
        (com - reference.com).norm() < 1e-12 * (1.0 + com.norm()),
        "{com}"
    );
    let scale = reference.inertia.norm();
    assert!(
        (inertia - reference.inertia).norm() < 1e-10 * scale,
        "{inertia}"
    );
}

#[test]
fn urdf_of_the_default_vehicle_rebuilds_its_tree() {
    let model = Model::default_vehicle();
    assert_eq!(model.dof(), 20);
    assert_urdf_rebuilds(&model);
}

#[test]
fn urdf_of_a_general_tree_rebuilds_its_tree() {
    let model = Model::from_toml_str(GENERAL_TREE, "general").unwrap();
    assert_urdf_rebuilds(&model);
    let robot = parse_xml(&to_urdf(&model));
    assert_eq!(robot.attr("name"), "general <&> tree");
    let ground = robot.all("link").find(|l| l.attr("name") == "ground");
    assert!(
        ground.unwrap().child("inertial").is_some(),
        "post sits on ground"
    );
}

/// Element sections that name coordinates of the wrong kind or twice are refused.
#[test]
fn seat_drive_and_steering_coordinates_are_checked() {
    let base = seatopt::model::DEFAULT_VEHICLE_TOML;
    let cases = [
        (
            "body = \"seat\"\ncoordinate = \"z3\"",
            "body = \"seat\"\ncoordinate = \"z1\"",
            "seat",
            "coordinate",
            "not a coordinate of the seat body",
        ),
        (
            "wheel_coordinates = [\"theta10\", \"theta11\"]",
            "wheel_coordinates = [\"theta10\", \"z5\"]",
            "drive",
            "wheel_coordinates[1]",
            "not a wheel rotation",
        ),
        (
            "coordinates = [\"psi6\", \"psi7\"]",
            "coordinates = [\"psi6\", \"psi6\"]",
            "steering",
            "coordinates[1]",
            "listed twice",
        ),
    ];
    for (from, to, section, field, why) in cases {
        assert!(base.contains(from), "{from}");
        let text = base.replace(from, to);
        let err = Model::from_toml_str(&text, "bad.toml")
            .unwrap_err()
            .to_string();
        for part in ["bad.toml", section, field, why] {
            assert!(err.contains(part), "'{part}' missing from: {err}");
        }
    }
}
