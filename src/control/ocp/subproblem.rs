//! The sparse convex subproblem of the transcription (docs/design.md#9-optimisers): the
//! variable layout and scales (node values, commands, states, outputs), the linearised step
//! maps, outputs and actuator lag as equality rows, the box and trust region, the travel
//! bound's penalty rows, and the criterion's exact convex form on the output variables
//! (`optimise::conic_criteria`).

use std::ops::Range;

use clarabel::solver::SupportedConeT;

use super::transcription::{Linearised, Trajectory, Transcription};
use crate::objective::criteria::{lobes, mean_square, omega2};
use crate::objective::CriterionForm;
use crate::optimise::conic_criteria::{omega2_cones, omega2_scale, top_sum};
use crate::optimise::peak_model::Peaks;
use crate::optimise::scp_model::{ClarabelLimits, Conic};

/// A solved subproblem.
#[derive(Clone, Debug)]
pub struct Step {
    /// The new decision variables x + Δx (inside the box).
    pub x: Vec<f64>,
    /// The convex model's value at the step (criterion plus the travel penalty).
    pub model: f64,
    /// Whether some |Δ| reached the trust radius.
    pub at_radius: bool,
    /// Clarabel's note when not fully solved.
    pub note: Option<String>,
}

/// Variable layout and scales of one subproblem: node values, commands (lagged controls),
/// states, outputs, the travel penalty's slack, then the criterion's own variables.
pub(super) struct Layout {
    /// Node variables (2 n_d).
    pub(super) nodes: usize,
    /// Index of the first decision variable (0: the nodes; `nodes`: the commands).
    pub(super) first_decision: usize,
    /// Decision variables (the box and the trust region apply to them).
    pub(super) decisions: usize,
    pub(super) samples: usize,
    pub(super) criterion_start: usize,
    /// The travel penalty's slack t/σ_z, if the problem has a bound.
    pub(super) slack: Option<usize>,
    /// Box widths of the node variables.
    pub(super) widths: Vec<f64>,
    pub(super) sigma_z: f64,
    pub(super) sigma_v: f64,
    pub(super) sigma_a: f64,
    pub(super) base: Vec<f64>,
}

impl Layout {
    pub(super) fn new(t: &Transcription<'_>, traj: &Trajectory) -> Layout {
        let nodes = t.variables().dimension();
        let (first_decision, decisions) = match t.lag {
            None => (0, nodes),
            Some(_) => (nodes, t.dimension()),
        };
        let samples = traj.states.len();
        let z0 = traj.states[0][0];
        let sigma_z = traj
            .states
            .iter()
            .fold(1e-4_f64, |m, s| m.max((s[0] - z0).abs()));
        let sigma_v = traj.states.iter().fold(1e-3_f64, |m, s| m.max(s[1].abs()));
        let sigma_a = traj.signal.iter().fold(1e-9_f64, |m, a| m.max(a.abs()));
        let (lo, hi) = (t.variables().lower_bounds(), t.variables().upper_bounds());
        let outputs_end = first_decision + decisions + 2 * (samples - 1) + samples;
        let slack = t.travel.map(|_| outputs_end);
        Layout {
            nodes,
            first_decision,
            decisions,
            samples,
            criterion_start: outputs_end + usize::from(slack.is_some()),
            slack,
            widths: lo.iter().zip(hi).map(|(l, h)| h - l).collect(),
            sigma_z,
            sigma_v,
            sigma_a,
            base: traj.signal.clone(),
        }
    }

    /// Equality rows: the step maps and outputs, and the lag's.
    pub(super) fn zero_rows(&self) -> usize {
        2 * (self.samples - 1)
            + self.samples
            + if self.first_decision > 0 {
                self.nodes
            } else {
                0
            }
    }

    /// Scaled state change Δs_k,i / σ_i (k ≥ 1; s_0 is fixed).
    pub(super) fn state(&self, k: usize, i: usize) -> usize {
        self.first_decision + self.decisions + 2 * (k - 1) + i
    }

    /// Scaled output a_k / σ_a.
    pub(super) fn output(&self, k: usize) -> usize {
        self.first_decision + self.decisions + 2 * (self.samples - 1) + k
    }
}

