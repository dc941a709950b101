//! `study model`: inspect a vehicle description (docs/design.md#1-multibody-formalism to
//! #2-the-default-vehicle) — its summary (bodies, coordinates, masses, centres of mass), its URDF,
//! and the mass matrix A and bias of A q̈ + bias = Q at a state by either formulation (the paper's
//! trace one or the recursive one).

use crate::study::error::{Result, StudyError};
use nalgebra::{DMatrix, DVector};
use serde::Serialize;

use crate::model::summary::ModelSummary;
use crate::model::{urdf, Model};
use crate::simulation::{recursive, trace, Workspace};
use crate::study::inputs::parse_named_vector;

/// The two evaluations of the equations of motion (docs/design.md#1-multibody-formalism).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Formulation {
    /// The paper's trace formulation with homogeneous transformations (the reference).
    Trace,
    /// Composite-rigid-body + recursive Newton–Euler (the fast path).
    Recursive,
}

/// The summary as JSON (`json`) or as text.
pub fn summary(model: &Model, json: bool) -> Result<String> {
    let summary = ModelSummary::of(model);
    Ok(if json {
        serde_json::to_string_pretty(&summary).map_err(StudyError::Serialise)? + "\n"
    } else {
        format_summary(&summary)
    })
}

/// The tree as URDF (one joint per coordinate, named as the coordinates).
pub fn urdf_text(model: &Model) -> String {
    urdf::to_urdf(model)
}

/// The output of `study model --dynamics`.
#[derive(Serialize)]
struct DynamicsOutput<'a> {
    coordinates: &'a [String],
    mass_matrix: Vec<Vec<f64>>,
    bias: &'a [f64],
}

/// `{coordinates, mass_matrix, bias}` as JSON at (q, q̇) by `formulation`; `qd` defaults to
/// zeros.
pub fn dynamics_json(
    model: &Model,
    q: &str,
    qd: Option<&str>,
    formulation: Formulation,
) -> Result<String> {
    let q = parse_named_vector("--q", q, &model.coordinates)?;
    let qd = match qd {
        Some(t) => parse_named_vector("--qd", t, &model.coordinates)?,
        None => vec![0.0; model.dof()],
    };
    let (a, bias) = dynamics(model, &q, &qd, formulation);
    let output = DynamicsOutput {
        coordinates: &model.coordinates,
        mass_matrix: a.row_iter().map(|r| r.iter().copied().collect()).collect(),
        bias: bias.as_slice(),
    };
    Ok(serde_json::to_string_pretty(&output).map_err(StudyError::Serialise)? + "\n")
}

/// A and the bias (velocity + gravity terms) at (q, q̇) by the chosen formulation.
pub fn dynamics(
    model: &Model,
    q: &[f64],
    qd: &[f64],
    formulation: Formulation,
) -> (DMatrix<f64>, DVector<f64>) {
    match formulation {
        Formulation::Trace => trace::trace_dynamics(model, q, qd),
        Formulation::Recursive => {
            let mut ws = Workspace::new(model);
            recursive::dynamics(model, &mut ws, q, qd);
            (ws.mass_matrix, ws.bias)
        }
    }
}

/// The human-readable summary.
fn format_summary(s: &ModelSummary) -> String {
    let mut out = format!("vehicle: {}\n\nbodies ({}):\n", s.name, s.bodies.len());
    out += &format!(
        "  {:<20} {:<18} {:>9}  {:<16}  {}\n",
        "name", "parent", "mass kg", "attachment", "sprung"
    );
    for b in &s.bodies {
        let attachment = if b.rigid_attachment {
            "rigid"
        } else {
            "jointed"
        };
        let sprung = if b.sprung { "sprung" } else { "unsprung" };
        out += &format!(
            "  {:<20} {:<18} {:>9.1}  {attachment:<16}  {sprung}\n",
            b.name, b.parent, b.mass
        );
    }
    out += &format!("\ncoordinates ({}):\n", s.coordinates.len());
    for (i, c) in s.coordinates.iter().enumerate() {
        out += &format!("  {:>2}  {:<10} {}  {}\n", i + 1, c.name, c.kind, c.body);
    }
    let [x, y, z] = s.total_com;
    out += &format!("\ntotal mass        {:.1} kg\n", s.total_mass);
    out += &format!("total CoM (q = 0) ({x:.3}, {y:.3}, {z:.3}) m in the world\n");
    match &s.sprung {
        Some(sp) => {
            out += &format!("sprung mass       {:.1} kg\n", sp.mass);
            out += &format!(
                "sprung CoM        {:.3} m behind the front axle, {:.3} m above the wheel centres\n",
                sp.behind_front_axle, sp.above_wheel_centres
            );
            out += &format!("unsprung bodies   {}\n", sp.unsprung_bodies.join(", "));
        }
        None => out += "sprung mass       (no tyres: no sprung/unsprung split)\n",
    }
    out
}
