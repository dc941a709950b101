//! Spatial (6-D) motion and force vectors and rigid-body inertias, all expressed in the world
//! frame about the world origin (Featherstone's notation, angular part first).

use nalgebra::{Matrix3, Vector3};

use crate::model::BodyInertia;

/// A spatial motion vector: angular velocity ω and the velocity of the body point at the origin.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Motion {
    /// Angular part.
    pub w: Vector3<f64>,
    /// Linear part (at the world origin).
    pub v: Vector3<f64>,
}

/// A spatial force vector: moment about the world origin and force.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Force {
    /// Moment about the origin.
    pub n: Vector3<f64>,
    /// Force.
    pub f: Vector3<f64>,
}

impl Motion {
    /// Zero motion.
    pub fn zero() -> Self {
        Self::default()
    }
    /// self + k·other.
    pub fn add_scaled(&self, other: &Motion, k: f64) -> Motion {
        Motion {
            w: self.w + other.w * k,
            v: self.v + other.v * k,
        }
    }
    /// Spatial cross product for motions: self ×ₘ m.
    pub fn cross_motion(&self, m: &Motion) -> Motion {
        Motion {
            w: self.w.cross(&m.w),
            v: self.w.cross(&m.v) + self.v.cross(&m.w),
        }
    }
    /// Spatial cross product for forces: self ×* f.
    pub fn cross_force(&self, f: &Force) -> Force {
        Force {
            n: self.w.cross(&f.n) + self.v.cross(&f.f),
            f: self.w.cross(&f.f),
        }
    }
    /// Power pairing self · f.
    pub fn dot(&self, f: &Force) -> f64 {
        self.w.dot(&f.n) + self.v.dot(&f.f)
    }
    /// Velocity (or, for an acceleration, the spatial part) of the body point `p`.
    pub fn point_velocity(&self, p: &Vector3<f64>) -> Vector3<f64> {
        self.v + self.w.cross(p)
    }
}

impl Force {
    /// Zero force.
    pub fn zero() -> Self {
        Self::default()
    }
    /// The spatial force of a force `f` applied at point `p` plus a free moment `m`.
    pub fn at_point(f: &Vector3<f64>, p: &Vector3<f64>, m: &Vector3<f64>) -> Force {
        Force {
            n: p.cross(f) + m,
            f: *f,
        }
    }
}

impl std::ops::AddAssign for Force {
    fn add_assign(&mut self, o: Force) {
        self.n += o.n;
        self.f += o.f;
    }
}

/// A rigid-body spatial inertia about the world origin: mass m, first moment h = m c and
/// rotational inertia Ī about the origin.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SpatialInertia {
    /// Mass, kg.
    pub m: f64,
    /// First moment m c, kg·m.
    pub h: Vector3<f64>,
    /// Rotational inertia about the origin, kg·m².
    pub i: Matrix3<f64>,
}

impl SpatialInertia {
    /// A body inertia (in its link frame) seen in the world, given the link's pose.
    pub fn from_body(b: &BodyInertia, r: &Matrix3<f64>, p: &Vector3<f64>) -> Self {
        let c = r * b.com + p;
        let ic = r * b.inertia * r.transpose();
        let i = ic + (Matrix3::identity() * c.dot(&c) - c * c.transpose()) * b.mass;
        Self {
            m: b.mass,
            h: c * b.mass,
            i,
        }
    }
    /// Sum of two inertias.
    pub fn add(&self, o: &Self) -> Self {
        Self {
            m: self.m + o.m,
            h: self.h + o.h,
            i: self.i + o.i,
        }
    }
    /// Momentum I·v.
    pub fn apply(&self, v: &Motion) -> Force {
        Force {
            n: self.i * v.w + self.h.cross(&v.v),
            f: v.v * self.m - self.h.cross(&v.w),
        }
    }
}
