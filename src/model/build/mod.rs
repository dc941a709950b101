//! Reading and validating a vehicle file into a [`Model`]: names, parents, cycles, masses,
//! inertias, joints, force elements; every error names the file, the body and the field.

use std::collections::HashMap;
use std::path::Path;

use nalgebra::{Matrix3, Vector3};

use super::inertia::BodyInertia;
use super::joint::{rotation_rpy, JointKind};
use super::spec::{BodySpec, VehicleSpec};
use super::tree::{Body, BodyFrame, Link, Model};
use crate::error::ModelError;

mod elements;

/// The default vehicle of docs/design.md#2-the-default-vehicle, embedded so that the binary works
/// anywhere.
pub const DEFAULT_VEHICLE_TOML: &str = include_str!("../../../studies/vehicles/fire-truck.toml");

/// Name under which the embedded default vehicle reports errors.
pub const DEFAULT_VEHICLE_NAME: &str = "studies/vehicles/fire-truck.toml (built in)";

impl Model {
    /// The built-in default vehicle (the rescue fire-fighting truck).
    pub fn default_vehicle() -> Model {
        Self::from_toml_str(DEFAULT_VEHICLE_TOML, DEFAULT_VEHICLE_NAME)
            .expect("the built-in vehicle file is valid (checked by tests)")
    }

    /// Reads and validates a vehicle file.
    pub fn from_file(path: &Path) -> Result<Model, ModelError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| ModelError::Io {
            file: file.clone(),
            source,
        })?;
        Self::from_toml_str(&text, &file)
    }

    /// Parses and validates TOML text; `file` names the source in errors.
    pub fn from_toml_str(text: &str, file: &str) -> Result<Model, ModelError> {
        let spec: VehicleSpec = toml::from_str(text).map_err(|e| ModelError::Parse {
            file: file.to_string(),
            message: e.to_string(),
        })?;
        Self::from_spec(&spec, file)
    }

    /// Validates a parsed specification.
    pub fn from_spec(spec: &VehicleSpec, file: &str) -> Result<Model, ModelError> {
        Builder::new(spec, file).build()
    }
}

struct Builder<'a> {
    spec: &'a VehicleSpec,
    file: &'a str,
    body_index: HashMap<&'a str, usize>,
    coordinate_index: HashMap<&'a str, usize>,
}

impl<'a> Builder<'a> {
    fn new(spec: &'a VehicleSpec, file: &'a str) -> Self {
        Self {
            spec,
            file,
            body_index: HashMap::new(),
            coordinate_index: HashMap::new(),
        }
    }

    fn err(&self, body: &str, field: &str, message: impl Into<String>) -> ModelError {
        ModelError::Invalid {
            file: self.file.to_string(),
            body: body.to_string(),
            field: field.to_string(),
            message: message.into(),
        }
    }

    fn build(mut self) -> Result<Model, ModelError> {
        let spec = self.spec;
        if !(spec.gravity.is_finite() && spec.gravity >= 0.0) {
            return Err(self.err(
                "(vehicle)",
                "gravity",
                format!("{} is not a finite value ≥ 0", spec.gravity),
            ));
        }
        if spec.bodies.is_empty() {
            return Err(self.err("(vehicle)", "body", "the vehicle has no bodies"));
        }
        let mut coordinates = Vec::new();
        let mut joints = Vec::new();
        for (i, b) in spec.bodies.iter().enumerate() {
            self.check_body_numbers(b)?;
            if b.name == "ground" || self.body_index.insert(b.name.as_str(), i).is_some() {
                return Err(self.err(
                    &b.name,
                    "name",
                    format!("duplicate or reserved body name '{}'", b.name),
                ));
            }
            let mut js = Vec::new();
            for (k, j) in b.joints.iter().enumerate() {
                let kind: JointKind = j
                    .kind
                    .parse()
                    .map_err(|m: String| self.err(&b.name, &format!("joints[{k}].kind"), m))?;
                let idx = coordinates.len();
                if self
                    .coordinate_index
                    .insert(j.coordinate.as_str(), idx)
                    .is_some()
                {
                    return Err(self.err(
                        &b.name,
                        &format!("joints[{k}].coordinate"),
                        format!("duplicate coordinate name '{}'", j.coordinate),
                    ));
                }
                coordinates.push(j.coordinate.clone());
                js.push((kind, idx));
            }
            joints.push(js);
        }
        let parents = self.parents()?;
        let order = self.topological_order(&parents)?;
        let (bodies, links, coordinate_link) =
            self.expand(&parents, joints, &order, coordinates.len());
        let mut model = Model {
            name: spec.name.clone(),
            gravity: spec.gravity,
            bodies,
            links,
            coordinates,
            coordinate_link,
            spring_dampers: Vec::new(),
            coordinate_springs: Vec::new(),
            tyres: Vec::new(),
            seat: None,
            drive: None,
            prescribed: Vec::new(),
        };
        self.resolve_elements(&mut model)?;
        Ok(model)
    }

    fn check_body_numbers(&self, b: &BodySpec) -> Result<(), ModelError> {
        let fields: [(&str, &[f64]); 6] = [
            ("origin", &b.origin),
            ("rpy", &b.rpy),
            ("mass", std::slice::from_ref(&b.mass)),
            ("com", &b.com),
            ("inertia", &b.inertia),
            ("products", &b.products),
        ];
        for (field, values) in fields {
            if let Some(v) = values.iter().find(|v| !v.is_finite()) {
                return Err(self.err(&b.name, field, format!("{v} is not a finite number")));
            }
        }
        if b.mass <= 0.0 {
            return Err(self.err(
                &b.name,
                "mass",
                format!("{} kg: a mass must be > 0", b.mass),
            ));
        }
        BodyInertia::check_physical(&inertia_tensor(b)).map_err(|m| {
            self.err(
                &b.name,
                "inertia",
                format!("{:?} with products {:?}: {m}", b.inertia, b.products),
            )
        })
    }

