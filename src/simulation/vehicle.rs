//! The vehicle's equations of motion as a first-order system ẏ = f(t, y) (paper eq. 12):
//! y = [q, q̇, drive integral]; A q̈ − Φ r = Q − bias with the prescribed (steering)
//! coordinates' accelerations imposed, solved on the reduced system. Allocation-free.
//!
//! The reduced mass matrix (the free coordinates' rows and columns) keeps the tree's
//! branch-induced sparsity, with each free link's parent its nearest free ancestor, so it is
//! gathered entry by entry over that pattern and factorised LᵀDL without fill-in
//! ([`ltdl_solve_in_place`]).

use nalgebra::Vector3;

use super::forces::{self, TyreOutput};
use super::linalg::{ltdl_solve_in_place, TreeSparsity};
use super::recursive;
use super::road::RoadSurface;
use super::seat::SeatSchedule;
use super::spatial::Force;
use super::workspace::Workspace;
use crate::error::SimulationError;
use crate::model::Model;

/// Quantities of the last right-hand-side evaluation, for signals.
#[derive(Clone, Debug)]
pub struct Outputs {
    /// Generalized accelerations q̈.
    pub qdd: Vec<f64>,
    /// Per-tyre forces and contacts.
    pub tyres: Vec<TyreOutput>,
    /// Drive torque, N·m.
    pub drive_torque: f64,
    /// Seat spring force, N.
    pub seat_force: f64,
    /// Constraint reactions r of the prescribed coordinates (steering torques), N·m.
    pub reactions: Vec<f64>,
}

/// The right-hand side of the vehicle's equations with its preallocated buffers.
pub struct VehicleDynamics<'a, R: RoadSurface + ?Sized> {
    /// The model.
    pub model: &'a Model,
    /// The road.
    pub road: &'a R,
    /// Seat stiffness and damping schedule.
    pub seat: SeatSchedule,
    /// Seat level-control preload F₀, N.
    pub seat_preload: f64,
    /// Workspace of the recursive algorithms.
    pub ws: Workspace,
    /// Outputs of the last evaluation.
    pub out: Outputs,
    q_gen: Vec<f64>,
    /// Coordinates of the free (not prescribed) links, in link order (parents first).
    free: Vec<usize>,
    /// Sparsity of the reduced matrix: each free link's free ancestors.
    tree: TreeSparsity,
    /// Reduced mass matrix, row-major, only the lower pattern entries are used.
    reduced: Vec<f64>,
    /// Reduced right-hand side Q − bias, overwritten by the free q̈.
    rhs: Vec<f64>,
    /// For each prescribed coordinate, the coordinates coupled to it in A (ascending).
    coupled: Vec<Vec<usize>>,
}

impl<'a, R: RoadSurface + ?Sized> VehicleDynamics<'a, R> {
    /// Buffers for `model` on `road` with the given seat schedule and preload.
    pub fn new(model: &'a Model, road: &'a R, seat: SeatSchedule, seat_preload: f64) -> Self {
        let n = model.dof();
        let (free, tree) = reduced_tree(model);
        let nf = free.len();
        let coupled = model
            .prescribed
            .iter()
            .map(|&c| {
                let l = model.coordinate_link[c];
                (0..n)
                    .filter(|&j| {
                        let k = model.coordinate_link[j];
                        model.is_ancestor(k, l) || model.is_ancestor(l, k)
                    })
                    .collect()
            })
            .collect();
        Self {
            model,
            road,
            seat,
            seat_preload,
            ws: Workspace::new(model),
            out: Outputs {
                qdd: vec![0.0; n],
                tyres: vec![TyreOutput::default(); model.tyres.len()],
                drive_torque: 0.0,
                seat_force: 0.0,
                reactions: vec![0.0; model.prescribed.len()],
            },
            q_gen: vec![0.0; n],
            free,
            tree,
            reduced: vec![0.0; nf * nf],
            rhs: vec![0.0; nf],
            coupled,
        }
    }

    /// Length of the state vector: 2n + 1.
    pub fn state_len(&self) -> usize {
        2 * self.model.dof() + 1
    }

    /// Net generalized forces Q − bias at y (the residual of q̈ = 0), into `residual` (length n).
    pub fn net_forces(
        &mut self,
        t: f64,
        y: &[f64],
        residual: &mut [f64],
    ) -> Result<(), SimulationError> {
        self.assemble(t, y)?;
        for (r, (&qg, &b)) in residual
            .iter_mut()
            .zip(self.q_gen.iter().zip(self.ws.bias.iter()))
        {
            *r = qg - b;
        }
        Ok(())
    }

