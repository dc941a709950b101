//! The recursive O(n) dynamics (DESIGN §1, the fast path): forward kinematics, the
//! composite-rigid-body algorithm for A(q) and recursive Newton–Euler for the velocity and
//! gravity terms, all in world-frame spatial algebra; generalized forces Q = Jᵀ F and the
//! absolute acceleration of a body point. Functions take `(model, workspace, q, q̇, …)`.

use nalgebra::{Matrix3, Vector3};

use super::spatial::{Force, Motion, SpatialInertia};
use super::workspace::Workspace;
use crate::model::{BodyInertia, Model};

/// Link poses, joint subspaces and velocities from (q, q̇); the world inertias are left to
/// [`mass_matrix_packed`], the only algorithm that needs them (Newton–Euler works from each
/// body's own inertia, [`body_force`]).
pub fn forward_kinematics(model: &Model, ws: &mut Workspace, q: &[f64], qd: &[f64]) {
    assert_eq!(q.len(), model.dof(), "q has the wrong length");
    assert_eq!(qd.len(), model.dof(), "q̇ has the wrong length");
    // The previous link's pose and velocity, kept in locals: most parents are the link just
    // before, and reading back what was just stored is slower than keeping it.
    let mut prev = (Matrix3::identity(), Vector3::zeros(), Motion::zero());
    for (i, link) in model.links.iter().enumerate() {
        let (pr, pp, pv) = match link.parent {
            Some(p) if p + 1 == i => prev,
            Some(p) => (ws.rotation[p], ws.position[p], ws.velocity[p]),
            None => (Matrix3::identity(), Vector3::zeros(), Motion::zero()),
        };
        let r_place = if ws.unrotated[i] {
            pr
        } else {
            pr * link.rotation
        };
        let origin = pp + pr * link.offset;
        let k = link.kind.axis_index();
        let axis = match k {
            0 => column(&r_place, 0),
            1 => column(&r_place, 1),
            _ => column(&r_place, 2),
        };
        let qi = q[link.coordinate];
        let (rot, pos, s) = if link.kind.is_revolute() {
            let s = Motion {
                w: axis,
                v: origin.cross(&axis),
            };
            let rot = if ws.spin_left_out[i] {
                r_place
            } else {
                times_axis_rotation(&r_place, k, qi)
            };
            (rot, origin, s)
        } else {
            let s = Motion {
                w: Vector3::zeros(),
                v: axis,
            };
            (r_place, origin + axis * qi, s)
        };
        let v = pv.add_scaled(&s, qd[link.coordinate]);
        ws.rotation[i] = rot;
        ws.position[i] = pos;
        ws.subspace[i] = s;
        ws.velocity[i] = v;
        prev = (rot, pos, v);
    }
}

/// Each link's spatial inertia in the world (`ws.inertia`) from the poses of
/// [`forward_kinematics`]; massless links keep the zero inertia.
fn world_inertias(model: &Model, ws: &mut Workspace) {
    for (i, link) in model.links.iter().enumerate() {
        if !ws.massless[i] {
            if let Some(b) = &link.inertia {
                ws.inertia[i] = SpatialInertia::from_body(b, &ws.rotation[i], &ws.position[i]);
            }
        }
    }
}

/// `r · R_k(q)`, the rotation `r` followed by the elementary rotation about its local axis
/// `k` (0 = x, 1 = y, 2 = z; [`crate::model::JointKind::rotation`]), by columns: the axis
/// column stays, the other two turn in their plane.
fn times_axis_rotation(r: &Matrix3<f64>, k: usize, q: f64) -> Matrix3<f64> {
    let (s, c) = q.sin_cos();
    let (x, y, z) = (column(r, 0), column(r, 1), column(r, 2));
    // R_k maps e_i → c e_i + s e_j and e_j → −s e_i + c e_j, (i, j, k) cyclic.
    let columns = match k {
        0 => [x, y * c + z * s, z * c - y * s],
        1 => [x * c - z * s, y, z * c + x * s],
        _ => [x * c + y * s, y * c - x * s, z],
    };
    Matrix3::from_columns(&columns)
}

/// Column `k` of `r`, read element by element (with a constant `k` the optimiser keeps it
/// in registers, where a column view at a run-time index is read back through memory).
fn column(r: &Matrix3<f64>, k: usize) -> Vector3<f64> {
    Vector3::new(r[(0, k)], r[(1, k)], r[(2, k)])
}

