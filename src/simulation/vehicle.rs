//! The vehicle's equations of motion as a first-order system ẏ = f(t, y) (paper eq. 12):
//! y = [q, q̇, drive integral]; A q̈ − Φ r = Q − bias with the prescribed (steering)
//! coordinates' accelerations imposed, solved on the reduced system. Allocation-free.
//!
//! The reduced mass matrix (the free coordinates' rows and columns) keeps the tree's
//! branch-induced sparsity, with each free link's parent its nearest free ancestor, so it is
//! gathered from the packed A over that pattern and factorised LᵀDL without fill-in
//! ([`ltdl_solve_in_place`]).

use nalgebra::Vector3;

use super::actuator::Actuator;
use super::forces::{self, TyreOutput};
use super::linalg::{
    ltdl_solve_factored, ltdl_solve_factored_block, ltdl_solve_in_place, TreeSparsity, BLOCK,
};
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
    /// The seat element's force (spring, damper, preload and end stops), N.
    pub seat_force: f64,
    /// The seat's realised stiffness c, N/m.
    pub seat_stiffness: f64,
    /// The seat's realised damping d, N·s/m.
    pub seat_damping: f64,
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
    /// The seat's actuator in a controlled run: when set, the seat's (c, d) are its realised
    /// values and `seat` is not read (docs/control.md#the-sampled-interface).
    pub actuator: Option<Actuator>,
    /// Workspace of the recursive algorithms.
    pub ws: Workspace,
    /// Outputs of the last evaluation.
    pub out: Outputs,
    q_gen: Vec<f64>,
    reduced: ReducedSystem,
}