    /// Kinematics, A, bias and Q at (t, y).
    fn assemble(&mut self, t: f64, y: &[f64]) -> Result<(), SimulationError> {
        let n = self.model.dof();
        let (q, rest) = y.split_at(n);
        let (qd, integral) = rest.split_at(n);
        recursive::dynamics(self.model, &mut self.ws, q, qd);
        self.q_gen.iter_mut().for_each(|v| *v = 0.0);
        self.ws.external.iter_mut().for_each(|f| *f = Force::zero());
        forces::add_spring_dampers(self.model, &mut self.ws, q, qd, &mut self.q_gen);
        self.out.seat_force = forces::add_seat_force(
            self.model,
            &self.seat,
            self.seat_preload,
            t,
            q,
            qd,
            &mut self.q_gen,
        );
        forces::add_tyre_forces(self.model, &mut self.ws, self.road, t, &mut self.out.tyres)?;
        recursive::add_external_forces(self.model, &mut self.ws, &mut self.q_gen);
        self.out.drive_torque = forces::drive_torque(self.model, qd, integral[0]);
        forces::add_drive_torque(self.model, self.out.drive_torque, &mut self.q_gen);
        Ok(())
    }

    /// ẏ = f(t, y) into `dy`. Prescribed coordinates get q̈ = δ̈ = 0 (straight manoeuvre).
    pub fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]) -> Result<(), SimulationError> {
        let n = self.model.dof();
        self.assemble(t, y)?;
        let nf = self.free.len();
        // A is column-major n × n: A[(i, j)] = a[i + n j].
        let a = self.ws.mass_matrix.as_slice();
        for (r, &cr) in self.free.iter().enumerate() {
            // Prescribed accelerations are zero, so A_fc·w drops out of the right-hand side.
            self.rhs[r] = self.q_gen[cr] - self.ws.bias[cr];
            self.reduced[r * nf + r] = a[cr + n * cr];
            for &s in self.tree.ancestors(r) {
                self.reduced[r * nf + s] = a[cr + n * self.free[s]];
            }
        }
        if !ltdl_solve_in_place(&mut self.reduced, &self.tree, &mut self.rhs) {
            return Err(self.diverged(t, y, "the mass matrix is not positive definite"));
        }
        self.out.qdd.iter_mut().for_each(|v| *v = 0.0);
        for (&c, &v) in self.free.iter().zip(&self.rhs) {
            self.out.qdd[c] = v;
        }
        for (k, &c) in self.model.prescribed.iter().enumerate() {
            let aq: f64 = self.coupled[k]
                .iter()
                .map(|&j| a[c + n * j] * self.out.qdd[j])
                .sum();
            self.out.reactions[k] = aq - (self.q_gen[c] - self.ws.bias[c]);
        }
        dy[..n].copy_from_slice(&y[n..2 * n]);
        dy[n..2 * n].copy_from_slice(&self.out.qdd);
        dy[2 * n] = match &self.model.drive {
            Some(d) => d.ki * (d.speed - y[n + d.speed_coordinate]),
            None => 0.0,
        };
        if let Some(k) = dy.iter().position(|v| !v.is_finite()) {
            return Err(self.diverged(t, y, &format!("non-finite state derivative (entry {k})")));
        }
        Ok(())
    }

    /// An error naming the time and the body of the first non-finite coordinate (or the frame).
    pub fn diverged(&self, t: f64, y: &[f64], message: &str) -> SimulationError {
        let n = self.model.dof();
        let coord = y
            .iter()
            .take(2 * n)
            .position(|v| !v.is_finite())
            .map(|k| k % n)
            .unwrap_or(0);
        let body = self.model.links[self.model.coordinate_link[coord]].body;
        SimulationError::Diverged {
            time: t,
            body: self.model.bodies[body].name.clone(),
            message: message.to_string(),
        }
    }

    /// Inertial acceleration of the seat origin and of the cabin point under it (the seat
    /// slider) after [`Self::rhs`]; zero vectors without a seat.
    pub fn seat_and_base_acceleration(&mut self, y: &[f64]) -> (Vector3<f64>, Vector3<f64>) {
        let Some(seat) = &self.model.seat else {
            return (Vector3::zeros(), Vector3::zeros());
        };
        let n = self.model.dof();
        recursive::link_accelerations(self.model, &mut self.ws, &y[n..2 * n], &self.out.qdd);
        let frame = &self.model.bodies[seat.body].frame;
        let seat_acc = recursive::classical_point_acceleration(&self.ws, seat.link, &frame.offset);
        let slider = &self.model.links[self.model.coordinate_link[seat.coordinate]];
        let base = match slider.parent {
            Some(p) => recursive::classical_point_acceleration(&self.ws, p, &slider.offset),
            None => Vector3::zeros(),
        };
        (seat_acc, base)
    }
}

/// The free (not prescribed) links' coordinates in link order, and the sparsity of the
/// reduced matrix: each free link's parent is its nearest free ancestor.
fn reduced_tree(model: &Model) -> (Vec<usize>, TreeSparsity) {
    let mut reduced_index = vec![None; model.links.len()];
    let mut free = Vec::new();
    let mut parents = Vec::new();
    for (i, link) in model.links.iter().enumerate() {
        if model.prescribed.contains(&link.coordinate) {
            continue;
        }
        let mut p = link.parent;
        while let Some(k) = p.filter(|&k| reduced_index[k].is_none()) {
            p = model.links[k].parent;
        }
        parents.push(p.and_then(|k| reduced_index[k]));
        reduced_index[i] = Some(free.len());
        free.push(link.coordinate);
    }
    (free, TreeSparsity::from_parents(&parents))
}
