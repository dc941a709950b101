//! The paper's formulation with homogeneous transformations (paper eq. 9–11,
//! docs/design.md#1-multibody-formalism), the reference: B^(p), ∂B/∂q_i, ∂²B/∂q_j∂q_k,
//! pseudo-inertias H, a_ij = Σ_p tr{B_i H B_jᵀ}, e_i = Σ_p Σ_j Σ_k tr{B_i H B_jkᵀ} q̇_j q̇_k and
//! ∂V/∂q_i = −Σ_p m_p g̃ᵀ B_i c̃_p. It allocates freely and costs O(n³) per body: it is a check,
//! not the fast path.

use nalgebra::{DMatrix, DVector, Matrix4, Vector4};

use crate::model::Model;

/// Mass matrix and bias (velocity + gravity terms) by the trace formulation: A q̈ + bias = Q.
pub fn trace_dynamics(model: &Model, q: &[f64], qd: &[f64]) -> (DMatrix<f64>, DVector<f64>) {
    let n = model.dof();
    assert_eq!(q.len(), n, "q has the wrong length");
    assert_eq!(qd.len(), n, "q̇ has the wrong length");
    let mut a = DMatrix::zeros(n, n);
    let mut bias = DVector::zeros(n);
    let g = Vector4::new(0.0, 0.0, -model.gravity, 0.0);
    for (l, link) in model.links.iter().enumerate() {
        let Some(inertia) = &link.inertia else {
            continue;
        };
        let h = inertia.pseudo_inertia();
        let chain = chain_to_root(model, l);
        let b_first = first_derivatives(model, &chain, q);
        let coords: Vec<usize> = chain.iter().map(|&k| model.links[k].coordinate).collect();
        for (x, bi) in b_first.iter().enumerate() {
            let bih = bi * h;
            for (y, bj) in b_first.iter().enumerate() {
                a[(coords[x], coords[y])] += (bih * bj.transpose()).trace();
            }
            let mut e = 0.0;
            for y in 0..chain.len() {
                for z in 0..chain.len() {
                    let bjk = second_derivative(model, &chain, q, y, z);
                    e += (bih * bjk.transpose()).trace() * qd[coords[y]] * qd[coords[z]];
                }
            }
            let gravity = -(g.transpose() * bi * h.column(3))[(0, 0)];
            bias[coords[x]] += e + gravity;
        }
    }
    (a, bias)
}

/// Links from the root down to `link` (inclusive).
fn chain_to_root(model: &Model, link: usize) -> Vec<usize> {
    let mut chain = vec![link];
    let mut l = model.links[link].parent;
    while let Some(k) = l {
        chain.push(k);
        l = model.links[k].parent;
    }
    chain.reverse();
    chain
}

/// The constant placement of a link as a homogeneous matrix.
fn placement(model: &Model, link: usize) -> Matrix4<f64> {
    let lk = &model.links[link];
    let mut p = Matrix4::identity();
    p.fixed_view_mut::<3, 3>(0, 0).copy_from(&lk.rotation);
    p.fixed_view_mut::<3, 1>(0, 3).copy_from(&lk.offset);
    p
}

/// T_k, T_k' or T_k'' of chain position k: placement times the joint transform or its derivative.
fn link_transform(model: &Model, link: usize, q: &[f64], derivative: u8) -> Matrix4<f64> {
    let lk = &model.links[link];
    let qi = q[lk.coordinate];
    let j = match derivative {
        0 => lk.kind.transform(qi),
        1 => lk.kind.transform_derivative(qi),
        _ => lk.kind.transform_second_derivative(qi),
    };
    placement(model, link) * j
}

/// B_i = T_1 … T_i' … T_m for each chain position i.
fn first_derivatives(model: &Model, chain: &[usize], q: &[f64]) -> Vec<Matrix4<f64>> {
    (0..chain.len())
        .map(|x| {
            chain
                .iter()
                .enumerate()
                .fold(Matrix4::<f64>::identity(), |acc, (k, &l)| {
                    acc * link_transform(model, l, q, u8::from(k == x))
                })
        })
        .collect()
}

/// B_jk = ∂²B/∂q_j∂q_k for chain positions y, z.
fn second_derivative(
    model: &Model,
    chain: &[usize],
    q: &[f64],
    y: usize,
    z: usize,
) -> Matrix4<f64> {
    chain
        .iter()
        .enumerate()
        .fold(Matrix4::<f64>::identity(), |acc, (k, &l)| {
            let d = u8::from(k == y) + u8::from(k == z);
            acc * link_transform(model, l, q, d)
        })
}

/// World pose B of a body frame at q (product of the chain's homogeneous transformations).
pub fn body_pose(model: &Model, body: usize, q: &[f64]) -> Matrix4<f64> {
    let f = &model.bodies[body].frame;
    let mut local = Matrix4::identity();
    local.fixed_view_mut::<3, 3>(0, 0).copy_from(&f.rotation);
    local.fixed_view_mut::<3, 1>(0, 3).copy_from(&f.offset);
    match f.link {
        None => local,
        Some(l) => {
            let chain = chain_to_root(model, l);
            chain.iter().fold(Matrix4::<f64>::identity(), |acc, &k| {
                acc * link_transform(model, k, q, 0)
            }) * local
        }
    }
}
