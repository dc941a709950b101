//! The composite-rigid-body algorithm (docs/design.md#1-multibody-formalism, the fast path): the
//! mass matrix A(q) from the link poses and joint subspaces of
//! [`super::recursive::forward_kinematics`], dense or packed over the tree.

use super::spatial::SpatialInertia;
use super::workspace::Workspace;
use crate::model::Model;

/// Mass matrix A(q) by the composite-rigid-body algorithm into `ws.mass_matrix`; needs
/// [`super::recursive::forward_kinematics`]. Only the entries of related coordinates (one an ancestor of the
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
/// [`super::linalg::ltdl_solve_in_place`]); needs [`super::recursive::forward_kinematics`].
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

/// Each link's spatial inertia in the world (`ws.inertia`) from the poses of
/// [`super::recursive::forward_kinematics`]; massless links keep the zero inertia.
fn world_inertias(model: &Model, ws: &mut Workspace) {
    for (i, link) in model.links.iter().enumerate() {
        if !ws.massless[i] {
            if let Some(b) = &link.inertia {
                ws.inertia[i] = SpatialInertia::from_body(b, &ws.rotation[i], &ws.position[i]);
            }
        }
    }
}
