//! Preallocated per-link buffers for the recursive algorithms (Pinocchio's `Data`): built
//! once from a model, reused by every call, so the hot loop allocates nothing. It also keeps
//! a few facts about the model's links that the hot loop would otherwise recompute (which
//! links carry no mass, which placements are pure translations).

use nalgebra::{DMatrix, DVector, Matrix3, Vector3};

use super::linalg::TreeSparsity;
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
    /// Joint-space mass matrix A(q) (coordinate order), filled by
    /// [`super::recursive::mass_matrix`].
    pub mass_matrix: DMatrix<f64>,
    /// The links' tree: each link's ancestors, nearest first.
    pub tree: TreeSparsity,
    /// A(q) packed in link order ([`super::recursive::mass_matrix_packed`]): the diagonal
    /// entry of each link's coordinate.
    pub mass_diag: Vec<f64>,
    /// A(q) packed in link order: per link ([`TreeSparsity::row`]), its entries with the
    /// coordinates of its ancestors; every other entry of A is structurally zero.
    pub mass_lower: Vec<f64>,
    /// Velocity and gravity terms: A q̈ + bias = Q.
    pub bias: DVector<f64>,
    /// Whether each link carries no mass (an intermediate link of a multi-coordinate joint):
    /// its inertia stays zero and the algorithms skip its inertia terms.
    pub(crate) massless: Vec<bool>,
    /// Whether each link's placement rotation is the identity (the default vehicle's are).
    pub(crate) unrotated: Vec<bool>,
    /// Whether each link's frame leaves its own joint rotation out
    /// ([`Self::with_symmetric_spins`]; none by default).
    pub(crate) spin_left_out: Vec<bool>,
}

impl Workspace {
    /// Buffers sized for `model`.
    pub fn new(model: &Model) -> Self {
        let nl = model.links.len();
        let n = model.dof();
        let massless = model
            .links
            .iter()
            .map(|l| {
                l.inertia
                    .as_ref()
                    .is_none_or(|b| b.mass == 0.0 && b.inertia == Matrix3::zeros())
            })
            .collect();
        let unrotated = model
            .links
            .iter()
            .map(|l| l.rotation == Matrix3::identity())
            .collect();
        let parents: Vec<Option<usize>> = model.links.iter().map(|l| l.parent).collect();
        let tree = TreeSparsity::from_parents(&parents);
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
            mass_diag: vec![0.0; nl],
            mass_lower: vec![0.0; tree.entries()],
            tree,
            bias: DVector::zeros(n),
            massless,
            unrotated,
            spin_left_out: vec![false; nl],
        }
    }

    /// The same, with the frames of the model's spin-symmetric links
    /// ([`Model::spin_symmetric_links`]: the truck's wheels) left without their own spin
    /// rotation: every quantity the vehicle's equations use (the wheel centre and spin axis,
    /// its world-frame inertia, velocities, forces, A and the bias) is unchanged but for
    /// rounding, and the kinematics save a sine and cosine of a growing angle per wheel.
    /// `ws.rotation` of such a link is then not the wheel body's orientation.
    pub fn with_symmetric_spins(mut self, model: &Model) -> Self {
        self.spin_left_out = model.spin_symmetric_links();
        self
    }
}