/// Mass matrix A(q) by the composite-rigid-body algorithm into `ws.mass_matrix`; needs
/// [`forward_kinematics`]. Only the entries of related coordinates (one an ancestor of the
/// other) are written; the others are structurally zero and stay as [`Workspace::new`] left
/// them.
pub fn mass_matrix(model: &Model, ws: &mut Workspace) {
    mass_matrix_packed(model, ws);
    let n = model.dof();
    let a = ws.mass_matrix.as_mut_slice();
    for (i, link) in model.links.iter().enumerate() {
        let ci = link.coordinate;
        a[ci + n * ci] = ws.mass_diag[i];
        let row = &ws.mass_lower[ws.tree.row(i)];
        for (&v, &k) in row.iter().zip(ws.tree.ancestors(i)) {
            let ck = model.links[k].coordinate;
            a[ci + n * ck] = v;
            a[ck + n * ci] = v;
        }
    }
}

/// Mass matrix A(q) by the composite-rigid-body algorithm, packed over the tree in link
/// order into `ws.mass_diag` and `ws.mass_lower` (the layout of
/// [`super::linalg::ltdl_solve_in_place`]); needs [`forward_kinematics`].
pub fn mass_matrix_packed(model: &Model, ws: &mut Workspace) {
    let nl = model.links.len();
    world_inertias(model, ws);
    ws.composite.copy_from_slice(&ws.inertia);
    for i in (0..nl).rev() {
        if let Some(p) = model.links[i].parent {
            let c = ws.composite[i];
            ws.composite[p] = ws.composite[p].add(&c);
        }
    }
    for i in 0..nl {
        let f = ws.composite[i].apply(&ws.subspace[i]);
        ws.mass_diag[i] = ws.subspace[i].dot(&f);
        let row = &mut ws.mass_lower[ws.tree.row(i)];
        for (v, &k) in row.iter_mut().zip(ws.tree.ancestors(i)) {
            *v = ws.subspace[k].dot(&f);
        }
    }
}

/// Inverse dynamics τ = A q̈ + bias by recursive Newton–Euler; with `qdd = None` it gives the
/// bias (velocity + gravity terms) into `ws.bias`. Needs [`forward_kinematics`]. With
/// `gravity = false` the gravity terms are left out.
pub fn inverse_dynamics(
    model: &Model,
    ws: &mut Workspace,
    qd: &[f64],
    qdd: Option<&[f64]>,
    gravity: bool,
) {
    let base = Motion {
        w: Vector3::zeros(),
        v: if gravity {
            Vector3::new(0.0, 0.0, model.gravity)
        } else {
            Vector3::zeros()
        },
    };
    for (i, link) in model.links.iter().enumerate() {
        let c = link.coordinate;
        let parent_acc = link.parent.map_or(base, |p| ws.acceleration[p]);
        let sqd = Motion {
            w: ws.subspace[i].w * qd[c],
            v: ws.subspace[i].v * qd[c],
        };
        let mut a = parent_acc.add_scaled(&ws.velocity[i].cross_motion(&sqd), 1.0);
        if let Some(qdd) = qdd {
            a = a.add_scaled(&ws.subspace[i], qdd[c]);
        }
        ws.acceleration[i] = a;
        ws.force[i] = match &link.inertia {
            Some(b) if !ws.massless[i] => {
                body_force(b, &ws.rotation[i], &ws.position[i], &ws.velocity[i], &a)
            }
            _ => Force::zero(),
        };
    }
    for i in (0..model.links.len()).rev() {
        let c = model.links[i].coordinate;
        ws.bias[c] = ws.subspace[i].dot(&ws.force[i]);
        if let Some(p) = model.links[i].parent {
            let f = ws.force[i];
            ws.force[p] += f;
        }
    }
}

/// The spatial force I·a + v ×* I·v that a body of inertia `b` (in its link frame, at pose
/// `r`, `p`) needs for spatial velocity `v` and acceleration `a`, by Newton and Euler at its
/// centre of mass c: F = m c̈ with c̈ = a_O + α × c + ω × (v_O + ω × c), N_c = R (I_b α_b +
/// ω_b × I_b ω_b) in body axes (ω_b = Rᵀ ω, α_b = Rᵀ α), and the moment about the origin
/// N_c + c × F. The same force as the world-frame inertia gives, without forming R I_b Rᵀ
/// and the parallel-axis term (the check is the trace formulation, `tests/dynamics.rs`).
fn body_force(
    b: &BodyInertia,
    r: &Matrix3<f64>,
    p: &Vector3<f64>,
    v: &Motion,
    a: &Motion,
) -> Force {
    let c = r * b.com + p;
    let w = v.w;
    let vc = v.v + w.cross(&c);
    let acc = a.v + a.w.cross(&c) + w.cross(&vc);
    let f = acc * b.mass;
    let (wb, ab) = (r.tr_mul(&w), r.tr_mul(&a.w));
    let n_c = r * (b.inertia * ab + wb.cross(&(b.inertia * wb)));
    Force {
        n: n_c + c.cross(&f),
        f,
    }
}

