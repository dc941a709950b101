//! Resolving a vehicle description's element sections against its built tree
//! (docs/design.md#2-the-default-vehicle to #5-drive-and-steering): spring-dampers, coordinate
//! springs, tyres, the seat, the drive and the steering, each checked with errors naming the file,
//! the element and the field.

use nalgebra::{Matrix3, Vector3};

use super::super::elements::{
    CoordinateSpring, Drive, EndStops, PointRef, Seat, SpringDamper, Tyre,
};
use super::super::tree::Model;
use super::Builder;
use crate::error::ModelError;

impl Builder<'_> {
    fn body(&self, owner: &str, field: &str, name: &str) -> Result<usize, ModelError> {
        self.body_index
            .get(name)
            .copied()
            .ok_or_else(|| self.err(owner, field, format!("no body named '{name}'")))
    }

    fn coordinate(&self, owner: &str, field: &str, name: &str) -> Result<usize, ModelError> {
        self.coordinate_index
            .get(name)
            .copied()
            .ok_or_else(|| self.err(owner, field, format!("no coordinate named '{name}'")))
    }

    fn finite_nonneg(&self, owner: &str, field: &str, v: f64) -> Result<f64, ModelError> {
        if v.is_finite() && v >= 0.0 {
            Ok(v)
        } else {
            Err(self.err(owner, field, format!("{v} is not a finite value ≥ 0")))
        }
    }

    /// The seat's end stops with every field checked: a travel > 0, stiffnesses ≥ 0.
    fn end_stops(&self, e: EndStops) -> Result<EndStops, ModelError> {
        let field = |name: &str| format!("end_stops.{name}");
        if !(e.travel.is_finite() && e.travel > 0.0) {
            let message = format!("{} is not a finite value > 0", e.travel);
            return Err(self.err("seat", &field("travel"), message));
        }
        Ok(EndStops {
            travel: e.travel,
            stiffness: self.finite_nonneg("seat", &field("stiffness"), e.stiffness)?,
            progressive_stiffness: self.finite_nonneg(
                "seat",
                &field("progressive_stiffness"),
                e.progressive_stiffness,
            )?,
        })
    }

    /// A body index, or None for "ground".
    fn body_or_ground(
        &self,
        owner: &str,
        field: &str,
        name: &str,
    ) -> Result<Option<usize>, ModelError> {
        if name == "ground" {
            return Ok(None);
        }
        self.body(owner, field, name).map(Some)
    }

    fn point(
        &self,
        model: &Model,
        body: Option<usize>,
        p: [f64; 3],
        owner: &str,
        field: &str,
    ) -> Result<PointRef, ModelError> {
        if let Some(v) = p.iter().find(|v| !v.is_finite()) {
            return Err(self.err(owner, field, format!("{v} is not a finite number")));
        }
        let Some(body) = body else {
            return Ok(PointRef {
                link: None,
                point: Vector3::from(p),
            });
        };
        let f = &model.bodies[body].frame;
        Ok(PointRef {
            link: f.link,
            point: f.rotation * Vector3::from(p) + f.offset,
        })
    }

    /// Resolves every element section against the built tree.
    pub(super) fn resolve_elements(&self, model: &mut Model) -> Result<(), ModelError> {
        self.resolve_springs_and_tyres(model)?;
        self.resolve_seat(model)?;
        self.resolve_drive(model)?;
        self.resolve_steering(model)
    }

    /// Spring-dampers, coordinate springs and tyres.
    fn resolve_springs_and_tyres(&self, model: &mut Model) -> Result<(), ModelError> {
        let spec = self.spec;
        for e in &spec.spring_dampers {
            let a = self.body_or_ground(&e.name, "body_a", &e.body_a)?;
            let b = self.body_or_ground(&e.name, "body_b", &e.body_b)?;
            let axis_local = match e.direction.as_str() {
                "x" => Vector3::x(),
                "y" => Vector3::y(),
                "z" => Vector3::z(),
                other => {
                    return Err(self.err(
                        &e.name,
                        "direction",
                        format!("'{other}' is not one of x, y, z"),
                    ))
                }
            };
            let element = SpringDamper {
                name: e.name.clone(),
                a: self.point(model, a, e.point_a, &e.name, "point_a")?,
                b: self.point(model, b, e.point_b, &e.name, "point_b")?,
                axis: b.map_or(Matrix3::identity(), |b| model.bodies[b].frame.rotation)
                    * axis_local,
                stiffness: self.finite_nonneg(&e.name, "stiffness", e.stiffness)?,
                damping: self.finite_nonneg(&e.name, "damping", e.damping)?,
            };
            model.spring_dampers.push(element);
        }
        for e in &spec.coordinate_springs {
            model.coordinate_springs.push(CoordinateSpring {
                name: e.name.clone(),
                coordinate: self.coordinate(&e.name, "coordinate", &e.coordinate)?,
                stiffness: self.finite_nonneg(&e.name, "stiffness", e.stiffness)?,
                damping: self.finite_nonneg(&e.name, "damping", e.damping)?,
            });
        }
        for t in &spec.tyres {
            model.tyres.push(self.tyre(model, t)?);
        }
        Ok(())
    }

    /// The seat: its body must carry the seat coordinate.
    fn resolve_seat(&self, model: &mut Model) -> Result<(), ModelError> {
        let spec = self.spec;
        if let Some(s) = &spec.seat {
            let body = self.body("seat", "body", &s.body)?;
            let link = model.bodies[body]
                .frame
                .link
                .ok_or_else(|| self.err("seat", "body", "the seat body has no coordinate"))?;
            let coordinate = self.coordinate("seat", "coordinate", &s.coordinate)?;
            if !model.bodies[body]
                .joints
                .iter()
                .any(|&(_, c)| c == coordinate)
            {
                let message = format!(
                    "'{}' is not a coordinate of the seat body '{}'",
                    s.coordinate, s.body
                );
                return Err(self.err("seat", "coordinate", message));
            }
            model.seat = Some(Seat {
                body,
                link,
                coordinate,
                reference_stiffness: self.finite_nonneg(
                    "seat",
                    "reference_stiffness",
                    s.reference_stiffness,
                )?,
                reference_damping: self.finite_nonneg(
                    "seat",
                    "reference_damping",
                    s.reference_damping,
                )?,
                end_stops: s.end_stops.map(|e| self.end_stops(e)).transpose()?,
            });
        }
        Ok(())
    }

    /// The drive: driven wheel coordinates must be rotations.
    fn resolve_drive(&self, model: &mut Model) -> Result<(), ModelError> {
        let spec = self.spec;
        if let Some(d) = &spec.drive {
            let wheels = d
                .wheel_coordinates
                .iter()
                .enumerate()
                .map(|(k, w)| {
                    let field = format!("wheel_coordinates[{k}]");
                    let c = self.coordinate("drive", &field, w)?;
                    let kind = model.links[model.coordinate_link[c]].kind;
                    if !kind.is_revolute() {
                        return Err(self.err(
                            "drive",
                            &field,
                            format!("'{w}' is a {kind} joint, not a wheel rotation"),
                        ));
                    }
                    Ok(c)
                })
                .collect::<Result<Vec<_>, _>>()?;
            if wheels.is_empty() {
                return Err(self.err(
                    "drive",
                    "wheel_coordinates",
                    "at least one driven wheel is needed",
                ));
            }
            model.drive = Some(Drive {
                speed_coordinate: self.coordinate(
                    "drive",
                    "speed_coordinate",
                    &d.speed_coordinate,
                )?,
                wheel_coordinates: wheels,
                speed: self.finite_nonneg("drive", "speed_kmh", d.speed_kmh)? / 3.6,
                kp: self.finite_nonneg("drive", "kp", d.kp)?,
                ki: self.finite_nonneg("drive", "ki", d.ki)?,
                kd: self.finite_nonneg("drive", "kd", d.kd)?,
                torque_limit: self.finite_nonneg("drive", "torque_limit", d.torque_limit)?,
            });
        }
        Ok(())
    }

    /// The steering: prescribed coordinates, each once.
    fn resolve_steering(&self, model: &mut Model) -> Result<(), ModelError> {
        let spec = self.spec;
        if let Some(s) = &spec.steering {
            for (k, c) in s.coordinates.iter().enumerate() {
                let field = format!("coordinates[{k}]");
                let idx = self.coordinate("steering", &field, c)?;
                if model.prescribed.contains(&idx) {
                    return Err(self.err(
                        "steering",
                        &field,
                        format!("coordinate '{c}' is listed twice"),
                    ));
                }
                model.prescribed.push(idx);
            }
        }
        Ok(())
    }

    fn tyre(&self, model: &Model, t: &super::super::spec::TyreSpec) -> Result<Tyre, ModelError> {
        let wheel = self.body(&t.name, "wheel", &t.wheel)?;
        let f = &model.bodies[wheel].frame;
        let link = f
            .link
            .ok_or_else(|| self.err(&t.name, "wheel", "the wheel body has no coordinate"))?;
        let p = &t.params;
        let fields = [
            ("r0", p.r0),
            ("width", p.width),
            ("kz", p.kz),
            ("cz", p.cz),
            ("cslip", p.cslip),
            ("calpha", p.calpha),
            ("u_max", p.u_max),
            ("u_min", p.u_min),
            ("rolling_resistance", p.rolling_resistance),
        ];
        for (field, v) in fields {
            self.finite_nonneg(&t.name, field, v)?;
        }
        for (field, v) in [
            ("r0", p.r0),
            ("kz", p.kz),
            ("cslip", p.cslip),
            ("calpha", p.calpha),
            ("u_max", p.u_max),
        ] {
            if v <= 0.0 {
                return Err(self.err(&t.name, field, format!("{v} must be > 0")));
            }
        }
        if p.u_min > p.u_max {
            return Err(self.err(
                &t.name,
                "u_min",
                format!("{} exceeds u_max = {}", p.u_min, p.u_max),
            ));
        }
        Ok(Tyre {
            name: t.name.clone(),
            wheel_body: wheel,
            link,
            centre: f.offset,
            spin_axis: f.rotation * Vector3::y(),
            params: p.clone(),
        })
    }
}