impl Transcription<'_> {
    /// Solves the convex subproblem about `traj` with control radius `radius` and state
    /// radius `state_radius` (scaled units: the box width, the trajectory's largest |z − z₀|
    /// and |ż|).
    pub(crate) fn step(
        &self,
        traj: &Trajectory,
        lin: &Linearised,
        (radius, state_radius): (f64, f64),
        limits: ClarabelLimits,
    ) -> Result<Step, String> {
        let layout = Layout::new(self, traj);
        let mut conic = Conic::default();
        conic.q = vec![0.0; layout.criterion_start];
        self.dynamics_rows(&mut conic, &layout, lin);
        if let Some(lag) = &self.lag {
            lag.rows(&mut conic, layout.first_decision);
        }
        conic
            .cones
            .push(SupportedConeT::ZeroConeT(layout.zero_rows()));
        let mut nonneg = self.bound_rows(&mut conic, &layout, traj, (radius, state_radius));
        nonneg += self.travel_rows(&mut conic, &layout, traj);
        let peaks = self.criterion_rows(&mut conic, &mut nonneg, &layout, traj);
        let total = conic.q.len();
        let lean = matches!(self.form, CriterionForm::Omega2 { .. });
        let (sol, note) = conic.solve(total, limits, lean)?;
        if sol.iter().any(|v| !v.is_finite()) {
            return Err("Clarabel returned a non-finite step".into());
        }
        let (lo, hi) = (self.lower_bounds(), self.upper_bounds());
        let mut at_radius = false;
        let x = (0..layout.decisions)
            .map(|j| {
                let d = sol[layout.first_decision + j];
                at_radius |= d.abs() >= 0.999 * radius;
                (traj.x[j] + d * (hi[j] - lo[j])).clamp(lo[j], hi[j])
            })
            .collect();
        let y: Vec<f64> = (0..layout.samples)
            .map(|k| layout.sigma_a * sol[layout.output(k)])
            .collect();
        let z = |k: usize| match k {
            0 => traj.states[0][0],
            k => traj.states[k][0] + layout.sigma_z * sol[layout.state(k, 0)],
        };
        let model = self.model_value(&y, &peaks) + self.penalty(self.travel_of(&traj.states, z));
        Ok(Step {
            x,
            model,
            at_radius,
            note,
        })
    }

    /// The convex model of the criterion at the linearised signal y (lobes of the base).
    fn model_value(&self, y: &[f64], peaks: &(Vec<Range<usize>>, usize)) -> f64 {
        let p = Peaks {
            lobes: &peaks.0,
            count: peaks.1,
        };
        let w = self.scoring.weights();
        match self.form {
            CriterionForm::Omega1 { c } => c * p.top_sum(y, |v| v * v),
            CriterionForm::OmegaRef { duration } => {
                mean_square(y, w, duration) + p.top_sum(y, |v| v)
            }
            CriterionForm::Omega2 { c, duration } => omega2(y, w, c, duration),
            CriterionForm::MeanSquare { duration } => mean_square(y, w, duration),
        }
    }

    /// The linearised step maps and outputs as equality rows.
    fn dynamics_rows(&self, conic: &mut Conic, l: &Layout, lin: &Linearised) {
        let sigma = [l.sigma_z, l.sigma_v];
        let widths = &l.widths;
        for (k, (a, b)) in lin.steps.iter().enumerate() {
            for i in 0..2 {
                let mut row: Vec<(usize, f64)> = vec![(l.state(k + 1, i), 1.0)];
                if k > 0 {
                    for m in 0..2 {
                        row.push((l.state(k, m), -a[(i, m)] * sigma[m] / sigma[i]));
                    }
                }
                let terms: Vec<(usize, [f64; 2])> = (0..3)
                    .map(|o| (2 * k + o, [b[(i, 2 * o)], b[(i, 2 * o + 1)]]))
                    .collect();
                for (j, v) in self.control_row(&terms) {
                    row.push((j, -v * widths[j] / sigma[i]));
                }
                conic.row(row, 0.0);
            }
        }
        for (k, (gs, gcd)) in lin.outputs.iter().enumerate() {
            let mut row: Vec<(usize, f64)> = vec![(l.output(k), 1.0)];
            if k > 0 {
                for m in 0..2 {
                    row.push((l.state(k, m), -gs[m] * sigma[m] / l.sigma_a));
                }
            }
            for (j, v) in self.control_row(&[(2 * k, *gcd)]) {
                row.push((j, -v * widths[j] / l.sigma_a));
            }
            conic.row(row, l.base[k] / l.sigma_a);
        }
    }

    /// Box ∩ trust region on the decision variables, trust region on the states; the row
    /// count.
    fn bound_rows(&self, conic: &mut Conic, l: &Layout, traj: &Trajectory, r: (f64, f64)) -> usize {
        let (lo, hi) = (self.lower_bounds(), self.upper_bounds());
        for j in 0..l.decisions {
            let (w, v) = (hi[j] - lo[j], l.first_decision + j);
            conic.row([(v, 1.0)], ((hi[j] - traj.x[j]) / w).min(r.0));
            conic.row([(v, -1.0)], ((traj.x[j] - lo[j]) / w).min(r.0));
        }
        for k in 1..l.samples {
            for i in 0..2 {
                conic.row([(l.state(k, i), 1.0)], r.1);
                conic.row([(l.state(k, i), -1.0)], r.1);
            }
        }
        2 * l.decisions + 4 * (l.samples - 1)
    }

    /// The criterion's convex form on the output variables; returns the lobes and count
    /// of the peak terms (empty for Ω2). Pushes the nonnegative cone and then the SOCs.
    fn criterion_rows(
        &self,
        conic: &mut Conic,
        nonneg: &mut usize,
        l: &Layout,
        traj: &Trajectory,
    ) -> (Vec<Range<usize>>, usize) {
        let scale = 1.0 / traj.criterion.abs().max(f64::MIN_POSITIVE);
        let w = self.scoring.weights();
        let y0: Vec<f64> = l.base.iter().map(|a| a / l.sigma_a).collect();
        match self.form {
            CriterionForm::Omega2 { .. } => {
                conic.cones.push(SupportedConeT::NonnegativeConeT(*nonneg));
                let s0 = omega2_scale(y0.iter().copied(), w);
                let v0 = conic.q.len();
                conic.q.resize(v0 + l.samples, 0.0);
                let signal = |k: usize, f: f64| (vec![(l.output(k), f)], 0.0);
                omega2_cones(conic, v0, w, s0, &signal);
                (Vec::new(), 0)
            }
            form => {
                let (squared, weight, ms) = match form {
                    CriterionForm::Omega1 { c } => (true, c * l.sigma_a * l.sigma_a * scale, None),
                    CriterionForm::OmegaRef { duration } => {
                        (false, l.sigma_a * scale, Some(duration))
                    }
                    CriterionForm::MeanSquare { duration } => (false, 0.0, Some(duration)),
                    CriterionForm::Omega2 { .. } => unreachable!("handled above"),
                };
                if let Some(duration) = ms {
                    for (k, wk) in w.iter().enumerate().take(l.samples) {
                        let v = 2.0 * wk * l.sigma_a * l.sigma_a / duration * scale;
                        conic.p_entry(l.output(k), l.output(k), v);
                    }
                }
                let lb = lobes(&traj.signal);
                let count = if weight > 0.0 {
                    self.scoring.extrema(&traj.signal).len()
                } else {
                    0
                };
                let kept: Vec<Vec<usize>> = if count > 0 {
                    lb.iter().map(|r| r.clone().collect()).collect()
                } else {
                    Vec::new()
                };
                let peaks = Peaks { lobes: &lb, count };
                let c =
                    (peaks.top_sum(&y0, |p| p * p) / count.max(1) as f64).max(f64::MIN_POSITIVE);
                let signal = |k: usize, f: f64| (vec![(l.output(k), f)], 0.0);
                let cones = top_sum(conic, nonneg, (&kept, count), &signal, (squared, weight, c));
                conic.cones.push(SupportedConeT::NonnegativeConeT(*nonneg));
                conic.cones.extend(cones);
                (lb, count)
            }
        }
    }

    /// The travel bound's exact penalty: t ≥ ±(z_k − z_0 + δz_k) − z_max, t ≥ 0 on the
    /// linearised states, weighted as the criterion's convex form is scaled (1/f for the
    /// peak and mean-square forms, 4/f for Ω2's, whose objective is (Ω2/f)⁴ to first
    /// order); the row count (0 without a bound).
    fn travel_rows(&self, conic: &mut Conic, l: &Layout, traj: &Trajectory) -> usize {
        let (Some(bound), Some(slack)) = (self.travel, l.slack) else {
            return 0;
        };
        let f = traj.criterion.abs().max(f64::MIN_POSITIVE);
        let order = if matches!(self.form, CriterionForm::Omega2 { .. }) {
            4.0
        } else {
            1.0
        };
        conic.q[slack] = order * bound.penalty * l.sigma_z / f;
        let z0 = traj.states[0][0];
        for k in 1..l.samples {
            let dz = bound.correction.get(k).copied().unwrap_or(0.0);
            let z = traj.states[k][0] - z0 + dz;
            let m = bound.max_travel;
            conic.row([(l.state(k, 0), 1.0), (slack, -1.0)], (m - z) / l.sigma_z);
            conic.row([(l.state(k, 0), -1.0), (slack, -1.0)], (m + z) / l.sigma_z);
        }
        conic.row([(slack, -1.0)], 0.0);
        2 * (l.samples - 1) + 1
    }
}
