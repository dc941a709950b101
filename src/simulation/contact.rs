//! Tyre–road contact point: the point of the road section in the wheel plane closest to the
//! wheel centre (DESIGN §4), so that a tyre meets a sharp obstacle with its front.
//!
//! The section is the vertical plane through the wheel centre along the wheel's horizontal
//! forward direction f = (a × ẑ) / |a × ẑ| (a = spin axis); its polyline is streamed from
//! [`RoadSurface::visit_section`] over s ∈ [−R0, R0] and the closest point is found by
//! point-to-segment distance, with no allocation.

use nalgebra::{Vector2, Vector3};

use super::road::RoadSurface;

/// A tyre–road contact.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Contact {
    /// Contact point C on the road surface (world frame), m.
    pub point: Vector3<f64>,
    /// Unit normal at C, pointing from the road towards the wheel centre.
    pub normal: Vector3<f64>,
    /// Penetration δ = R0 − |centre − C| > 0, m.
    pub penetration: f64,
}

/// Closest point found so far, in section coordinates (s along f, z up).
struct Closest {
    /// Squared distance to the wheel centre.
    d2: f64,
    /// Closest point (s, z).
    at: Vector2<f64>,
    /// Tangent (s, z) of the segment it lies on (for a degenerate normal).
    tangent: Vector2<f64>,
}

impl Closest {
    /// Updates with the segment a → b, the centre being `q`.
    fn segment(&mut self, a: Vector2<f64>, b: Vector2<f64>, q: Vector2<f64>) {
        let ab = b - a;
        let len2 = ab.norm_squared();
        let t = if len2 > 0.0 {
            ((q - a).dot(&ab) / len2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let p = a + ab * t;
        let d2 = (q - p).norm_squared();
        if d2 < self.d2 {
            *self = Closest {
                d2,
                at: p,
                tangent: ab,
            };
        }
    }
}

/// The contact of a tyre of unloaded radius `r0` whose wheel centre is `wheel_centre` and
/// whose spin axis is the unit vector `spin_axis` (world frame), or `None` without
/// penetration.
///
/// Returns `None` too for unusable input: non-finite centre or axis, `r0 ≤ 0`, or a spin axis
/// (nearly) vertical, so that the wheel plane has no horizontal direction. If the centre has
/// sunk below the road surface, the normal is flipped to point up out of the road and the
/// penetration is R0 + distance, so δ stays continuous through that (diverging) state.
pub fn contact_point<R: RoadSurface + ?Sized>(
    road: &R,
    wheel_centre: &Vector3<f64>,
    spin_axis: &Vector3<f64>,
    r0: f64,
) -> Option<Contact> {
    let finite = wheel_centre
        .iter()
        .chain(spin_axis.iter())
        .all(|v| v.is_finite());
    if !(finite && r0.is_finite() && r0 > 0.0) {
        return None;
    }
    let forward = Vector2::new(spin_axis.y, -spin_axis.x); // horizontal part of a × ẑ
    let norm = forward.norm();
    if norm < 1e-9 * spin_axis.norm() || norm == 0.0 {
        return None;
    }
    let dir = forward / norm;
    let origin = Vector2::new(wheel_centre.x, wheel_centre.y);
    let q = Vector2::new(0.0, wheel_centre.z);
    let mut best = Closest {
        d2: f64::INFINITY,
        at: q,
        tangent: Vector2::x(),
    };
    let mut prev: Option<Vector2<f64>> = None;
    road.visit_section(origin, dir, -r0, r0, &mut |s, h| {
        let b = Vector2::new(s, h);
        best.segment(prev.unwrap_or(b), b, q);
        prev = Some(b);
    });
    let below = wheel_centre.z < road.height(origin.x, origin.y);
    let distance = best.d2.sqrt();
    let penetration = if below { r0 + distance } else { r0 - distance };
    if !(penetration > 0.0 && best.d2.is_finite()) {
        return None;
    }
    let n2 = section_normal(&best, q, distance, below);
    Some(Contact {
        point: Vector3::new(
            origin.x + best.at.x * dir.x,
            origin.y + best.at.x * dir.y,
            best.at.y,
        ),
        normal: Vector3::new(n2.x * dir.x, n2.x * dir.y, n2.y),
        penetration,
    })
}

/// Unit normal (s, z) at the closest point: towards the centre, or the segment's upward
/// normal when the centre lies (numerically) on the surface.
fn section_normal(best: &Closest, q: Vector2<f64>, distance: f64, below: bool) -> Vector2<f64> {
    let scale = q.y.abs().max(best.at.x.abs()).max(1.0);
    if distance > 1e-12 * scale {
        let n = (q - best.at) / distance;
        return if below { -n } else { n };
    }
    let up = Vector2::new(-best.tangent.y, best.tangent.x);
    let n = if up.y < 0.0 { -up } else { up };
    let len = n.norm();
    if len > 0.0 {
        n / len
    } else {
        Vector2::y()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::simulation::road::HeightProfile;

    fn flat() -> HeightProfile {
        HeightProfile::flat(-10.0, 10.0).unwrap()
    }

    #[test]
    fn flat_road_contact_is_under_the_centre() {
        let c = contact_point(&flat(), &Vector3::new(1.5, -0.7, 0.5), &Vector3::y(), 0.52).unwrap();
        assert!((c.point - Vector3::new(1.5, -0.7, 0.0)).norm() < 1e-15);
        assert!((c.normal - Vector3::z()).norm() < 1e-15);
        assert!((c.penetration - 0.02).abs() < 1e-15);
    }

    #[test]
    fn no_contact_above_the_road_or_for_bad_input() {
        let road = flat();
        let a = Vector3::y();
        assert!(contact_point(&road, &Vector3::new(0.0, 0.0, 0.53), &a, 0.52).is_none());
        assert!(contact_point(&road, &Vector3::new(0.0, 0.0, 0.5), &Vector3::z(), 0.52).is_none());
        assert!(contact_point(&road, &Vector3::new(f64::NAN, 0.0, 0.5), &a, 0.52).is_none());
        assert!(contact_point(&road, &Vector3::new(0.0, 0.0, 0.5), &a, -1.0).is_none());
    }

    #[test]
    fn centre_below_the_surface_keeps_penetration_continuous() {
        let road = flat();
        let a = Vector3::y();
        let above = contact_point(&road, &Vector3::new(0.0, 0.0, 1e-9), &a, 0.52).unwrap();
        let below = contact_point(&road, &Vector3::new(0.0, 0.0, -1e-9), &a, 0.52).unwrap();
        assert!((above.penetration - below.penetration).abs() < 1e-8);
        assert!(below.normal.z > 0.99 && above.normal.z > 0.99);
        let on = contact_point(&road, &Vector3::new(0.0, 0.0, 0.0), &a, 0.52).unwrap();
        assert!((on.normal - Vector3::z()).norm() < 1e-12 && on.penetration == 0.52);
    }

    #[test]
    fn yawed_wheel_uses_its_own_plane() {
        // Ramp h = 0.1 x; a wheel yawed by 90° sees a flat section along y.
        let road = HeightProfile::new(vec![-5.0, 5.0], vec![-0.5, 0.5]).unwrap();
        let c = contact_point(&road, &Vector3::new(0.0, 0.0, 0.5), &Vector3::x(), 0.52).unwrap();
        assert!(c.point.x.abs() < 1e-15 && c.point.z.abs() < 1e-15);
        assert!((c.normal - Vector3::z()).norm() < 1e-15);
    }
}
