//! The sparse conic pieces of the transcribed subproblem (DESIGN §8–9): the variable layout
//! and scales (controls, states, outputs), Ω2 by second-order cones as `scp_model`'s Ω2
//! program, and the sum of the k largest lobe peaks in the exact LP/SOC form of
//! `peak_model` (paper eq. 16, 17, 22), with the outputs as variables so that every row is
//! sparse.

use clarabel::solver::SupportedConeT;

use super::transcription::{Trajectory, Transcription};
use crate::optimise::peak_model::Peaks;
use crate::optimise::scp_model::Conic;

/// Variable layout and scales of one subproblem.
pub(super) struct Layout {
    pub(super) controls: usize,
    pub(super) samples: usize,
    pub(super) criterion_start: usize,
    pub(super) zero_rows: usize,
    pub(super) widths: Vec<f64>,
    pub(super) sigma_z: f64,
    pub(super) sigma_v: f64,
    pub(super) sigma_a: f64,
    pub(super) base: Vec<f64>,
}

impl Layout {
    pub(super) fn new(t: &Transcription<'_>, traj: &Trajectory) -> Layout {
        let controls = t.variables().dimension();
        let samples = traj.states.len();
        let z0 = traj.states[0][0];
        let sigma_z = traj
            .states
            .iter()
            .fold(1e-4_f64, |m, s| m.max((s[0] - z0).abs()));
        let sigma_v = traj.states.iter().fold(1e-3_f64, |m, s| m.max(s[1].abs()));
        let sigma_a = traj.signal.iter().fold(1e-9_f64, |m, a| m.max(a.abs()));
        let (lo, hi) = (t.variables().lower_bounds(), t.variables().upper_bounds());
        Layout {
            controls,
            samples,
            criterion_start: controls + 2 * (samples - 1) + samples,
            zero_rows: 2 * (samples - 1) + samples,
            widths: lo.iter().zip(hi).map(|(l, h)| h - l).collect(),
            sigma_z,
            sigma_v,
            sigma_a,
            base: traj.signal.clone(),
        }
    }

    /// Scaled state change Δs_k,i / σ_i (k ≥ 1; s_0 is fixed).
    pub(super) fn state(&self, k: usize, i: usize) -> usize {
        self.controls + 2 * (k - 1) + i
    }

    /// Scaled output a_k / σ_a.
    pub(super) fn output(&self, k: usize) -> usize {
        self.controls + 2 * (self.samples - 1) + k
    }
}

/// Ω2 as Σ w̃ v² / S̃0 with v_k ≥ ỹ_k² (the cones of `scp_model`'s Ω2 program).
pub(super) fn omega2_cones(conic: &mut Conic, l: &Layout, y0: &[f64], w: &[f64]) {
    let wsum: f64 = w.iter().sum::<f64>().max(f64::MIN_POSITIVE);
    let s0 = y0
        .iter()
        .zip(w)
        .map(|(y, w)| w / wsum * y.powi(4))
        .sum::<f64>()
        .max(f64::MIN_POSITIVE);
    let c = s0.sqrt();
    let v0 = conic.q.len();
    conic.q.resize(v0 + l.samples, 0.0);
    for (k, wk) in w.iter().enumerate().take(l.samples) {
        conic.p_entry(v0 + k, v0 + k, 2.0 * wk / wsum / s0);
    }
    for k in 0..l.samples {
        conic.row([(v0 + k, -1.0)], c);
        conic.row([(v0 + k, -1.0)], -c);
        conic.row([(l.output(k), -2.0 * c.sqrt())], 0.0);
        conic.cones.push(SupportedConeT::SecondOrderConeT(3));
    }
}

/// Σ of the `count` largest lobe peaks of ỹ (squared: of their squares) with `weight`, in
/// the exact LP/SOC form of `peak_model` (top_k(q) = min k·u + Σ s_l, s_l ≥ q_l − u, s ≥ 0)
/// with the outputs as variables, so every row is sparse. Pushes the nonnegative cone.
pub(super) fn top_sum_rows(
    conic: &mut Conic,
    nonneg: &mut usize,
    l: &Layout,
    (lb, count): (&[std::ops::Range<usize>], usize),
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
                let row = std::iter::once((l.output(j), sign)).chain(peak.iter().copied());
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
