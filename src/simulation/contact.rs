//! Tyre–road contact point: the point of the road section in the wheel plane closest to the wheel
//! centre (docs/design.md#4-road-and-contact-point), so that a tyre meets a sharp obstacle with its
//! front.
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
    /// The piece of the road's polyline that C lies on.
    pub piece: ContactPiece,
}

/// Which piece of the road section's polyline a contact point lies on: an open segment
/// between two vertices where the slope changes (`lo < hi`: their positions along the
/// section's horizontal line, −∞ / +∞ where the segment runs out of the searched window), or
/// one such vertex (`lo == hi`). Positions are origin·f + s, so they stay put as the wheel
/// moves along f. When consecutive evaluations disagree, the contact normal turned at once
/// (segment to segment) or began to turn (segment to vertex) between them: an event that a
/// fixed-step integrator may want to resolve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactPiece {
    /// Lower end (or the vertex).
    pub lo: f64,
    /// Upper end (or the vertex).
    pub hi: f64,
}

impl Default for ContactPiece {
    /// No contact: NaN ends.
    fn default() -> Self {
        Self {
            lo: f64::NAN,
            hi: f64::NAN,
        }
    }
}

impl ContactPiece {
    /// Whether `self` and `other` are the same piece: equal ends (to 1 µm: the section's
    /// line turns a little with the wheel), both no contact, or two segments that overlap
    /// (one window may cut a segment that another sees whole).
    pub fn same(&self, other: &Self) -> bool {
        let none = |p: &Self| p.lo.is_nan();
        if none(self) || none(other) {
            return none(self) && none(other);
        }
        let eq = |a: f64, b: f64| a == b || (a - b).abs() <= 1e-6;
        (eq(self.lo, other.lo) && eq(self.hi, other.hi))
            || self.lo.max(other.lo) < self.hi.min(other.hi)
    }
}

/// Closest point found so far, in section coordinates (s along f, z up).
struct Closest {
    /// Squared distance to the wheel centre.
    d2: f64,
    /// Closest point (s, z).
    at: Vector2<f64>,
    /// Tangent (s, z) of the segment it lies on (for a degenerate normal).
    tangent: Vector2<f64>,
    /// Index of the segment's end vertex in the walk (0: the first vertex alone), its
    /// start's and end's s, and the parameter of the closest point on it (0 start, 1 end).
    index: usize,
    ends: (f64, f64),
    t: f64,
}

impl Closest {
    /// Updates with the segment a → b (ending at vertex `index` of the walk), the centre
    /// being `q`.
    fn segment(&mut self, a: Vector2<f64>, b: Vector2<f64>, q: Vector2<f64>, index: usize) {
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
                index,
                ends: (a.x, b.x),
                t,
            };
        }
    }
}

/// Height above every visited point of the section beyond which the wheel centre is taken to
/// be above the road without a lookup, m.
const BELOW_CHECK_MARGIN: f64 = 1e-6;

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
        index: 0,
        ends: (0.0, 0.0),
        t: 0.0,
    };
    let mut prev: Option<Vector2<f64>> = None;
    let (mut vertices, mut highest) = (0, f64::NEG_INFINITY);
    road.visit_section(origin, dir, -r0, r0, &mut |s, h| {
        let b = Vector2::new(s, h);
        best.segment(prev.unwrap_or(b), b, q, vertices);
        prev = Some(b);
        vertices += 1;
        highest = highest.max(h);
    });
    // The section is linear between the visited points, so a centre above all of them (with
    // 1 µm to spare for rounding) is above the road under it, without looking that up.
    let below = wheel_centre.z <= highest + BELOW_CHECK_MARGIN
        && wheel_centre.z < road.height(origin.x, origin.y);
    let distance = best.d2.sqrt();
    let penetration = if below { r0 + distance } else { r0 - distance };
    if !(penetration > 0.0 && best.d2.is_finite()) {
        return None;
    }
    let n2 = section_normal(&best, q, distance, below);
    let piece = closest_piece(&best, origin.dot(&dir), vertices);
    Some(Contact {
        point: Vector3::new(
            origin.x + best.at.x * dir.x,
            origin.y + best.at.x * dir.y,
            best.at.y,
        ),
        normal: Vector3::new(n2.x * dir.x, n2.x * dir.y, n2.y),
        penetration,
        piece,
    })
}

/// The piece of the polyline the closest point lies on; `base` = origin·f, `vertices` the
/// number the walk visited (the first and the last are the window's ends, not vertices of the
/// road).
fn closest_piece(best: &Closest, base: f64, vertices: usize) -> ContactPiece {
    let i = best.index;
    if i == 0 {
        return ContactPiece {
            lo: f64::NEG_INFINITY,
            hi: f64::INFINITY,
        };
    }
    let (a_kink, b_kink) = (i >= 2, i + 1 < vertices);
    let (a, b) = (base + best.ends.0, base + best.ends.1);
    if best.t <= 0.0 && a_kink {
        ContactPiece { lo: a, hi: a }
    } else if best.t >= 1.0 && b_kink {
        ContactPiece { lo: b, hi: b }
    } else {
        ContactPiece {
            lo: if a_kink { a } else { f64::NEG_INFINITY },
            hi: if b_kink { b } else { f64::INFINITY },
        }
    }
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
    fn the_contact_piece_names_the_segment_or_the_corner_the_tyre_touches() {
        // Flat to x = 1, a ramp up to x = 1.1 (h = 0.1), flat beyond: a 45° foot and top.
        let road =
            HeightProfile::new(vec![-10.0, 1.0, 1.1, 10.0], vec![0.0, 0.0, 0.1, 0.1]).unwrap();
        let a = Vector3::y();
        let at = |x: f64, z: f64| contact_point(&road, &Vector3::new(x, 0.0, z), &a, 0.52);
        // Far before the bump: the flat, whole in the window.
        let far = at(-3.0, 0.5).unwrap().piece;
        assert_eq!((far.lo, far.hi), (f64::NEG_INFINITY, f64::INFINITY));
        // The foot in the window, the contact still on the flat: the same piece, cut.
        let near = at(0.7, 0.5).unwrap().piece;
        assert_eq!((near.lo, near.hi), (f64::NEG_INFINITY, 1.0));
        assert!(near.same(&far));
        // On the ramp: 0.1 m out along its normal at its middle (a deep contact: a real
        // tyre jumps from the flat to the top corner, this is the geometry only).
        let ramp = at(1.05 - 0.1 / 2f64.sqrt(), 0.05 + 0.1 / 2f64.sqrt()).unwrap();
        assert!((ramp.piece.lo - 1.0).abs() < 1e-12 && (ramp.piece.hi - 1.1).abs() < 1e-12);
        assert!(!ramp.piece.same(&near));
        // Above the foot, beyond both segments' normals through the top corner: the vertex
        // (this is where a tyre arriving on the flat goes next).
        let top = at(1.0, 0.5).unwrap().piece;
        assert!((top.lo - 1.1).abs() < 1e-12 && top.lo == top.hi, "{top:?}");
        assert!(!top.same(&ramp.piece));
        // No contact is a piece of its own.
        let none = ContactPiece::default();
        assert!(none.same(&ContactPiece::default()) && !none.same(&far));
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
