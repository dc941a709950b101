//! The recursive O(n) dynamics (docs/design.md#1-multibody-formalism, the fast path): forward
//! kinematics, the composite-rigid-body algorithm for A(q) and recursive Newton–Euler for the
//! velocity and gravity terms, all in world-frame spatial algebra; generalized forces Q = Jᵀ F and
//! the absolute acceleration of a body point. Functions take `(model, workspace, q, q̇, …)`.

use nalgebra::{Matrix3, Vector3};

pub use super::crba::{mass_matrix, mass_matrix_packed};
use super::spatial::{Force, Motion};
use super::workspace::Workspace;
use crate::model::{BodyInertia, Link, Model};

/// Link poses, joint subspaces and velocities from (q, q̇); the world inertias are left to
/// [`mass_matrix_packed`], the only algorithm that needs them (Newton–Euler works from each
/// body's own inertia, `body_force`).
pub fn forward_kinematics(model: &Model, ws: &mut Workspace, q: &[f64], qd: &[f64]) {
    assert_eq!(q.len(), model.dof(), "q has the wrong length");
    assert_eq!(qd.len(), model.dof(), "q̇ has the wrong length");
    // The previous link's pose and velocity, kept in locals: most parents are the link just
    // before, and reading back what was just stored is slower than keeping it.
    let mut prev = (Matrix3::identity(), Vector3::zeros(), Motion::zero());
    for (i, link) in model.links.iter().enumerate() {
        let parent = match link.parent {
            Some(p) if p + 1 == i => prev,
            Some(p) => (ws.rotation[p], ws.position[p], ws.velocity[p]),
            None => (Matrix3::identity(), Vector3::zeros(), Motion::zero()),
        };
        let k = link_kinematics(link, ws, i, &parent, q, qd);
        ws.rotation[i] = k.rotation;
        ws.position[i] = k.position;
        ws.subspace[i] = k.subspace;
        ws.velocity[i] = k.velocity;
        prev = (k.rotation, k.position, k.velocity);
    }
}

/// Forward kinematics and the forward sweep of Newton–Euler for the bias (q̈ = 0): what
/// [`forward_kinematics`] and the first loop of [`inverse_dynamics`] with `qdd = None`
/// store, bit for bit. Built for AVX2 (the default, `.cargo/config.toml`) the two run as
/// one loop (`fused_sweep`): each link's pose, velocity, acceleration and body force while
/// its parent's are still in registers, about 3 % less time for a manoeuvre than the two
/// loops (docs/speed.md). Built without AVX2 the two loops run apart: there the fused loop
/// made a manoeuvre 3.5 % slower (without three-operand instructions it spills). Finish with
/// [`bias_and_external_forces`].
pub fn kinematics_and_inertial_forces(
    model: &Model,
    ws: &mut Workspace,
    q: &[f64],
    qd: &[f64],
    gravity: bool,
) {
    if cfg!(target_feature = "avx2") {
        fused_sweep(model, ws, q, qd, gravity);
    } else {
        forward_kinematics(model, ws, q, qd);
        inertial_forces(model, ws, qd, None, gravity);
    }
}

/// [`forward_kinematics`] and [`inertial_forces`] (with q̈ = 0) as one loop over the links.
pub(crate) fn fused_sweep(model: &Model, ws: &mut Workspace, q: &[f64], qd: &[f64], gravity: bool) {
    assert_eq!(q.len(), model.dof(), "q has the wrong length");
    assert_eq!(qd.len(), model.dof(), "q̇ has the wrong length");
    let base = base_acceleration(model, gravity);
    let root = (Matrix3::identity(), Vector3::zeros(), Motion::zero());
    let (mut prev, mut prev_acc) = (root, base);
    for (i, link) in model.links.iter().enumerate() {
        let (parent, parent_acc) = match link.parent {
            Some(p) if p + 1 == i => (prev, prev_acc),
            Some(p) => (
                (ws.rotation[p], ws.position[p], ws.velocity[p]),
                ws.acceleration[p],
            ),
            None => (root, base),
        };
        let k = link_kinematics(link, ws, i, &parent, q, qd);
        let a = velocity_product_acceleration(
            &parent_acc,
            &k.velocity,
            &k.joint_velocity,
            link.kind.is_revolute(),
        );
        ws.rotation[i] = k.rotation;
        ws.position[i] = k.position;
        ws.subspace[i] = k.subspace;
        ws.velocity[i] = k.velocity;
        ws.acceleration[i] = a;
        ws.force[i] = match &link.inertia {
            Some(b) if !ws.massless[i] => body_force(b, &k.rotation, &k.position, &k.velocity, &a),
            _ => Force::zero(),
        };
        prev = (k.rotation, k.position, k.velocity);
        prev_acc = a;
    }
}

