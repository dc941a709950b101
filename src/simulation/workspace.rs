//! Preallocated per-link buffers for the recursive algorithms (Pinocchio's `Data`): built
//! once from a model, reused by every call, so the hot loop allocates nothing.

use nalgebra::{DMatrix, DVector, Matrix3, Vector3};

use super::spatial::{Force, Motion, SpatialInertia};
use crate::model::Model;

/// Scratch space for the recursive dynamics of one model.
#[derive(Clone, Debug)]
pub struct Workspace {
    /// World rotation of each link frame.
    pub rotation: Vec<Matrix3<f64>>,
    /// World origin of each link frame.
    pub position: Vec<Vector3<f64>>,
    /// Joint motion subspace of each link in the world frame.
    pub subspace: Vec<Motion>,
    /// Spatial velocity of each link.
    pub velocity: Vec<Motion>,
    /// Spatial acceleration of each link.
    pub acceleration: Vec<Motion>,
    /// Spatial force transmitted by each link's joint.
    pub force: Vec<Force>,
    /// External spatial force on each link (about the world origin), accumulated by the force
    /// elements and turned into generalized forces by
    /// [`super::recursive::add_external_forces`].
    pub external: Vec<Force>,
    /// Each link's own spatial inertia in the world.
    pub inertia: Vec<SpatialInertia>,
    /// Composite (subtree) inertias.
    pub composite: Vec<SpatialInertia>,
    /// Joint-space mass matrix A(q).
    pub mass_matrix: DMatrix<f64>,
    /// Velocity and gravity terms: A q̈ + bias = Q.
    pub bias: DVector<f64>,
}

impl Workspace {
    /// Buffers sized for `model`.
    pub fn new(model: &Model) -> Self {
        let nl = model.links.len();
        let n = model.dof();
        Self {
            rotation: vec![Matrix3::identity(); nl],
            position: vec![Vector3::zeros(); nl],
            subspace: vec![Motion::zero(); nl],
            velocity: vec![Motion::zero(); nl],
            acceleration: vec![Motion::zero(); nl],
            force: vec![Force::zero(); nl],
            external: vec![Force::zero(); nl],
            inertia: vec![SpatialInertia::default(); nl],
            composite: vec![SpatialInertia::default(); nl],
            mass_matrix: DMatrix::zeros(n, n),
            bias: DVector::zeros(n),
        }
    }
}
