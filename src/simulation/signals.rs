//! Signals recorded at every integration step (docs/design.md#6-initial-state-and-integration,
//! #10-outputs): time, seat acceleration, seat, cabin and frame motion, speed, tyre forces and
//! contacts, drive torque, steering reactions, the floor motion under the seat for the decoupled
//! model (docs/design.md#12-multi-fidelity-optimisation), and the seat's realised stiffness,
//! damping and travel. Stored flat in one preallocated buffer; written as CSV with units in the
//! names.

use std::io::Write;
use std::path::Path;

use nalgebra::Vector3;

use super::road::RoadSurface;
use super::slider::Slider;
use super::vehicle::{Outputs, VehicleDynamics};
use super::workspace::Workspace;
use crate::model::{JointKind, Model};

/// Column indices of the fixed (model-independent) signals.
pub mod col {
    /// Time, s.
    pub const TIME: usize = 0;
    /// Seat acceleration, inertial vertical, m/s².
    pub const SEAT_ACC: usize = 1;
    /// Seat acceleration relative to the cabin (seat coordinate), m/s².
    pub const SEAT_REL_ACC: usize = 2;
    /// Vertical acceleration of the cabin point under the seat, m/s².
    pub const CABIN_ACC: usize = 3;
}

/// Names of the floor-motion columns every full run records (after the other signals).
pub const FLOOR_COLUMNS: [&str; 6] = [
    "floor_axis_load_mps2",
    "floor_axis_curvature_1ps2",
    "floor_acc_z_mps2",
    "slider_axis_z",
    "slider_axis_rate_z_1ps",
    "slider_axis_acc_z_1ps2",
];

/// The floor terms at the current state, from the workspace after the link accelerations
/// (`recursive::link_accelerations`); zeros when the seat cannot be decoupled.
/// Order as [`FLOOR_COLUMNS`].
pub fn floor_sample(model: &Model, ws: &Workspace, q: &[f64]) -> [f64; 6] {
    let Some(s) = Slider::of(model) else {
        return [0.0; 6];
    };
    let z = q[s.coordinate];
    let e = ws.subspace[s.link].v;
    let (v, a) = (&ws.velocity[s.parent], &ws.acceleration[s.parent]);
    let accel = |p: Vector3<f64>| a.point_velocity(&p) + v.w.cross(&v.point_velocity(&p));
    let (rot, pos) = (&ws.rotation[s.link], &ws.position[s.link]);
    let com = model.links[s.link]
        .inertia
        .map_or(Vector3::zeros(), |b| b.com);
    let origin = model.seat.as_ref().map_or(Vector3::zeros(), |seat| {
        model.bodies[seat.body].frame.offset
    });
    let p = rot * com + pos - e * z;
    let q0 = rot * origin + pos - e * z;
    let gravity = Vector3::new(0.0, 0.0, -model.gravity);
    let w = v.w;
    let e_dot = w.cross(&e);
    let centripetal = w.cross(&e_dot);
    let e_ddot = a.w.cross(&e) + centripetal;
    [
        gravity.dot(&e) - e.dot(&accel(p)),
        e.dot(&centripetal),
        accel(q0).z,
        e.z,
        e_dot.z,
        e_ddot.z,
    ]
}

/// Recorded signals: `names.len()` columns, one row per recorded step.
#[derive(Clone, Debug, Default)]
pub struct Signals {
    /// Column names with units.
    pub names: Vec<String>,
    /// Row-major values.
    pub data: Vec<f64>,
}

/// Indices of the coordinates whose motion is recorded.
#[derive(Clone, Debug)]
pub struct SignalLayout {
    coords: Vec<usize>,
    speed: Option<usize>,
    seat: Option<usize>,
}

/// Names of the seat element's columns, the last of every run: the realised stiffness and
/// damping (the schedule's, a semi-active law's or a controller's after its actuator) and the
/// seat travel z relative to the cabin.
pub const SEAT_COLUMNS: [&str; 3] = [
    "seat_stiffness_n_per_m",
    "seat_damping_ns_per_m",
    "seat_travel_m",
];