/// The backward sweeps of Newton–Euler (the bias into `ws.bias`, from the forces of
/// [`kinematics_and_inertial_forces`]) and of [`add_external_forces`] (Q += Jᵀ F of
/// `ws.external`, into `q_gen`) in one pass, with the same arithmetic as the two apart.
/// Leaves the subtree sums in `ws.force` and `ws.external`.
pub fn bias_and_external_forces(model: &Model, ws: &mut Workspace, q_gen: &mut [f64]) {
    for i in (0..model.links.len()).rev() {
        let link = &model.links[i];
        let c = link.coordinate;
        let s = ws.subspace[i];
        let (f, e) = (ws.force[i], ws.external[i]);
        ws.bias[c] = s.dot(&f);
        q_gen[c] += s.dot(&e);
        if let Some(p) = link.parent {
            ws.force[p] += f;
            ws.external[p] += e;
        }
    }
}

/// One link's frame, joint subspace S, joint velocity S q̇ and spatial velocity.
struct LinkKinematics {
    rotation: Matrix3<f64>,
    position: Vector3<f64>,
    subspace: Motion,
    joint_velocity: Motion,
    velocity: Motion,
}

/// [`LinkKinematics`] of link `i` from its parent's (rotation, origin, velocity).
#[inline(always)]
fn link_kinematics(
    link: &Link,
    ws: &Workspace,
    i: usize,
    (pr, pp, pv): &(Matrix3<f64>, Vector3<f64>, Motion),
    q: &[f64],
    qd: &[f64],
) -> LinkKinematics {
    let r_place = if ws.unrotated[i] {
        *pr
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
    let (qi, qdi) = (q[link.coordinate], qd[link.coordinate]);
    if link.kind.is_revolute() {
        let subspace = Motion {
            w: axis,
            v: origin.cross(&axis),
        };
        let rotation = if ws.spin_left_out[i] {
            r_place
        } else {
            times_axis_rotation(&r_place, k, qi)
        };
        let joint_velocity = Motion {
            w: subspace.w * qdi,
            v: subspace.v * qdi,
        };
        LinkKinematics {
            rotation,
            position: origin,
            subspace,
            joint_velocity,
            velocity: Motion {
                w: pv.w + joint_velocity.w,
                v: pv.v + joint_velocity.v,
            },
        }
    } else {
        // A translation: S = (0, axis), so S q̇ has no angular part and the link turns with
        // its parent (the zero products a general joint would add are left out).
        let joint_velocity = Motion {
            w: Vector3::zeros(),
            v: axis * qdi,
        };
        LinkKinematics {
            rotation: r_place,
            position: origin + axis * qi,
            subspace: Motion {
                w: Vector3::zeros(),
                v: axis,
            },
            joint_velocity,
            velocity: Motion {
                w: pv.w,
                v: pv.v + joint_velocity.v,
            },
        }
    }
}

/// A link's acceleration with q̈ = 0: its parent's plus the velocity product v × S q̇ of its
/// spatial velocity `velocity` and joint velocity `joint_velocity` = S q̇ (for a translation
/// S q̇ has no angular part: (0, ω × S q̇), the zero products left out).
#[inline(always)]
fn velocity_product_acceleration(
    parent: &Motion,
    velocity: &Motion,
    joint_velocity: &Motion,
    revolute: bool,
) -> Motion {
    if revolute {
        parent.add_scaled(&velocity.cross_motion(joint_velocity), 1.0)
    } else {
        Motion {
            w: parent.w,
            v: parent.v + velocity.w.cross(&joint_velocity.v),
        }
    }
}

/// The acceleration of the world frame that Newton–Euler starts from: gravity as an upward
/// acceleration of the ground, or zero.
fn base_acceleration(model: &Model, gravity: bool) -> Motion {
    Motion {
        w: Vector3::zeros(),
        v: if gravity {
            Vector3::new(0.0, 0.0, model.gravity)
        } else {
            Vector3::zeros()
        },
    }
}

/// `r · R_k(q)`, the rotation `r` followed by the elementary rotation about its local axis
/// `k` (0 = x, 1 = y, 2 = z; [`crate::model::JointKind::rotation`]), by columns: the axis
/// column stays, the other two turn in their plane.
#[inline(always)]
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
    inertial_forces(model, ws, qd, qdd, gravity);
    for i in (0..model.links.len()).rev() {
        let c = model.links[i].coordinate;
        ws.bias[c] = ws.subspace[i].dot(&ws.force[i]);
        if let Some(p) = model.links[i].parent {
            let f = ws.force[i];
            ws.force[p] += f;
        }
    }
}

