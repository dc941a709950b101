//! The criteria's exact convex forms on a signal held as variables ỹ_k = a_k/σ (one per
//! sample, so that every row is sparse): Ω2 by second-order cones, and the sum of the k
//! largest lobe peaks (Ω1's squared, Ω_ref's plain) in the LP/SOC form of [`peak_model`]
//! (the extrema terms of the paper's eq. 16, 17 and 22). The transcribed optimal-control
//! problem (`control::ocp`) builds its subproblems from them.
//!
//! [`peak_model`]: super::peak_model

use std::ops::Range;

use clarabel::solver::SupportedConeT;

use super::peak_model::Peaks;
use super::scp_model::Conic;

/// Ω2 as Σ w̃ v² / S̃0 with v_k ≥ ỹ_k² (the cones of `scp_model`'s Ω2 program).
pub(crate) fn omega2_cones(
    conic: &mut Conic,
    (samples, output): (usize, impl Fn(usize) -> usize),
    y0: &[f64],
    w: &[f64],
) {
    let wsum: f64 = w.iter().sum::<f64>().max(f64::MIN_POSITIVE);
    let s0 = y0
        .iter()
        .zip(w)
        .map(|(y, w)| w / wsum * y.powi(4))
        .sum::<f64>()
        .max(f64::MIN_POSITIVE);
    let c = s0.sqrt();
    let v0 = conic.q.len();
    conic.q.resize(v0 + samples, 0.0);
    for (k, wk) in w.iter().enumerate().take(samples) {
        conic.p_entry(v0 + k, v0 + k, 2.0 * wk / wsum / s0);
    }
    for k in 0..samples {
        conic.row([(v0 + k, -1.0)], c);
        conic.row([(v0 + k, -1.0)], -c);
        conic.row([(output(k), -2.0 * c.sqrt())], 0.0);
        conic.cones.push(SupportedConeT::SecondOrderConeT(3));
    }
}

/// Σ of the `count` largest lobe peaks of ỹ (squared: of their squares) with `weight`, in
/// the exact LP/SOC form of `peak_model` (top_k(q) = min k·u + Σ s_l, s_l ≥ q_l − u, s ≥ 0)
/// with the outputs as variables, so every row is sparse. Pushes the nonnegative cone.
pub(crate) fn top_sum_rows(
    conic: &mut Conic,
    nonneg: &mut usize,
    output: impl Fn(usize) -> usize,
    (lb, count): (&[Range<usize>], usize),
    (y0, squared, weight): (&[f64], bool, f64),
) {
    let nl = if count > 0 { lb.len() } else { 0 };
    let u = conic.q.len();
    let (s0, p0) = (u + 1, u + 1 + nl);
    conic.q.resize(p0 + if squared { nl } else { 0 }, 0.0);
    conic.q[u] = weight * count.min(nl) as f64;
    for (li, r) in lb.iter().take(nl).enumerate() {
        conic.q[s0 + li] = weight;
        conic.row([(s0 + li, -1.0)], 0.0);
        let peak: Vec<(usize, f64)> = if squared {
            vec![(p0 + li, -1.0)]
        } else {
            vec![(s0 + li, -1.0), (u, -1.0)]
        };
        for j in r.clone() {
            for sign in [1.0, -1.0] {
                let row = std::iter::once((output(j), sign)).chain(peak.iter().copied());
                conic.row(row, 0.0);
            }
        }
        *nonneg += 1 + 2 * r.len();
    }
    conic.cones.push(SupportedConeT::NonnegativeConeT(*nonneg));
    if squared && nl > 0 {
        let peaks = Peaks { lobes: lb, count };
        let c = (peaks.top_sum(y0, |p| p * p) / count.max(1) as f64).max(f64::MIN_POSITIVE);
        for li in 0..nl {
            conic.row([(s0 + li, -1.0), (u, -1.0)], c);
            conic.row([(s0 + li, -1.0), (u, -1.0)], -c);
            conic.row([(p0 + li, -2.0 * c.sqrt())], 0.0);
            conic.cones.push(SupportedConeT::SecondOrderConeT(3));
        }
    }
}
