//! The Fiala tyre: normal force, slips, longitudinal and lateral force, aligning and
//! rolling-resistance moments at the contact point (docs/design.md#3-tyre).
//!
//! Sign conventions: F_x acts along e_x, F_y along e_y, F_z along the contact normal n;
//! M_y is about the spin axis a and M_z about n (all at the contact point C). With
//! e_x = (a × n)/|a × n| and e_y = n × e_x, a wheel with a = +y rolling forward on flat road
//! has e_x = +x, e_y = +y and a positive spin rate ω.

use nalgebra::Vector3;

use crate::model::tyre::TyreParams;

/// Velocity floor in the slip denominators, m/s (docs/design.md#3-tyre).
pub const V_MIN: f64 = 0.1;

/// Forward speed below which rolling resistance is faded out, m/s (docs/design.md#3-tyre).
pub const ROLLING_RESISTANCE_FADE_SPEED: f64 = 0.5;

/// Contact kinematics of one tyre, all at the current state.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TyreKinematics {
    /// Penetration δ = R0 − |C − wheel centre|, m (no contact when ≤ 0).
    pub penetration: f64,
    /// Penetration rate δ̇ = −(wheel-centre velocity)·n, m/s.
    pub penetration_rate: f64,
    /// Wheel-centre velocity along e_x, V_x, m/s.
    pub vx: f64,
    /// Wheel-centre velocity along e_y, V_y, m/s.
    pub vy: f64,
    /// Absolute angular velocity of the wheel about its spin axis, ω, rad/s.
    pub omega: f64,
}

/// Tyre forces and moments at the contact point, in the tyre axes (e_x, e_y, n), with the
/// slips that produced them.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TyreForces {
    /// Longitudinal force along e_x, N.
    pub fx: f64,
    /// Lateral force along e_y, N.
    pub fy: f64,
    /// Normal force along n, N (≥ 0).
    pub fz: f64,
    /// Aligning moment about n, N·m.
    pub mz: f64,
    /// Rolling-resistance moment about the spin axis, N·m.
    pub my: f64,
    /// Longitudinal slip κ (0 without contact).
    pub slip_ratio: f64,
    /// Slip angle α, rad (0 without contact).
    pub slip_angle: f64,
}

/// Tyre axes from the unit spin axis `a` and the unit contact normal `n`:
/// e_x = (a × n)/|a × n|, e_y = n × e_x; `None` when a and n are (nearly) parallel.
pub fn tyre_axes(
    spin_axis: &Vector3<f64>,
    normal: &Vector3<f64>,
) -> Option<(Vector3<f64>, Vector3<f64>)> {
    let c = spin_axis.cross(normal);
    let len = c.norm();
    if len.is_nan() || len <= 1e-9 {
        return None;
    }
    let e_x = c / len;
    Some((e_x, normal.cross(&e_x)))
}

/// The Fiala tyre of docs/design.md#3-tyre: forces and moments for parameters `p` and kinematics
/// `k`.
///
/// All zero when δ ≤ 0; the normal force is clipped at 0, so a tyre leaving the road fast
/// never pulls. Allocates nothing.
pub fn fiala(p: &TyreParams, k: &TyreKinematics) -> TyreForces {
    let delta = k.penetration;
    if delta.is_nan() || delta <= 0.0 {
        return TyreForces::default();
    }
    let fz = (p.kz * delta + p.cz * k.penetration_rate).max(0.0);
    let v_ref = k.vx.abs().max(V_MIN);
    let v_sx = k.vx - k.omega * (p.r0 - delta);
    let kappa = -v_sx / v_ref;
    let alpha = k.vy.atan2(v_ref);
    let mut out = TyreForces {
        fz,
        slip_ratio: kappa,
        slip_angle: alpha,
        ..TyreForces::default()
    };
    // tan α = V_y / v_ref (v_ref > 0), without the round trip through tan.
    let tan_alpha = k.vy / v_ref;
    let s = (kappa * kappa + tan_alpha * tan_alpha).sqrt().min(1.0);
    let u = p.u_max - (p.u_max - p.u_min) * s;
    let ufz = u * fz;
    if ufz.is_nan() || ufz <= 0.0 {
        return out;
    }
    out.fx = longitudinal_force(p.cslip, ufz, kappa);
    (out.fy, out.mz) = lateral_force(p.calpha, p.width, ufz, alpha, tan_alpha);
    out.my = rolling_resistance(p, fz, k.vx, k.omega);
    out
}