/// Newton–Euler's forward sweep: each link's acceleration and the spatial force its body
/// needs for it, into `ws.acceleration` and `ws.force`. Needs [`forward_kinematics`].
pub(crate) fn inertial_forces(
    model: &Model,
    ws: &mut Workspace,
    qd: &[f64],
    qdd: Option<&[f64]>,
    gravity: bool,
) {
    let base = base_acceleration(model, gravity);
    for (i, link) in model.links.iter().enumerate() {
        let c = link.coordinate;
        let parent_acc = link.parent.map_or(base, |p| ws.acceleration[p]);
        let sqd = Motion {
            w: ws.subspace[i].w * qd[c],
            v: ws.subspace[i].v * qd[c],
        };
        let revolute = link.kind.is_revolute();
        let mut a = velocity_product_acceleration(&parent_acc, &ws.velocity[i], &sqd, revolute);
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
}

/// The spatial force I·a + v ×* I·v that a body of inertia `b` (in its link frame, at pose
/// `r`, `p`) needs for spatial velocity `v` and acceleration `a`, by Newton and Euler at its
/// centre of mass c: F = m c̈ with c̈ = a_O + α × c + ω × (v_O + ω × c), N_c = R (I_b α_b +
/// ω_b × I_b ω_b) in body axes (ω_b = Rᵀ ω, α_b = Rᵀ α), and the moment about the origin
/// N_c + c × F. The same force as the world-frame inertia gives, without forming R I_b Rᵀ
/// and the parallel-axis term (the check is the trace formulation, `tests/dynamics.rs`).
#[inline(always)]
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
        let revolute = link.kind.is_revolute();
        ws.acceleration[i] =
            velocity_product_acceleration(&parent_acc, &ws.velocity[i], &sqd, revolute)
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

#[cfg(test)]
mod tests {
    use super::*;

    /// The fused loop and the two loops store the same kinematics, accelerations and body
    /// forces bit for bit, whichever of them the build uses (a state with every coordinate
    /// and rate non-zero, the wheels' spins left out as in the simulation).
    #[test]
    fn the_fused_sweep_is_the_two_loops_bit_for_bit() {
        let model = Model::default_vehicle();
        let n = model.dof();
        let q: Vec<f64> = (0..n).map(|i| 0.1 * (1.0 + i as f64).sin()).collect();
        let qd: Vec<f64> = (0..n).map(|i| 2.0 * (1.3 * i as f64).cos()).collect();
        let mut fused = Workspace::new(&model).with_symmetric_spins(&model);
        let mut apart = fused.clone();
        fused_sweep(&model, &mut fused, &q, &qd, true);
        forward_kinematics(&model, &mut apart, &q, &qd);
        inertial_forces(&model, &mut apart, &qd, None, true);
        let bits = |ws: &Workspace| -> Vec<u64> {
            let mut v: Vec<f64> = Vec::new();
            for i in 0..model.links.len() {
                v.extend(ws.rotation[i].iter().chain(ws.position[i].iter()));
                for m in [ws.subspace[i], ws.velocity[i], ws.acceleration[i]] {
                    v.extend(m.w.iter().chain(m.v.iter()));
                }
                v.extend(ws.force[i].n.iter().chain(ws.force[i].f.iter()));
            }
            v.into_iter().map(|x| x.to_bits()).collect()
        };
        assert_eq!(bits(&fused), bits(&apart));
    }
}
