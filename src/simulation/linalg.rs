//! Allocation-free factorisations and solves on preallocated buffers for the reduced mass
//! matrix of the constrained equations (paper eq. 12) in the hot loop: the tree-sparse LᵀDL
//! factorisation that exploits the branch-induced sparsity of a kinematic tree's mass matrix
//! (Featherstone, *Rigid Body Dynamics Algorithms*, §6.5), and the cyclic Jacobi
//! eigensolver of the small symmetric matrices of the exponential integrator's linear part.

use nalgebra::allocator::Allocator;
use nalgebra::{DMatrix, DefaultAllocator, Dim, Matrix4, OMatrix};

/// The sparsity of a mass matrix of a kinematic tree: for each index, its ancestors in a
/// parents-first numbering (every ancestor's index is smaller), nearest first. Entry (i, j)
/// of such a matrix is structurally nonzero only when one of i, j is an ancestor of the other.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct TreeSparsity {
    start: Vec<usize>,
    ancestors: Vec<usize>,
}

impl TreeSparsity {
    /// From each index's parent (`None`: a root); panics unless every parent precedes its child.
    pub fn from_parents(parents: &[Option<usize>]) -> Self {
        let mut start = vec![0];
        let mut ancestors = Vec::new();
        for (i, &p) in parents.iter().enumerate() {
            let mut a = p;
            while let Some(k) = a {
                assert!(k < i, "parent {k} of index {i} does not precede it");
                ancestors.push(k);
                a = parents[k];
            }
            start.push(ancestors.len());
        }
        Self { start, ancestors }
    }

    /// Matrix order n.
    pub fn len(&self) -> usize {
        self.start.len() - 1
    }

    /// Whether the matrix is empty.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Ancestors of `i`, nearest first.
    pub fn ancestors(&self, i: usize) -> &[usize] {
        &self.ancestors[self.row(i)]
    }

    /// Where row `i`'s off-diagonal entries lie in a packed lower triangle (one per ancestor,
    /// in [`Self::ancestors`] order).
    pub fn row(&self, i: usize) -> std::ops::Range<usize> {
        self.start[i]..self.start[i + 1]
    }

    /// Number of off-diagonal entries of the packed lower triangle.
    pub fn entries(&self) -> usize {
        self.ancestors.len()
    }
}

/// Factorises H = Lᵀ D L in place (L unit lower triangular with the tree's sparsity, no
/// fill-in; D diagonal) and solves H x = b, overwriting `b` with x (Featherstone's LTDL).
///
/// H is given packed: `diag[i]` = H_ii and `lower[k]` for k in [`TreeSparsity::row`]`(i)`
/// the entries H_ij of i's ancestors j in [`TreeSparsity::ancestors`] order. On return they
/// hold 1 / D_ii and L_ij. Since the ancestors of an ancestor of i are the tail of i's list,
/// every update is a contiguous axpy. Returns false if H is not positive definite.
/// O(Σ depth²) work, n divisions and no square roots.
pub fn ltdl_solve_in_place(
    diag: &mut [f64],
    lower: &mut [f64],
    tree: &TreeSparsity,
    b: &mut [f64],
) -> bool {
    let n = tree.len();
    assert!(
        diag.len() >= n && lower.len() >= tree.entries() && b.len() >= n,
        "ltdl_solve_in_place: buffers too small"
    );
    for k in (0..n).rev() {
        let d = diag[k];
        if d.is_nan() || d <= 0.0 {
            return false;
        }
        let inv_d = 1.0 / d;
        diag[k] = inv_d;
        let (start, end) = (tree.start[k], tree.start[k + 1]);
        // Every ancestor's row lies before row k.
        let (before, from_k) = lower.split_at_mut(start);
        let row_k = &mut from_k[..end - start];
        let ancestors = &tree.ancestors[start..end];
        for p in 0..row_k.len() {
            // H_ij −= H_ki H_kj / d for j = i and i's ancestors (row k's tail after p,
            // still unscaled, as long as row i); then L_ki = H_ki / d.
            let i = ancestors[p];
            let (hki, tail) = (row_k[p], &row_k[p + 1..]);
            let lki = hki * inv_d;
            diag[i] -= lki * hki;
            let s_i = tree.start[i];
            for (x, &y) in before[s_i..s_i + tail.len()].iter_mut().zip(tail) {
                *x -= lki * y;
            }
            row_k[p] = lki;
        }
    }
    ltdl_solve_factored(diag, lower, tree, b);
    true
}

