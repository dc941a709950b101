//! The corrected low-fidelity model of one multi-fidelity trust-region step
//! (docs/design.md#12-multi-fidelity-optimisation; Alexandrov, Dennis, Lewis & Torczon, Struct.
//! Optim. 15, 1998): the cheap model's signal, which already equals the full signal at the anchor
//! x_k (zeroth-order consistency), plus, for first-order consistency, the Jacobian correction
//! (J_full − J_low)(x − x_k):
//!
//! a_c(x) = a_low(x) + (J_full(x_k) − J_low(x_k)) (x − x_k),
//!
//! posed over the box ∩ the ℓ∞ trust region |x_j − x_k,j| ≤ r (hi_j − lo_j), started at x_k
//! (or at another point of the region, for a global start).

use nalgebra::DMatrix;

use crate::objective::criteria::dominant_extrema;
use crate::objective::{
    Cost, CriterionForm, Linearisation, Objective, ObjectiveError, PenaltySettings, SampledSignal,
};

/// The first-order correction at the anchor and the data to score the shifted signal.
#[derive(Clone, Debug)]
pub(crate) struct Shift {
    /// J_full(x_k) − J_low(x_k).
    pub matrix: DMatrix<f64>,
    /// Number of dominant extrema n_e.
    pub n_e: usize,
}

/// A cheap model, corrected at the anchor and restricted to the trust region.
pub(crate) struct CorrectedModel<'c> {
    cheap: &'c dyn Objective,
    anchor: Vec<f64>,
    shift: Option<&'c Shift>,
    lower: Vec<f64>,
    upper: Vec<f64>,
    penalty: PenaltySettings,
    start: Option<Vec<f64>>,
}

impl<'c> CorrectedModel<'c> {
    /// The model at `anchor` with trust radius `radius` (scaled units); `value` is the full
    /// criterion at the anchor (it sets the exterior penalty's weight).
    pub fn new(
        cheap: &'c dyn Objective,
        anchor: &[f64],
        shift: Option<&'c Shift>,
        radius: f64,
        value: f64,
    ) -> Self {
        let (lo, hi) = (cheap.lower_bounds(), cheap.upper_bounds());
        let width = |j: usize| radius * (hi[j] - lo[j]);
        let lower = (0..lo.len())
            .map(|j| (anchor[j] - width(j)).max(lo[j]))
            .collect();
        let upper = (0..lo.len())
            .map(|j| (anchor[j] + width(j)).min(hi[j]))
            .collect();
        CorrectedModel {
            cheap,
            anchor: anchor.to_vec(),
            shift,
            lower,
            upper,
            penalty: PenaltySettings::from_reference(value),
            start: None,
        }
    }

    /// The same model, started at `x` instead of the anchor (the correction stays at the
    /// anchor).
    pub fn started_at(mut self, x: Vec<f64>) -> Self {
        self.start = Some(x);
        self
    }

    /// Adds the first-order correction at x to `a`.
    fn shifted(&self, shift: &Shift, x: &[f64], a: &mut [f64]) {
        for (j, (xj, aj)) in x.iter().zip(&self.anchor).enumerate() {
            let dx = xj - aj;
            if dx != 0.0 {
                for (ai, d) in a.iter_mut().zip(shift.matrix.column(j).iter()) {
                    *ai += d * dx;
                }
            }
        }
    }
}

impl Objective for CorrectedModel<'_> {
    fn dimension(&self) -> usize {
        self.cheap.dimension()
    }
    fn lower_bounds(&self) -> &[f64] {
        &self.lower
    }
    fn upper_bounds(&self) -> &[f64] {
        &self.upper
    }
    fn start(&self) -> Vec<f64> {
        self.start.clone().unwrap_or_else(|| self.anchor.clone())
    }
    fn variable_names(&self) -> Vec<String> {
        self.cheap.variable_names()
    }
    fn form(&self) -> CriterionForm {
        self.cheap.form()
    }
    fn signal(&self, x: &[f64]) -> Result<SampledSignal, ObjectiveError> {
        let mut a = self.cheap.signal(x)?;
        if let Some(s) = self.shift {
            self.shifted(s, x, &mut a.values);
            a.extrema = dominant_extrema(&a.values, s.n_e);
        }
        Ok(a)
    }
    fn penalty_settings(&self) -> PenaltySettings {
        self.penalty
    }
    fn linearise(&self, x: &[f64]) -> Result<Linearisation, ObjectiveError> {
        let mut lin = self.cheap.linearise(x)?;
        if let Some(s) = self.shift {
            self.shifted(s, x, &mut lin.signal);
            lin.jacobian += &s.matrix;
            lin.extrema = dominant_extrema(&lin.signal, s.n_e);
        }
        Ok(lin)
    }
    fn cost(&self) -> Cost {
        self.cheap.cost()
    }
}