/// A + bias at (q, q̇): kinematics, CRBA and RNEA in one call (A both dense and packed).
pub fn dynamics(model: &Model, ws: &mut Workspace, q: &[f64], qd: &[f64]) {
    forward_kinematics(model, ws, q, qd);
    mass_matrix(model, ws);
    inverse_dynamics(model, ws, qd, None, true);
}

/// World position of a point given in a link's frame (`link = None`: world point).
pub fn point_position(ws: &Workspace, link: Option<usize>, point: &Vector3<f64>) -> Vector3<f64> {
    match link {
        Some(l) => ws.rotation[l] * point + ws.position[l],
        None => *point,
    }
}

/// World velocity of a point given in a link's frame.
pub fn point_velocity(ws: &Workspace, link: Option<usize>, point: &Vector3<f64>) -> Vector3<f64> {
    match link {
        Some(l) => ws.velocity[l].point_velocity(&point_position(ws, Some(l), point)),
        None => Vector3::zeros(),
    }
}

/// Adds to `q_gen` the generalized forces Q = Jᵀ F of a force `force` at the world point
/// `at` and a free moment `moment` acting on `link`.
pub fn add_point_force(
    model: &Model,
    ws: &Workspace,
    link: usize,
    at: &Vector3<f64>,
    force: &Vector3<f64>,
    moment: &Vector3<f64>,
    q_gen: &mut [f64],
) {
    let f = Force::at_point(force, at, moment);
    let mut j = Some(link);
    while let Some(k) = j {
        q_gen[model.links[k].coordinate] += ws.subspace[k].dot(&f);
        j = model.links[k].parent;
    }
}

/// Adds to `q_gen` the generalized forces Q_i = S_i · (Σ of `ws.external` over the subtree
/// of link i) of the external spatial forces accumulated per link, in one backward pass;
/// the same Q as [`add_point_force`] for each force, for all of them at once. Leaves the
/// subtree sums in `ws.external` (clear it before accumulating the next evaluation's forces).
pub fn add_external_forces(model: &Model, ws: &mut Workspace, q_gen: &mut [f64]) {
    for i in (0..model.links.len()).rev() {
        let link = &model.links[i];
        let f = ws.external[i];
        q_gen[link.coordinate] += ws.subspace[i].dot(&f);
        if let Some(p) = link.parent {
            ws.external[p] += f;
        }
    }
}

/// Absolute (inertial) acceleration of a point fixed in `link`, from (q, q̇, q̈). Recomputes
/// kinematics and the link accelerations without gravity.
pub fn point_acceleration(
    model: &Model,
    ws: &mut Workspace,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
    link: usize,
    point: &Vector3<f64>,
) -> Vector3<f64> {
    forward_kinematics(model, ws, q, qd);
    link_accelerations(model, ws, qd, qdd);
    classical_point_acceleration(ws, link, point)
}

/// Spatial accelerations of all links from q̇, q̈ (no gravity); needs [`forward_kinematics`].
pub fn link_accelerations(model: &Model, ws: &mut Workspace, qd: &[f64], qdd: &[f64]) {
    for (i, link) in model.links.iter().enumerate() {
        let c = link.coordinate;
        let parent_acc = link.parent.map_or(Motion::zero(), |p| ws.acceleration[p]);
        let sqd = Motion {
            w: ws.subspace[i].w * qd[c],
            v: ws.subspace[i].v * qd[c],
        };
        ws.acceleration[i] = parent_acc
            .add_scaled(&ws.velocity[i].cross_motion(&sqd), 1.0)
            .add_scaled(&ws.subspace[i], qdd[c]);
    }
}

/// Classical acceleration of a point of `link` from the stored spatial velocity and acceleration.
pub fn classical_point_acceleration(
    ws: &Workspace,
    link: usize,
    point: &Vector3<f64>,
) -> Vector3<f64> {
    let p = point_position(ws, Some(link), point);
    let v = &ws.velocity[link];
    let a = &ws.acceleration[link];
    a.point_velocity(&p) + v.w.cross(&v.point_velocity(&p))
}