/// Solves H x = b with the factors left by [`ltdl_solve_in_place`] (`diag` = 1 / D,
/// `lower` = L), overwriting `b` with x: Lᵀ y = b (leaves first), z = D⁻¹ y, L x = z (roots
/// first). O(Σ depth) work.
pub fn ltdl_solve_factored(diag: &[f64], lower: &[f64], tree: &TreeSparsity, b: &mut [f64]) {
    let n = tree.len();
    let (start, ancestors) = (&tree.start[..=n], &tree.ancestors[..]);
    let (diag, lower) = (&diag[..n], &lower[..ancestors.len()]);
    let b = &mut b[..n];
    for i in (0..n).rev() {
        let yi = b[i];
        let row = start[i]..start[i + 1];
        for (&j, &l) in ancestors[row.clone()].iter().zip(&lower[row]) {
            b[j] -= l * yi;
        }
    }
    for i in 0..n {
        let row = start[i]..start[i + 1];
        let mut s = b[i] * diag[i];
        for (&j, &l) in ancestors[row.clone()].iter().zip(&lower[row]) {
            s -= l * b[j];
        }
        b[i] = s;
    }
}

/// Width of [`ltdl_solve_factored_block`]'s blocks of right-hand sides.
pub const BLOCK: usize = 4;

/// Solves H X = B for a block of [`BLOCK`] right-hand sides at once with the factors left by
/// [`ltdl_solve_in_place`], overwriting `b` with X: row i of `b` holds the block's values at
/// index i, so each factor entry is read once for the whole block, and the fixed width lets
/// the compiler keep a row in vector registers. Every column gets exactly the arithmetic of
/// [`ltdl_solve_factored`] (the same result, bit for bit); unused columns may hold zeros.
pub fn ltdl_solve_factored_block(
    diag: &[f64],
    lower: &[f64],
    tree: &TreeSparsity,
    b: &mut [[f64; BLOCK]],
) {
    let n = tree.len();
    let (start, ancestors) = (&tree.start[..=n], &tree.ancestors[..]);
    let (diag, lower) = (&diag[..n], &lower[..ancestors.len()]);
    let b = &mut b[..n];
    for i in (0..n).rev() {
        let yi = b[i];
        let row = start[i]..start[i + 1];
        for (&j, &l) in ancestors[row.clone()].iter().zip(&lower[row]) {
            for (x, &y) in b[j].iter_mut().zip(&yi) {
                *x -= l * y;
            }
        }
    }
    for i in 0..n {
        let row = start[i]..start[i + 1];
        let mut s = b[i].map(|x| x * diag[i]);
        for (&j, &l) in ancestors[row.clone()].iter().zip(&lower[row]) {
            for (x, &y) in s.iter_mut().zip(&b[j]) {
                *x -= l * y;
            }
        }
        b[i] = s;
    }
}

/// Cyclic Jacobi eigendecomposition of the symmetric m × m `a` (row-major, destroyed):
/// eigenvalues into `lambda`, eigenvectors as the columns of `v`. Four tyres (the default
/// vehicle) take a fixed-size 4 × 4 path on the stack, which the compiler unrolls; other
/// counts the same algorithm on the m × m matrices `dynamic` (resized only when m changes).
/// Both give the same result, bit for bit.
pub fn jacobi_eigen(
    a: &mut [f64],
    v: &mut [f64],
    lambda: &mut [f64],
    m: usize,
    dynamic: &mut [DMatrix<f64>; 2],
) {
    if m == 4 {
        let (mut work, mut vectors) = (Matrix4::zeros(), Matrix4::zeros());
        jacobi_eigen_in(a, v, lambda, &mut work, &mut vectors);
    } else {
        let [work, vectors] = dynamic;
        if work.nrows() != m {
            *work = DMatrix::zeros(m, m);
            *vectors = DMatrix::zeros(m, m);
        }
        jacobi_eigen_in(a, v, lambda, work, vectors);
    }
}

