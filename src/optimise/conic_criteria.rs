//! The criteria's exact convex forms, one home for both SCPs (`optimise::scp` on the dense
//! condensed signal ỹ = (a + JΔ)/σ, and the transcribed optimal-control problem of
//! `control::ocp` with the signal as variables ỹ_k, one per sample): Ω2 by second-order
//! cones, and the sum of the k largest lobe peaks (Ω1's squared, Ω_ref's plain) in the exact
//! LP/SOC form of [`peak_model`] (the extrema terms of the paper's eq. 16, 17 and 22).
//!
//! Each form takes the signal as a [`Signal`]: the row of f·ỹ_k as sparse coefficients on
//! the program's variables and a constant, so the same rows serve both layouts.
//!
//! [`peak_model`]: super::peak_model

use clarabel::solver::SupportedConeT;

use super::scp_model::Conic;

/// The scaled signal ỹ_k as affine rows: `row(k, f)` gives f·ỹ_k = Σ e_i x_i + r as
/// ((i, e_i) without zeros, r).
pub(crate) type Signal<'s> = &'s dyn Fn(usize, f64) -> (Vec<(usize, f64)>, f64);

/// Ω2 as Σ w̃ v² / S̃0 with v_k ≥ ỹ_k², each the cone (v_k + c, v_k − c, 2√c ỹ_k) ∈ SOC(3)
/// with c = √S̃0 (the size of a typical ỹ², S̃0 = Σ w̃ ỹ⁴ at Δ = 0, so the cone's entries
/// are of one magnitude). The v_k are the variables from `v0` (already in `conic.q`); the
/// objective's P entries and the cones' rows are added (the cones pushed).
pub(crate) fn omega2_cones(conic: &mut Conic, v0: usize, w: &[f64], s0: f64, signal: Signal<'_>) {
    let wsum: f64 = w.iter().sum::<f64>().max(f64::MIN_POSITIVE);
    for (k, wk) in w.iter().enumerate() {
        conic.p_entry(v0 + k, v0 + k, 2.0 * wk / wsum / s0);
    }
    let c = s0.sqrt();
    for k in 0..w.len() {
        conic.row([(v0 + k, -1.0)], c);
        conic.row([(v0 + k, -1.0)], -c);
        let (entries, r) = signal(k, 2.0 * c.sqrt());
        conic.row(entries.into_iter().map(|(i, e)| (i, -e)), r);
        conic.cones.push(SupportedConeT::SecondOrderConeT(3));
    }
}

/// S̃0 = Σ w̃ ỹ⁴ of the base signal ỹ0 (kept away from zero).
pub(crate) fn omega2_scale(y0: impl Iterator<Item = f64>, w: &[f64]) -> f64 {
    let wsum: f64 = w.iter().sum::<f64>().max(f64::MIN_POSITIVE);
    y0.zip(w)
        .map(|(y, w)| w / wsum * y.powi(4))
        .sum::<f64>()
        .max(f64::MIN_POSITIVE)
}

/// Σ of the `count` largest lobe peaks of ỹ (`squared`: of their squares) with `weight`, in
/// the exact form top_k(q) = min k·u + Σ s_l, s_l ≥ q_l − u, s ≥ 0 (Ogryczak & Tamir 2003):
/// s_l + u ≥ ±ỹ_j for every sample j of lobe l (plain), or p_l ≥ ±ỹ_j and p_l² ≤ s_l + u as
/// the cone (s + u + c, s + u − c, 2√c p) ∈ SOC(3) with `c` the typical p̃² (squared).
///
/// `lobes`: the sample indices of each lobe that enters (empty when no peak counts). New
/// variables: u, then s_l per lobe, then (squared) p_l per lobe. Adds the nonnegative rows
/// to `nonneg` and returns the second-order cones to append after the nonnegative cone.
pub(crate) fn top_sum(
    conic: &mut Conic,
    nonneg: &mut usize,
    (lobes, count): (&[Vec<usize>], usize),
    signal: Signal<'_>,
    (squared, weight, c): (bool, f64, f64),
) -> Vec<SupportedConeT<f64>> {
    let nl = lobes.len();
    let u = conic.q.len();
    let s0 = u + 1;
    let p0 = s0 + nl;
    conic.q.resize(p0 + if squared { nl } else { 0 }, 0.0);
    conic.q[u] = weight * count.min(nl) as f64;
    for (l, samples) in lobes.iter().enumerate() {
        conic.q[s0 + l] = weight;
        conic.row([(s0 + l, -1.0)], 0.0);
        // The peak variable: p_l (squared) or s_l + u (plain).
        let peak: Vec<(usize, f64)> = if squared {
            vec![(p0 + l, -1.0)]
        } else {
            vec![(s0 + l, -1.0), (u, -1.0)]
        };
        for &j in samples {
            for sign in [1.0, -1.0] {
                let (entries, r) = signal(j, sign);
                // 0 − r: −r, with +0 for a zero constant.
                conic.row(entries.into_iter().chain(peak.iter().copied()), 0.0 - r);
            }
        }
        *nonneg += 1 + 2 * samples.len();
    }
    let mut cones = Vec::new();
    if squared {
        for l in 0..nl {
            conic.row([(s0 + l, -1.0), (u, -1.0)], c);
            conic.row([(s0 + l, -1.0), (u, -1.0)], -c);
            conic.row([(p0 + l, -2.0 * c.sqrt())], 0.0);
            cones.push(SupportedConeT::SecondOrderConeT(3));
        }
    }
    cones
}