impl<'a, R: RoadSurface + ?Sized> VehicleDynamics<'a, R> {
    /// Buffers for `model` on `road` with the given seat schedule and preload.
    pub fn new(model: &'a Model, road: &'a R, seat: SeatSchedule, seat_preload: f64) -> Self {
        let n = model.dof();
        let ws = Workspace::new(model).with_symmetric_spins(model);
        let reduced = ReducedSystem::new(model, &ws);
        Self {
            model,
            road,
            seat,
            seat_preload,
            actuator: None,
            ws,
            out: Outputs {
                qdd: vec![0.0; n],
                tyres: vec![TyreOutput::default(); model.tyres.len()],
                drive_torque: 0.0,
                seat_force: 0.0,
                seat_stiffness: 0.0,
                seat_damping: 0.0,
                reactions: vec![0.0; model.prescribed.len()],
            },
            q_gen: vec![0.0; n],
            reduced,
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

    /// Kinematics, bias and Q at (t, y) (not A).
    fn assemble(&mut self, t: f64, y: &[f64]) -> Result<(), SimulationError> {
        let n = self.model.dof();
        let (q, rest) = y.split_at(n);
        let (qd, integral) = rest.split_at(n);
        recursive::kinematics_and_inertial_forces(self.model, &mut self.ws, q, qd, true);
        self.q_gen.iter_mut().for_each(|v| *v = 0.0);
        self.ws.external.iter_mut().for_each(|f| *f = Force::zero());
        forces::add_spring_dampers(self.model, &mut self.ws, q, qd, &mut self.q_gen);
        let seat = forces::add_seat_force(
            self.model,
            &self.ws,
            &self.seat,
            self.actuator.as_ref(),
            self.seat_preload,
            t,
            q,
            qd,
            &mut self.q_gen,
        );
        self.out.seat_force = seat.force;
        self.out.seat_stiffness = seat.stiffness;
        self.out.seat_damping = seat.damping;
        forces::add_tyre_forces(self.model, &mut self.ws, self.road, t, &mut self.out.tyres)?;
        recursive::bias_and_external_forces(self.model, &mut self.ws, &mut self.q_gen);
        self.out.drive_torque = forces::drive_torque(self.model, qd, integral[0]);
        forces::add_drive_torque(self.model, self.out.drive_torque, &mut self.q_gen);
        Ok(())
    }

    /// ẏ = f(t, y) into `dy`. Prescribed coordinates get q̈ = δ̈ = 0 (straight manoeuvre).
    /// A is formed packed only (`ws.mass_diag`, `ws.mass_lower`), not in `ws.mass_matrix`.
    pub fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]) -> Result<(), SimulationError> {
        let n = self.model.dof();
        self.assemble(t, y)?;
        recursive::mass_matrix_packed(self.model, &mut self.ws);
        if !self.reduced.solve(&self.ws, &self.q_gen, &mut self.out.qdd) {
            return Err(self.diverged(t, y, "the mass matrix is not positive definite"));
        }
        self.update_reactions();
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

    /// Solves A_ff x_f = b_f in place with the factors of the last [`Self::rhs`] (the reduced
    /// mass matrix at its state); the prescribed entries of `b` (length n) come back zero.
    pub fn solve_mass_matrix(&mut self, b: &mut [f64]) {
        let r = &mut self.reduced;
        for (x, &(_, c)) in r.rhs.iter_mut().zip(&r.free) {
            *x = b[c];
        }
        ltdl_solve_factored(&r.diag, &r.lower, &r.tree, &mut r.rhs);
        b.iter_mut().for_each(|v| *v = 0.0);
        for (&(_, c), &v) in r.free.iter().zip(&r.rhs) {
            b[c] = v;
        }
    }

    /// [`Self::solve_mass_matrix`] for `m` right-hand sides at once: `b` holds m vectors of
    /// length n one after the other, each overwritten with its solution (bit for bit what
    /// [`Self::solve_mass_matrix`] gives it), solved in blocks of [`BLOCK`]
    /// ([`ltdl_solve_factored_block`]). Allocates nothing.
    pub fn solve_mass_matrix_columns(&mut self, b: &mut [f64], m: usize) {
        let n = self.model.dof();
        assert!(b.len() >= n * m, "solve_mass_matrix_columns: b too short");
        let r = &mut self.reduced;
        for block in b[..n * m].chunks_mut(n * BLOCK) {
            for (row, &(_, c)) in r.columns.iter_mut().zip(&r.free) {
                *row = [0.0; BLOCK];
                for (v, col) in row.iter_mut().zip(block.chunks_exact(n)) {
                    *v = col[c];
                }
            }
            ltdl_solve_factored_block(&r.diag, &r.lower, &r.tree, &mut r.columns);
            block.iter_mut().for_each(|v| *v = 0.0);
            for (row, &(_, c)) in r.columns.iter().zip(&r.free) {
                for (&v, col) in row.iter().zip(block.chunks_exact_mut(n)) {
                    col[c] = v;
                }
            }
        }
    }

    /// The generalized direction g = J_Cᵀ e_x of tyre `i`'s longitudinal slip at the last
    /// evaluation (v_sx ≈ g · q̇; its force F_x e_x at C gives Q = g F_x), scaled by
    /// `scale`, into `g` (length n; prescribed entries zero). Zero without contact. Needs
    /// the kinematics of that evaluation in `ws`.
    pub fn slip_direction(&self, i: usize, scale: f64, g: &mut [f64]) {
        g.iter_mut().for_each(|v| *v = 0.0);
        let o = &self.out.tyres[i];
        let f = Force::at_point(&(o.slip_direction * scale), &o.contact, &Vector3::zeros());
        let mut link = Some(self.model.tyres[i].link);
        while let Some(k) = link {
            let l = &self.model.links[k];
            g[l.coordinate] = self.ws.subspace[k].dot(&f);
            link = l.parent;
        }
        for &c in &self.model.prescribed {
            g[c] = 0.0;
        }
    }

    /// ẏ = f(t, y) like [`Self::rhs`] but with the mass matrix and its factors of the last
    /// [`Self::rhs`] call (A frozen at that state); the steering reactions are not updated.
    pub fn rhs_frozen_mass(
        &mut self,
        t: f64,
        y: &[f64],
        dy: &mut [f64],
    ) -> Result<(), SimulationError> {
        let n = self.model.dof();
        self.assemble(t, y)?;
        for (r, &(_, c)) in self.reduced.free.iter().enumerate() {
            self.reduced.rhs[r] = self.q_gen[c] - self.ws.bias[c];
        }
        let r = &mut self.reduced;
        ltdl_solve_factored(&r.diag, &r.lower, &r.tree, &mut r.rhs);
        self.out.qdd.iter_mut().for_each(|v| *v = 0.0);
        for (&(_, c), &v) in r.free.iter().zip(&r.rhs) {
            self.out.qdd[c] = v;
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

    /// [`Self::rhs_frozen_mass`] with the steering reactions updated from the same mass
    /// matrix: for a step's first evaluation between refreshes of the mass matrix, whose
    /// outputs are recorded.
    pub fn rhs_with_last_mass(
        &mut self,
        t: f64,
        y: &[f64],
        dy: &mut [f64],
    ) -> Result<(), SimulationError> {
        self.rhs_frozen_mass(t, y, dy)?;
        self.update_reactions();
        Ok(())
    }

    /// The steering reactions from the last evaluation's q̈ and the current mass matrix.
    fn update_reactions(&mut self) {
        self.reduced.reactions(
            self.model,
            &self.ws,
            &self.q_gen,
            &self.out.qdd,
            &mut self.out.reactions,
        );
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

/// The equations of the free (not prescribed) coordinates with the prescribed accelerations
/// zero: A_ff q̈_f = (Q − bias)_f, and the reactions r = A_cf q̈_f − (Q − bias)_c.
///
/// A_ff keeps the tree's branch-induced sparsity with each free link's parent its nearest
/// free ancestor, so it is gathered from the packed A over that pattern and factorised
/// LᵀDL without fill-in ([`ltdl_solve_in_place`]).
struct ReducedSystem {
    /// Link and coordinate of each free link, in link order (parents first).
    free: Vec<(usize, usize)>,
    /// Sparsity of A_ff: each free link's free ancestors.
    tree: TreeSparsity,
    /// For each packed entry of A_ff, its index in the packed A (`ws.mass_lower`).
    gather: Vec<usize>,
    /// A_ff packed (diagonal, lower), factorised in place.
    diag: Vec<f64>,
    lower: Vec<f64>,
    /// (Q − bias)_f, overwritten by q̈_f.
    rhs: Vec<f64>,
    /// Scratch for a block of right-hand sides, one row per free coordinate.
    columns: Vec<[f64; BLOCK]>,
    /// For each prescribed coordinate c: (index in `ws.mass_lower`, coordinate j) of the
    /// entries A_cj coupled to it, ascending in j.
    coupled: Vec<Vec<(usize, usize)>>,
}

impl ReducedSystem {
    fn new(model: &Model, ws: &Workspace) -> Self {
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
            free.push((i, link.coordinate));
        }
        let tree = TreeSparsity::from_parents(&parents);
        // Index in the packed A of the entry of link i with its ancestor k.
        let packed = |i: usize, k: usize| {
            let t = ws.tree.ancestors(i).iter().position(|&a| a == k);
            ws.tree.row(i).start + t.expect("an ancestor")
        };
        let gather = (0..free.len())
            .flat_map(|r| tree.ancestors(r).iter().map(move |&s| (r, s)))
            .map(|(r, s)| packed(free[r].0, free[s].0))
            .collect();
        let coupled = model
            .prescribed
            .iter()
            .map(|&c| {
                let l = model.coordinate_link[c];
                (0..model.dof())
                    .filter(|&j| j != c)
                    .filter_map(|j| {
                        let k = model.coordinate_link[j];
                        if model.is_ancestor(k, l) {
                            Some((packed(l, k), j))
                        } else if model.is_ancestor(l, k) {
                            Some((packed(k, l), j))
                        } else {
                            None
                        }
                    })
                    .collect()
            })
            .collect();
        let nf = free.len();
        Self {
            free,
            diag: vec![0.0; nf],
            lower: vec![0.0; tree.entries()],
            tree,
            gather,
            rhs: vec![0.0; nf],
            columns: vec![[0.0; BLOCK]; nf],
            coupled,
        }
    }

    /// q̈ (prescribed entries 0) from the packed A, Q and bias in `ws`; false if A_ff is not
    /// positive definite.
    fn solve(&mut self, ws: &Workspace, q_gen: &[f64], qdd: &mut [f64]) -> bool {
        for (r, &(l, c)) in self.free.iter().enumerate() {
            // Prescribed accelerations are zero, so A_fc·w drops out of the right-hand side.
            self.rhs[r] = q_gen[c] - ws.bias[c];
            self.diag[r] = ws.mass_diag[l];
        }
        for (h, &g) in self.lower.iter_mut().zip(&self.gather) {
            *h = ws.mass_lower[g];
        }
        if !ltdl_solve_in_place(&mut self.diag, &mut self.lower, &self.tree, &mut self.rhs) {
            return false;
        }
        qdd.iter_mut().for_each(|v| *v = 0.0);
        for (&(_, c), &v) in self.free.iter().zip(&self.rhs) {
            qdd[c] = v;
        }
        true
    }

    /// The reactions r = A_cf q̈_f − (Q − bias)_c of the prescribed coordinates.
    fn reactions(
        &self,
        model: &Model,
        ws: &Workspace,
        q_gen: &[f64],
        qdd: &[f64],
        reactions: &mut [f64],
    ) {
        for ((r, &c), coupled) in reactions
            .iter_mut()
            .zip(&model.prescribed)
            .zip(&self.coupled)
        {
            let aq: f64 = coupled
                .iter()
                .map(|&(g, j)| ws.mass_lower[g] * qdd[j])
                .sum();
            *r = aq - (q_gen[c] - ws.bias[c]);
        }
    }
}