/// [`jacobi_eigen`] with the square matrices `work` and `vectors` of its dimension as buffers.
fn jacobi_eigen_in<D: Dim>(
    a: &mut [f64],
    v: &mut [f64],
    lambda: &mut [f64],
    work: &mut OMatrix<f64, D, D>,
    vectors: &mut OMatrix<f64, D, D>,
) where
    DefaultAllocator: Allocator<D, D>,
{
    let m = work.nrows();
    for i in 0..m {
        for j in 0..m {
            work[(i, j)] = a[i * m + j];
        }
    }
    vectors.fill_with_identity();
    jacobi_sweeps(work, vectors);
    for i in 0..m {
        lambda[i] = work[(i, i)];
        for j in 0..m {
            v[i * m + j] = vectors[(i, j)];
            a[i * m + j] = work[(i, j)];
        }
    }
}

/// The Jacobi sweeps on `a` (symmetric, destroyed: diagonal on return), accumulating the
/// rotations into `v` (identity on entry): at most 20 cyclic sweeps, until the off-diagonal
/// mass is below 1e-30 of the squared trace norm.
fn jacobi_sweeps<D: Dim>(a: &mut OMatrix<f64, D, D>, v: &mut OMatrix<f64, D, D>)
where
    DefaultAllocator: Allocator<D, D>,
{
    let m = a.nrows();
    let scale: f64 = (0..m).map(|i| a[(i, i)].abs()).sum::<f64>();
    for _sweep in 0..20 {
        let mut off = 0.0;
        for i in 0..m {
            for j in i + 1..m {
                off += 2.0 * a[(i, j)] * a[(i, j)];
            }
        }
        if off.is_nan() || off <= 1e-30 * scale * scale {
            break;
        }
        for p in 0..m {
            for q in p + 1..m {
                let apq = a[(p, q)];
                if apq == 0.0 {
                    continue;
                }
                let theta = (a[(q, q)] - a[(p, p)]) / (2.0 * apq);
                let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
                let t = if theta == 0.0 { 1.0 } else { t };
                let c = 1.0 / (t * t + 1.0).sqrt();
                let s = t * c;
                for k in 0..m {
                    let (akp, akq) = (a[(k, p)], a[(k, q)]);
                    a[(k, p)] = c * akp - s * akq;
                    a[(k, q)] = s * akp + c * akq;
                }
                for k in 0..m {
                    let (apk, aqk) = (a[(p, k)], a[(q, k)]);
                    a[(p, k)] = c * apk - s * aqk;
                    a[(q, k)] = s * apk + c * aqk;
                }
                for k in 0..m {
                    let (vkp, vkq) = (v[(k, p)], v[(k, q)]);
                    v[(k, p)] = c * vkp - s * vkq;
                    v[(k, q)] = s * vkp + c * vkq;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::DVector;

    fn tree() -> Vec<Option<usize>> {
        vec![None, Some(0), Some(1), Some(1), Some(0), Some(4)]
    }

    #[test]
    fn tree_sparsity_lists_ancestors_nearest_first() {
        let t = TreeSparsity::from_parents(&tree());
        assert_eq!(t.len(), 6);
        assert_eq!(t.ancestors(0), &[] as &[usize]);
        assert_eq!(t.ancestors(2), &[1, 0]);
        assert_eq!(t.ancestors(3), &[1, 0]);
        assert_eq!(t.ancestors(5), &[4, 0]);
    }

    #[test]
    fn ltdl_solves_a_tree_sparse_spd_system_like_nalgebra() {
        let parents = tree();
        let t = TreeSparsity::from_parents(&parents);
        let n = t.len();
        // Diagonally dominant (so SPD) with the tree's pattern: zero where neither index is
        // an ancestor of the other.
        let related = |i: usize, j: usize| {
            i == j || t.ancestors(i).contains(&j) || t.ancestors(j).contains(&i)
        };
        let a = DMatrix::from_fn(n, n, |i, j| {
            if i == j {
                10.0 + i as f64
            } else if related(i, j) {
                1.0 / (1.0 + i as f64 + j as f64)
            } else {
                0.0
            }
        });
        let b = DVector::from_fn(n, |i, _| i as f64 - 2.5);
        let x_ref = a.clone().cholesky().unwrap().solve(&b);
        let mut diag: Vec<f64> = (0..n).map(|i| a[(i, i)]).collect();
        let mut lower: Vec<f64> = (0..n)
            .flat_map(|i| t.ancestors(i).iter().map(move |&j| (i, j)))
            .map(|(i, j)| a[(i, j)])
            .collect();
        assert_eq!(lower.len(), t.entries());
        let mut x = b.as_slice().to_vec();
        assert!(ltdl_solve_in_place(&mut diag, &mut lower, &t, &mut x));
        for i in 0..n {
            assert!((x[i] - x_ref[i]).abs() < 1e-14, "x[{i}]");
        }
        // A block of right-hand sides at once: each column exactly as solved alone.
        let columns: Vec<Vec<f64>> = (0..BLOCK)
            .map(|c| {
                (0..n)
                    .map(|i| (i * (c + 2)) as f64 - 1.5 * c as f64)
                    .collect()
            })
            .collect();
        let mut block = vec![[0.0; BLOCK]; n];
        for (c, col) in columns.iter().enumerate() {
            for i in 0..n {
                block[i][c] = col[i];
            }
        }
        ltdl_solve_factored_block(&diag, &lower, &t, &mut block);
        for (c, col) in columns.iter().enumerate() {
            let mut alone = col.clone();
            ltdl_solve_factored(&diag, &lower, &t, &mut alone);
            let x_ref = a
                .clone()
                .cholesky()
                .unwrap()
                .solve(&DVector::from_vec(col.clone()));
            for i in 0..n {
                assert_eq!(block[i][c], alone[i], "column {c}, entry {i}");
                assert!((alone[i] - x_ref[i]).abs() < 1e-13, "column {c}, entry {i}");
            }
        }
        let mut bad = vec![-1.0; n];
        let mut lower = vec![0.0; t.entries()];
        assert!(!ltdl_solve_in_place(
            &mut bad,
            &mut lower,
            &t,
            &mut vec![0.0; n]
        ));
    }

    #[test]
    fn jacobi_diagonalises_a_symmetric_matrix() {
        let a = [4.0, 1.0, 0.5, 1.0, 3.0, 0.2, 0.5, 0.2, 1.0];
        let (mut work, mut v, mut lambda) = (a, [0.0; 9], [0.0; 3]);
        let mut dynamic = [DMatrix::zeros(0, 0), DMatrix::zeros(0, 0)];
        jacobi_eigen(&mut work, &mut v, &mut lambda, 3, &mut dynamic);
        // A v_k = λ_k v_k for every column k.
        for k in 0..3 {
            for i in 0..3 {
                let av: f64 = (0..3).map(|j| a[i * 3 + j] * v[j * 3 + k]).sum();
                assert!((av - lambda[k] * v[i * 3 + k]).abs() < 1e-12);
            }
        }
        let trace: f64 = lambda.iter().sum();
        assert!((trace - 8.0).abs() < 1e-12);
    }

    #[test]
    fn jacobi_fixed_size_path_matches_the_dynamic_one_bit_for_bit() {
        let a = [
            5.0, 0.3, -0.2, 0.01, 0.3, 4.0, 0.5, 0.0, -0.2, 0.5, 3.0, 0.7, 0.01, 0.0, 0.7, 2.5,
        ];
        let (mut fixed, mut v_fixed, mut l_fixed) = (a, [0.0; 16], [0.0; 4]);
        let mut unused = [DMatrix::zeros(0, 0), DMatrix::zeros(0, 0)];
        jacobi_eigen(&mut fixed, &mut v_fixed, &mut l_fixed, 4, &mut unused);
        let (mut dynamic, mut v_dyn, mut l_dyn) = (a, [0.0; 16], [0.0; 4]);
        let (mut work, mut vectors) = (DMatrix::zeros(4, 4), DMatrix::zeros(4, 4));
        jacobi_eigen_in(
            &mut dynamic,
            &mut v_dyn,
            &mut l_dyn,
            &mut work,
            &mut vectors,
        );
        assert_eq!(l_fixed, l_dyn);
        assert_eq!(v_fixed, v_dyn);
        for k in 0..4 {
            for i in 0..4 {
                let av: f64 = (0..4).map(|j| a[i * 4 + j] * v_fixed[j * 4 + k]).sum();
                assert!((av - l_fixed[k] * v_fixed[i * 4 + k]).abs() < 1e-12);
            }
        }
    }
}
