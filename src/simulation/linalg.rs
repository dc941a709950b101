//! Allocation-free dense Cholesky factorisation and solve on preallocated buffers, for the
//! reduced mass matrix of the constrained equations (paper eq. 12) in the hot loop.

use nalgebra::{DMatrix, DVector};

/// Factorises the leading `n × n` block of `a` in place (lower triangle L, A = L Lᵀ) and
/// solves A x = b for the first `n` entries of `b`, overwriting them with x.
/// Returns false if the block is not positive definite.
pub fn cholesky_solve_in_place(a: &mut DMatrix<f64>, b: &mut DVector<f64>, n: usize) -> bool {
    for j in 0..n {
        let mut d = a[(j, j)];
        for k in 0..j {
            d -= a[(j, k)] * a[(j, k)];
        }
        if d.is_nan() || d <= 0.0 {
            return false;
        }
        let d = d.sqrt();
        a[(j, j)] = d;
        for i in (j + 1)..n {
            let mut s = a[(i, j)];
            for k in 0..j {
                s -= a[(i, k)] * a[(j, k)];
            }
            a[(i, j)] = s / d;
        }
    }
    for i in 0..n {
        let mut s = b[i];
        for k in 0..i {
            s -= a[(i, k)] * b[k];
        }
        b[i] = s / a[(i, i)];
    }
    for i in (0..n).rev() {
        let mut s = b[i];
        for k in (i + 1)..n {
            s -= a[(k, i)] * b[k];
        }
        b[i] = s / a[(i, i)];
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn solves_a_spd_system_like_nalgebra() {
        let m = DMatrix::from_fn(5, 5, |i, j| 1.0 / (1.0 + i as f64 + j as f64));
        let a = &m * m.transpose() + DMatrix::identity(5, 5);
        let b = DVector::from_fn(5, |i, _| i as f64 - 1.5);
        let x_ref = a.clone().cholesky().unwrap().solve(&b);
        let (mut a2, mut b2) = (a.clone(), b.clone());
        assert!(cholesky_solve_in_place(&mut a2, &mut b2, 5));
        assert!((b2 - x_ref).norm() < 1e-12);
        let mut bad = -DMatrix::<f64>::identity(2, 2);
        assert!(!cholesky_solve_in_place(
            &mut bad,
            &mut DVector::zeros(2),
            2
        ));
    }
}