    fn parents(&self) -> Result<Vec<Option<usize>>, ModelError> {
        self.spec
            .bodies
            .iter()
            .map(|b| {
                if b.parent == "ground" {
                    return Ok(None);
                }
                match self.body_index.get(b.parent.as_str()) {
                    Some(&p) => Ok(Some(p)),
                    None => {
                        Err(self.err(&b.name, "parent", format!("no body named '{}'", b.parent)))
                    }
                }
            })
            .collect()
    }

    /// Bodies ordered parents-first (stable: file order among ready bodies); rejects cycles.
    fn topological_order(&self, parents: &[Option<usize>]) -> Result<Vec<usize>, ModelError> {
        let n = parents.len();
        for start in 0..n {
            let (mut b, mut steps) = (start, 0);
            while let Some(p) = parents[b] {
                b = p;
                steps += 1;
                if steps > n {
                    let name = &self.spec.bodies[start].name;
                    return Err(self.err(name, "parent", "the parent chain forms a cycle"));
                }
            }
        }
        let mut depth = vec![0usize; n];
        for (i, d) in depth.iter_mut().enumerate() {
            let mut b = i;
            while let Some(p) = parents[b] {
                *d += 1;
                b = p;
            }
        }
        let mut order: Vec<usize> = (0..n).collect();
        order.sort_by_key(|&i| depth[i]);
        Ok(order)
    }

    fn expand(
        &self,
        parents: &[Option<usize>],
        joints: Vec<Vec<(JointKind, usize)>>,
        order: &[usize],
        dof: usize,
    ) -> (Vec<Body>, Vec<Link>, Vec<usize>) {
        let (frames, mut links, coordinate_link) = self.place(parents, &joints, order, dof);
        let bodies: Vec<Body> = self
            .spec
            .bodies
            .iter()
            .enumerate()
            .map(|(i, b)| Body {
                name: b.name.clone(),
                parent: parents[i],
                inertia: BodyInertia {
                    mass: b.mass,
                    com: Vector3::from(b.com),
                    inertia: inertia_tensor(b),
                },
                joints: joints[i].clone(),
                frame: frames[i].clone().expect("every body placed"),
            })
            .collect();
        fold_inertia(&bodies, &mut links);
        (bodies, links, coordinate_link)
    }

    /// Walks the bodies parents first: one link per joint coordinate, each body's frame
    /// relative to its carrying link (a body without joints rides on its parent's link), and
    /// the link of every coordinate.
    fn place(
        &self,
        parents: &[Option<usize>],
        joints: &[Vec<(JointKind, usize)>],
        order: &[usize],
        dof: usize,
    ) -> (Vec<Option<BodyFrame>>, Vec<Link>, Vec<usize>) {
        let spec = self.spec;
        let mut frames: Vec<Option<BodyFrame>> = vec![None; spec.bodies.len()];
        let mut links: Vec<Link> = Vec::new();
        let mut coordinate_link = vec![0; dof];
        for &i in order {
            let b = &spec.bodies[i];
            let placement_r = rotation_rpy(&Vector3::from(b.rpy));
            let placement_p = Vector3::from(b.origin);
            // Frame of the parent body relative to its carrying link.
            let (plink, pr, pp) = match parents[i] {
                None => (None, Matrix3::identity(), Vector3::zeros()),
                Some(p) => {
                    let f = frames[p].as_ref().expect("parents-first order");
                    (f.link, f.rotation, f.offset)
                }
            };
            let (r0, p0) = (pr * placement_r, pr * placement_p + pp);
            if joints[i].is_empty() {
                frames[i] = Some(BodyFrame {
                    link: plink,
                    rotation: r0,
                    offset: p0,
                });
                continue;
            }
            let mut parent_link = plink;
            for (k, &(kind, coord)) in joints[i].iter().enumerate() {
                let (rotation, offset) = if k == 0 {
                    (r0, p0)
                } else {
                    (Matrix3::identity(), Vector3::zeros())
                };
                coordinate_link[coord] = links.len();
                links.push(Link {
                    parent: parent_link,
                    rotation,
                    offset,
                    kind,
                    coordinate: coord,
                    body: i,
                    inertia: None,
                });
                parent_link = Some(links.len() - 1);
            }
            frames[i] = Some(BodyFrame {
                link: parent_link,
                rotation: Matrix3::identity(),
                offset: Vector3::zeros(),
            });
        }
        (frames, links, coordinate_link)
    }
}

/// Folds every body's inertia (attachments included) into its carrying link.
fn fold_inertia(bodies: &[Body], links: &mut [Link]) {
    for body in bodies {
        if let Some(l) = body.frame.link {
            let inl = body
                .inertia
                .transformed(&body.frame.rotation, &body.frame.offset);
            let acc = links[l].inertia.unwrap_or_else(BodyInertia::zero);
            links[l].inertia = Some(acc.combined(&inl));
        }
    }
}

/// The inertia tensor about the centre of mass from moments and products.
fn inertia_tensor(b: &BodySpec) -> Matrix3<f64> {
    let [ixx, iyy, izz] = b.inertia;
    let [ixy, ixz, iyz] = b.products;
    Matrix3::new(ixx, -ixy, -ixz, -ixy, iyy, -iyz, -ixz, -iyz, izz)
}
