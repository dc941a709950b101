//! Elementary joints (docs/design.md#1-multibody-formalism): translation along or rotation about a
//! local x, y or z axis, and their 4×4 homogeneous transformations and derivatives (paper eq. 10).

use nalgebra::{Matrix3, Matrix4, Vector3};
use serde::{Deserialize, Serialize};
use std::fmt;
use std::str::FromStr;

/// One elementary joint: one generalized coordinate.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum JointKind {
    /// Translation along local x.
    Tx,
    /// Translation along local y.
    Ty,
    /// Translation along local z.
    Tz,
    /// Rotation about local x.
    Rx,
    /// Rotation about local y.
    Ry,
    /// Rotation about local z.
    Rz,
}

impl FromStr for JointKind {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Ok(match s {
            "Tx" => JointKind::Tx,
            "Ty" => JointKind::Ty,
            "Tz" => JointKind::Tz,
            "Rx" => JointKind::Rx,
            "Ry" => JointKind::Ry,
            "Rz" => JointKind::Rz,
            _ => {
                return Err(format!(
                    "unknown joint kind '{s}' (expected one of Tx, Ty, Tz, Rx, Ry, Rz)"
                ))
            }
        })
    }
}

impl fmt::Display for JointKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{self:?}")
    }
}

impl JointKind {
    /// Whether the joint is a rotation.
    pub fn is_revolute(self) -> bool {
        matches!(self, JointKind::Rx | JointKind::Ry | JointKind::Rz)
    }

    /// Index of the local axis (0 = x, 1 = y, 2 = z).
    pub fn axis_index(self) -> usize {
        match self {
            JointKind::Tx | JointKind::Rx => 0,
            JointKind::Ty | JointKind::Ry => 1,
            JointKind::Tz | JointKind::Rz => 2,
        }
    }

    /// The local unit axis.
    pub fn axis(self) -> Vector3<f64> {
        let mut e = Vector3::zeros();
        e[self.axis_index()] = 1.0;
        e
    }

    /// The plane (i, j) a rotation turns, ordered so that R = [[c, −s], [s, c]] in it.
    fn rotation_plane(self) -> (usize, usize) {
        match self.axis_index() {
            0 => (1, 2),
            1 => (2, 0),
            _ => (0, 1),
        }
    }

    /// Rotation part of the joint at coordinate `q` (identity for translations).
    pub fn rotation(self, q: f64) -> Matrix3<f64> {
        if !self.is_revolute() {
            return Matrix3::identity();
        }
        let (s, c) = q.sin_cos();
        match self.axis_index() {
            0 => Matrix3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c),
            1 => Matrix3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c),
            _ => Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0),
        }
    }

    /// Homogeneous transformation of the joint at `q`.
    pub fn transform(self, q: f64) -> Matrix4<f64> {
        let mut t = Matrix4::identity();
        if self.is_revolute() {
            t.fixed_view_mut::<3, 3>(0, 0).copy_from(&self.rotation(q));
        } else {
            t[(self.axis_index(), 3)] = q;
        }
        t
    }

    /// Derivative of [`Self::transform`] with respect to q (elementwise).
    pub fn transform_derivative(self, q: f64) -> Matrix4<f64> {
        let mut t = Matrix4::zeros();
        if self.is_revolute() {
            let (s, c) = q.sin_cos();
            let (i, j) = self.rotation_plane();
            // R = [[c, −s], [s, c]] in the (i, j) plane: dR/dq = [[−s, −c], [c, −s]].
            t[(i, i)] = -s;
            t[(i, j)] = -c;
            t[(j, i)] = c;
            t[(j, j)] = -s;
        } else {
            t[(self.axis_index(), 3)] = 1.0;
        }
        t
    }

    /// Second derivative of [`Self::transform`] with respect to q.
    pub fn transform_second_derivative(self, q: f64) -> Matrix4<f64> {
        let mut t = Matrix4::zeros();
        if self.is_revolute() {
            let (s, c) = q.sin_cos();
            let (i, j) = self.rotation_plane();
            t[(i, i)] = -c;
            t[(i, j)] = s;
            t[(j, i)] = -s;
            t[(j, j)] = -c;
        }
        t
    }
}

/// Rotation from roll–pitch–yaw angles (URDF convention R = Rz(yaw) Ry(pitch) Rx(roll)).
pub fn rotation_rpy(rpy: &Vector3<f64>) -> Matrix3<f64> {
    JointKind::Rz.rotation(rpy.z) * JointKind::Ry.rotation(rpy.y) * JointKind::Rx.rotation(rpy.x)
}

/// Roll–pitch–yaw angles of a rotation matrix (inverse of [`rotation_rpy`] away from gimbal lock).
pub fn rpy_of(r: &Matrix3<f64>) -> Vector3<f64> {
    let pitch = (-r[(2, 0)]).clamp(-1.0, 1.0).asin();
    let roll = r[(2, 1)].atan2(r[(2, 2)]);
    let yaw = r[(1, 0)].atan2(r[(0, 0)]);
    Vector3::new(roll, pitch, yaw)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn derivatives_match_finite_differences() {
        let h = 1e-6;
        for kind in [
            JointKind::Tx,
            JointKind::Ty,
            JointKind::Tz,
            JointKind::Rx,
            JointKind::Ry,
            JointKind::Rz,
        ] {
            let q = 0.37;
            let fd = (kind.transform(q + h) - kind.transform(q - h)) / (2.0 * h);
            assert!((fd - kind.transform_derivative(q)).norm() < 1e-8, "{kind}");
            let fd2 =
                (kind.transform_derivative(q + h) - kind.transform_derivative(q - h)) / (2.0 * h);
            assert!(
                (fd2 - kind.transform_second_derivative(q)).norm() < 1e-8,
                "{kind}"
            );
        }
    }

    #[test]
    fn rotations_are_right_handed() {
        let r = JointKind::Rz.rotation(std::f64::consts::FRAC_PI_2);
        assert!((r * Vector3::x() - Vector3::y()).norm() < 1e-12);
        let r = JointKind::Ry.rotation(std::f64::consts::FRAC_PI_2);
        assert!((r * Vector3::z() - Vector3::x()).norm() < 1e-12);
        let r = JointKind::Rx.rotation(std::f64::consts::FRAC_PI_2);
        assert!((r * Vector3::y() - Vector3::z()).norm() < 1e-12);
    }

    #[test]
    fn rpy_round_trip() {
        let rpy = Vector3::new(0.1, -0.2, 0.3);
        assert!((rpy_of(&rotation_rpy(&rpy)) - rpy).norm() < 1e-12);
    }
}