/// ∂F_x/∂κ of the longitudinal force `f` produced (U held at its value there): CSLIP in the
/// linear range, (U F_z)² / (4 κ² CSLIP) in the sliding range, 0 without load. With
/// κ = −v_sx / max(|V_x|, v_min) it gives the tyre's longitudinal slip damping
/// ∂F_x/∂v_sx = −(∂F_x/∂κ) / max(|V_x|, v_min), the stiff wheel-spin mode's rate.
pub fn longitudinal_slip_stiffness(p: &TyreParams, f: &TyreForces) -> f64 {
    let (kappa, tan_alpha) = (f.slip_ratio, f.slip_angle.tan());
    let s = (kappa * kappa + tan_alpha * tan_alpha).sqrt().min(1.0);
    let ufz = (p.u_max - (p.u_max - p.u_min) * s) * f.fz;
    if ufz.is_nan() || ufz <= 0.0 {
        return 0.0;
    }
    if kappa.abs() < ufz / (2.0 * p.cslip) {
        p.cslip
    } else {
        ufz * ufz / (4.0 * kappa * kappa * p.cslip)
    }
}

/// F_x for slip κ, with U·F_z = `ufz` > 0.
fn longitudinal_force(cslip: f64, ufz: f64, kappa: f64) -> f64 {
    let s_star = ufz / (2.0 * cslip);
    if kappa.abs() < s_star {
        cslip * kappa
    } else {
        kappa.signum() * (ufz - ufz * ufz / (4.0 * kappa.abs() * cslip))
    }
}

/// (F_y, M_z) for slip angle α (and its tangent `tan_alpha`), with U·F_z = `ufz` > 0. The
/// sliding limit |α| ≤ α* = atan(3 U F_z / C_α) is tested on the tangents (tan is increasing
/// on (−π/2, π/2)).
fn lateral_force(calpha: f64, width: f64, ufz: f64, alpha: f64, tan_alpha: f64) -> (f64, f64) {
    let sign = if alpha == 0.0 { 0.0 } else { alpha.signum() };
    if tan_alpha.abs() <= 3.0 * ufz / calpha {
        let h = 1.0 - calpha * tan_alpha.abs() / (3.0 * ufz);
        let h3 = h * h * h;
        (
            -ufz * (1.0 - h3) * sign,
            ufz * width * (1.0 - h) * h3 * sign,
        )
    } else {
        (-ufz * sign, 0.0)
    }
}

/// M_y = −RR·F_z·R0·sgn(ω), faded in by `smoothstep(|V_x| / 0.5 m/s)`; the sign is smoothed as
/// sgn(ω)·smoothstep(|ω| / ω₀), ω₀ = 0.5 m/s / R0 (the spin rate of free rolling at the fade
/// speed). smoothstep(t) = 3t² − 2t³ on [0, 1], 1 above: both factors are C¹ and vanish at
/// rest, so the moment is C¹ in (V_x, ω) and zero at standstill.
fn rolling_resistance(p: &TyreParams, fz: f64, vx: f64, omega: f64) -> f64 {
    let fade = smoothstep(vx.abs() / ROLLING_RESISTANCE_FADE_SPEED);
    let omega0 = ROLLING_RESISTANCE_FADE_SPEED / p.r0;
    let sign = omega.signum() * smoothstep(omega.abs() / omega0);
    -p.rolling_resistance * fz * p.r0 * sign * fade
}

/// C¹ smoothstep: 0 at t ≤ 0, 3t² − 2t³ on [0, 1], 1 at t ≥ 1.
fn smoothstep(t: f64) -> f64 {
    let t = t.clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn smoothstep_is_c1() {
        assert_eq!(smoothstep(-1.0), 0.0);
        assert_eq!(smoothstep(0.5), 0.5);
        assert_eq!(smoothstep(2.0), 1.0);
        let d = |t: f64| (smoothstep(t + 1e-7) - smoothstep(t - 1e-7)) / 2e-7;
        assert!(d(0.0).abs() < 1e-6 && d(1.0).abs() < 1e-6);
    }

    #[test]
    fn axes_of_an_upright_wheel() {
        let (ex, ey) = tyre_axes(&Vector3::y(), &Vector3::z()).unwrap();
        assert!((ex - Vector3::x()).norm() < 1e-15 && (ey - Vector3::y()).norm() < 1e-15);
        assert!(tyre_axes(&Vector3::z(), &Vector3::z()).is_none());
    }

    #[test]
    fn continuity_at_the_saturation_points() {
        let (cslip, ufz) = (3.5e5, 0.9 * 2.7e4);
        let s_star = ufz / (2.0 * cslip);
        let below = longitudinal_force(cslip, ufz, s_star * (1.0 - 1e-12));
        let above = longitudinal_force(cslip, ufz, s_star);
        assert!((below - above).abs() < 1e-6 * ufz);
        let (calpha, width) = (1.3e5, 0.33);
        let a_star = (3.0 * ufz / calpha).atan();
        let lateral = |a: f64| lateral_force(calpha, width, ufz, a, a.tan());
        let (fy_in, mz_in) = lateral(a_star * (1.0 - 1e-12));
        let (fy_out, mz_out) = lateral(a_star * (1.0 + 1e-12));
        assert!((fy_in - fy_out).abs() < 1e-6 * ufz && (mz_in - mz_out).abs() < 1e-6 * ufz);
    }
}