impl SignalLayout {
    /// Column names and the coordinates they read, for `model`.
    pub fn new(model: &Model) -> (Self, Vec<String>) {
        let mut names: Vec<String> = [
            "time_s",
            "seat_acc_mps2",
            "seat_rel_acc_mps2",
            "cabin_acc_mps2",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        let mut coords = Vec::new();
        let wanted = |c: usize| {
            let link = &model.links[model.coordinate_link[c]];
            let is_wheel =
                model.tyres.iter().any(|t| t.wheel_body == link.body) && link.kind == JointKind::Ry;
            !is_wheel
        };
        for c in (0..model.dof()).filter(|&c| wanted(c)) {
            let unit = if model.links[model.coordinate_link[c]].kind.is_revolute() {
                "rad"
            } else {
                "m"
            };
            names.push(format!("q_{}_{unit}", model.coordinates[c]));
            coords.push(c);
        }
        let speed = model.drive.as_ref().map(|d| d.speed_coordinate);
        names.push("forward_speed_mps".into());
        names.push("drive_torque_Nm".into());
        names.push("seat_force_N".into());
        for t in &model.tyres {
            for q in ["fz_N", "fx_N", "fy_N", "contact_x_m", "contact_z_m"] {
                names.push(format!("tyre_{}_{q}", t.name));
            }
        }
        for &c in &model.prescribed {
            names.push(format!("reaction_{}_Nm", model.coordinates[c]));
        }
        names.extend(FLOOR_COLUMNS.iter().map(|s| s.to_string()));
        names.extend(SEAT_COLUMNS.iter().map(|s| s.to_string()));
        let seat = model.seat.as_ref().map(|s| s.coordinate);
        (
            Self {
                coords,
                speed,
                seat,
            },
            names,
        )
    }

    /// Appends one row from the state and the last evaluation's outputs.
    pub fn record<R: RoadSurface + ?Sized>(
        &self,
        signals: &mut Signals,
        t: f64,
        y: &[f64],
        d: &mut VehicleDynamics<'_, R>,
    ) {
        let n = d.model.dof();
        let (seat, base) = d.seat_and_base_acceleration(y);
        let out: &Outputs = &d.out;
        let rel = d.model.seat.as_ref().map_or(0.0, |s| out.qdd[s.coordinate]);
        signals.data.extend_from_slice(&[t, seat.z, rel, base.z]);
        signals.data.extend(self.coords.iter().map(|&c| y[c]));
        signals.data.push(self.speed.map_or(0.0, |c| y[n + c]));
        signals
            .data
            .extend_from_slice(&[out.drive_torque, out.seat_force]);
        for o in &out.tyres {
            signals.data.extend_from_slice(&[
                o.forces.fz,
                o.forces.fx,
                o.forces.fy,
                o.contact.x,
                o.contact.z,
            ]);
        }
        signals.data.extend_from_slice(&out.reactions);
        let floor = floor_sample(d.model, &d.ws, &y[..n]);
        signals.data.extend_from_slice(&floor);
        let travel = self.seat.map_or(0.0, |c| y[c]);
        let out = &d.out;
        signals
            .data
            .extend_from_slice(&[out.seat_stiffness, out.seat_damping, travel]);
    }
}

impl Signals {
    /// Number of recorded rows.
    pub fn rows(&self) -> usize {
        if self.names.is_empty() {
            0
        } else {
            self.data.len() / self.names.len()
        }
    }

    /// Index of a column by name.
    pub fn index(&self, name: &str) -> Option<usize> {
        self.names.iter().position(|n| n == name)
    }

    /// One column as a vector.
    pub fn column(&self, index: usize) -> Vec<f64> {
        let w = self.names.len();
        self.data.iter().skip(index).step_by(w).copied().collect()
    }

    /// Value at row `r`, column `c`.
    pub fn get(&self, r: usize, c: usize) -> f64 {
        self.data[r * self.names.len() + c]
    }

    /// Writes CSV (header row, one row per step) atomically.
    pub fn write_csv(&self, path: &Path) -> std::io::Result<()> {
        let tmp = path.with_extension("csv.tmp");
        {
            let mut w = std::io::BufWriter::new(std::fs::File::create(&tmp)?);
            writeln!(w, "{}", self.names.join(","))?;
            for row in self.data.chunks(self.names.len()) {
                let line: Vec<String> = row.iter().map(|v| format!("{v:.9e}")).collect();
                writeln!(w, "{}", line.join(","))?;
            }
            w.flush()?;
        }
        std::fs::rename(tmp, path)
    }
}
