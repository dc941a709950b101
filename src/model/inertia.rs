//! Rigid-body inertia: mass, centre of mass and inertia tensor about the centre of mass; the
//! paper's pseudo-inertia matrix H = ∫ r̃ r̃ᵀ dm (docs/design.md#1-multibody-formalism) and the
//! combination of rigidly attached bodies.

use nalgebra::{Matrix3, Matrix4, SymmetricEigen, Vector3};

/// Inertia of one rigid body in its own frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BodyInertia {
    /// Mass, kg.
    pub mass: f64,
    /// Centre of mass in the body frame, m.
    pub com: Vector3<f64>,
    /// Inertia tensor about the centre of mass, body axes, kg·m².
    pub inertia: Matrix3<f64>,
}

impl BodyInertia {
    /// No mass.
    pub fn zero() -> Self {
        Self {
            mass: 0.0,
            com: Vector3::zeros(),
            inertia: Matrix3::zeros(),
        }
    }

    /// The pseudo-inertia matrix H = [[J, m c], [m cᵀ, m]], J = ½ tr(I_C)·1 − I_C + m c cᵀ.
    pub fn pseudo_inertia(&self) -> Matrix4<f64> {
        let m = self.mass;
        let c = self.com;
        let j = Matrix3::identity() * (0.5 * self.inertia.trace()) - self.inertia
            + c * c.transpose() * m;
        let mut h = Matrix4::zeros();
        h.fixed_view_mut::<3, 3>(0, 0).copy_from(&j);
        h.fixed_view_mut::<3, 1>(0, 3).copy_from(&(c * m));
        h.fixed_view_mut::<1, 3>(3, 0)
            .copy_from(&(c * m).transpose());
        h[(3, 3)] = m;
        h
    }

    /// The same body seen from a frame in which its own frame has rotation `r` and origin `p`.
    pub fn transformed(&self, r: &Matrix3<f64>, p: &Vector3<f64>) -> Self {
        Self {
            mass: self.mass,
            com: r * self.com + p,
            inertia: r * self.inertia * r.transpose(),
        }
    }

    /// The combined inertia of two bodies expressed in the same frame (parallel-axis theorem).
    pub fn combined(&self, other: &Self) -> Self {
        let m = self.mass + other.mass;
        if m == 0.0 {
            return Self::zero();
        }
        let com = (self.com * self.mass + other.com * other.mass) / m;
        let shift = |b: &Self| {
            let d = b.com - com;
            (Matrix3::identity() * d.dot(&d) - d * d.transpose()) * b.mass
        };
        Self {
            mass: m,
            com,
            inertia: self.inertia + shift(self) + other.inertia + shift(other),
        }
    }

    /// Checks a physical inertia: symmetric, positive definite, principal moments obeying
    /// the triangle inequality. Returns the reason when it fails.
    pub fn check_physical(inertia: &Matrix3<f64>) -> Result<(), String> {
        if (inertia - inertia.transpose()).norm() > 1e-9 * inertia.norm().max(1.0) {
            return Err("inertia tensor is not symmetric".into());
        }
        let eig = SymmetricEigen::new(*inertia).eigenvalues;
        if eig.iter().any(|&e| e <= 0.0) {
            return Err(format!(
                "inertia tensor is not positive definite (principal moments {:.4}, {:.4}, {:.4})",
                eig[0], eig[1], eig[2]
            ));
        }
        let tol = 1e-12 * eig.sum();
        for k in 0..3 {
            let (a, b, c) = (eig[k], eig[(k + 1) % 3], eig[(k + 2) % 3]);
            if a + b < c - tol {
                return Err(format!(
                    "principal moments {a:.4} + {b:.4} < {c:.4} break the triangle inequality"
                ));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pseudo_inertia_of_point_masses_matches_its_definition() {
        // Two point masses: H = Σ m r̃ r̃ᵀ exactly.
        let pts = [
            (2.0, Vector3::new(1.0, 0.5, -0.3)),
            (3.0, Vector3::new(-0.2, 0.4, 0.9)),
        ];
        let mut h_ref = Matrix4::zeros();
        let mut body = BodyInertia::zero();
        for (m, r) in pts {
            let rt = nalgebra::Vector4::new(r.x, r.y, r.z, 1.0);
            h_ref += rt * rt.transpose() * m;
            body = body.combined(&BodyInertia {
                mass: m,
                com: r,
                inertia: Matrix3::zeros(),
            });
        }
        assert!((body.pseudo_inertia() - h_ref).norm() < 1e-12);
    }

    #[test]
    fn rejects_unphysical_inertia() {
        assert!(
            BodyInertia::check_physical(&Matrix3::from_diagonal(&Vector3::new(1.0, 2.0, 2.5)))
                .is_ok()
        );
        assert!(
            BodyInertia::check_physical(&Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, 3.0)))
                .is_err()
        );
        assert!(
            BodyInertia::check_physical(&Matrix3::from_diagonal(&Vector3::new(1.0, -1.0, 1.0)))
                .is_err()
        );
    }
}
