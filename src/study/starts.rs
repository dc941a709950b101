//! Start points of the certification and the benchmark
//! (docs/design.md#11-certified-optima-and-the-benchmark-protocol): an objective seen from another
//! start point, the d1 and d2 optima embedded in d3 (the other parameter at its reference), and the
//! constant seat (one damping, one stiffness) as a 2-variable problem whose optimum, embedded,
//! starts d3 (d3 contains d1, d2 and every constant seat).

use serde::{Deserialize, Serialize};

use super::protocol::latin_hypercube;
use crate::objective::penalty::PenaltySettings;
use crate::objective::variables::VariableSet;
use crate::objective::{
    Cost, CriterionForm, Linearisation, Objective, ObjectiveError, SampledSignal,
};

/// The seed of the Latin-hypercube starts of every study and certification.
pub const START_SEED: u64 = 2026;

/// A stable 64-bit seed (FNV-1a) from a case id and a base seed.
pub fn case_seed(case_id: &str, seed: u64) -> u64 {
    case_id.bytes().fold(0xcbf2_9ce4_8422_2325 ^ seed, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
    })
}

/// Which start a run of a case uses (docs/design.md#11-certified-optima-and-the-benchmark-protocol,
/// instances).
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum StartPoint {
    /// The reference design.
    Reference,
    /// Point `index` (1-based) of the `count`-point Latin hypercube of case `case_id`.
    Lhs {
        /// Case id (seeds the hypercube).
        case_id: String,
        /// Which point, 1..=count.
        index: usize,
        /// Points in the hypercube.
        count: usize,
    },
}

impl StartPoint {
    /// Start `k` of `starts` for case `case_id` (0: the reference, k ≥ 1: hypercube point k
    /// of starts − 1).
    pub fn of(case_id: &str, k: usize, starts: usize) -> Self {
        match k {
            0 => StartPoint::Reference,
            index => StartPoint::Lhs {
                case_id: case_id.to_string(),
                index,
                count: starts.saturating_sub(1).max(index),
            },
        }
    }

    /// "reference" or "lhs-k".
    pub fn label(&self) -> String {
        match self {
            StartPoint::Reference => "reference".into(),
            StartPoint::Lhs { index, .. } => format!("lhs-{index}"),
        }
    }

    /// The point in the box of `problem`.
    pub fn point(&self, problem: &dyn Objective) -> Vec<f64> {
        match self {
            StartPoint::Reference => problem.start(),
            StartPoint::Lhs {
                case_id,
                index,
                count,
            } => {
                let (lo, hi) = (problem.lower_bounds(), problem.upper_bounds());
                let seed = case_seed(case_id, START_SEED);
                latin_hypercube(lo, hi, *count, seed).swap_remove(index - 1)
            }
        }
    }
}

/// Delegates to `inner` but starts at `start`.
pub struct StartedAt<'a> {
    inner: &'a dyn Objective,
    start: Vec<f64>,
}

impl<'a> StartedAt<'a> {
    /// `inner` with the start point `start` (its length must be the dimension).
    pub fn new(inner: &'a dyn Objective, start: Vec<f64>) -> Result<Self, ObjectiveError> {
        if start.len() != inner.dimension() {
            return Err(ObjectiveError::Dimension {
                expected: inner.dimension(),
                got: start.len(),
            });
        }
        Ok(StartedAt { inner, start })
    }
}

impl Objective for StartedAt<'_> {
    fn dimension(&self) -> usize {
        self.inner.dimension()
    }
    fn lower_bounds(&self) -> &[f64] {
        self.inner.lower_bounds()
    }
    fn upper_bounds(&self) -> &[f64] {
        self.inner.upper_bounds()
    }
    fn start(&self) -> Vec<f64> {
        self.start.clone()
    }
    fn variable_names(&self) -> Vec<String> {
        self.inner.variable_names()
    }
    fn form(&self) -> CriterionForm {
        self.inner.form()
    }
    fn value(&self, x: &[f64]) -> Result<f64, ObjectiveError> {
        self.inner.value(x)
    }
    fn penalised_value(&self, x: &[f64]) -> Result<f64, ObjectiveError> {
        self.inner.penalised_value(x)
    }
    fn signal(&self, x: &[f64]) -> Result<SampledSignal, ObjectiveError> {
        self.inner.signal(x)
    }
    fn linearise(&self, x: &[f64]) -> Result<Linearisation, ObjectiveError> {
        self.inner.linearise(x)
    }
    fn penalty_settings(&self) -> PenaltySettings {
        self.inner.penalty_settings()
    }
    fn omega_ref(&self, x: &[f64]) -> Result<f64, ObjectiveError> {
        self.inner.omega_ref(x)
    }
    fn cost(&self) -> Cost {
        self.inner.cost()
    }
    fn candidates(&self) -> Vec<Vec<f64>> {
        self.inner.candidates()
    }
    fn low_fidelity(
        &self,
        anchor: &[f64],
    ) -> Option<Result<Box<dyn Objective + '_>, ObjectiveError>> {
        self.inner.low_fidelity(anchor)
    }
}

/// The d3 point of a d1 or d2 point `x`: d3 = (damping nodes, stiffness nodes), the
/// parameter not in `set` at its reference constant. `None` for a d3 point or a wrong length.
pub fn embed_in_d3(set: VariableSet, x: &[f64], reference: (f64, f64)) -> Option<Vec<f64>> {
    let (damping, stiffness) = reference;
    let n = x.len();
    match set {
        VariableSet::D1 => Some(x.iter().copied().chain(vec![stiffness; n]).collect()),
        VariableSet::D2 => Some(
            vec![damping; n]
                .into_iter()
                .chain(x.iter().copied())
                .collect(),
        ),
        VariableSet::D3 => None,
    }
}

/// The constant seat of a d3 objective: y = (damping, stiffness), each held at every node.
pub struct ConstantSeat<'a> {
    inner: &'a dyn Objective,
    nodes: usize,
    lower: [f64; 2],
    upper: [f64; 2],
}

impl<'a> ConstantSeat<'a> {
    /// The constant seat of `d3` (2·n_d variables: damping nodes, then stiffness nodes).
    pub fn new(d3: &'a dyn Objective) -> Result<Self, ObjectiveError> {
        let n = d3.dimension();
        if n < 2 || !n.is_multiple_of(2) {
            return Err(ObjectiveError::Invalid(format!(
                "constant seat: {n} variables is not a d3 layout (2·n_d)"
            )));
        }
        let nodes = n / 2;
        let (lo, hi) = (d3.lower_bounds(), d3.upper_bounds());
        Ok(ConstantSeat {
            inner: d3,
            nodes,
            lower: [lo[0], lo[nodes]],
            upper: [hi[0], hi[nodes]],
        })
    }

    /// The d3 point of the constant seat `y`.
    pub fn embed(&self, y: &[f64]) -> Vec<f64> {
        let d = y.first().copied().unwrap_or(f64::NAN);
        let c = y.get(1).copied().unwrap_or(f64::NAN);
        let mut x = vec![d; self.nodes];
        x.extend(vec![c; self.nodes]);
        x
    }

    fn check(&self, y: &[f64]) -> Result<Vec<f64>, ObjectiveError> {
        if y.len() != 2 {
            return Err(ObjectiveError::Dimension {
                expected: 2,
                got: y.len(),
            });
        }
        Ok(self.embed(y))
    }
}

impl Objective for ConstantSeat<'_> {
    fn dimension(&self) -> usize {
        2
    }
    fn lower_bounds(&self) -> &[f64] {
        &self.lower
    }
    fn upper_bounds(&self) -> &[f64] {
        &self.upper
    }
    fn start(&self) -> Vec<f64> {
        let s = self.inner.start();
        vec![s[0], s[self.nodes]]
    }
    fn variable_names(&self) -> Vec<String> {
        vec!["damping".into(), "stiffness".into()]
    }
    fn form(&self) -> CriterionForm {
        self.inner.form()
    }
    fn value(&self, y: &[f64]) -> Result<f64, ObjectiveError> {
        self.inner.value(&self.check(y)?)
    }
    fn penalised_value(&self, y: &[f64]) -> Result<f64, ObjectiveError> {
        self.inner.penalised_value(&self.check(y)?)
    }
    fn signal(&self, y: &[f64]) -> Result<SampledSignal, ObjectiveError> {
        self.inner.signal(&self.check(y)?)
    }
    fn penalty_settings(&self) -> PenaltySettings {
        self.inner.penalty_settings()
    }
    /// The d3 linearisation with each parameter's node columns summed (chain rule).
    fn linearise(&self, y: &[f64]) -> Result<Linearisation, ObjectiveError> {
        let lin = self.inner.linearise(&self.check(y)?)?;
        let j = &lin.jacobian;
        let n = self.nodes;
        let jacobian = nalgebra::DMatrix::from_fn(j.nrows(), 2, |r, c| {
            (c * n..(c + 1) * n).map(|k| j[(r, k)]).sum()
        });
        Ok(Linearisation { jacobian, ..lin })
    }
    fn omega_ref(&self, y: &[f64]) -> Result<f64, ObjectiveError> {
        self.inner.omega_ref(&self.check(y)?)
    }
    fn cost(&self) -> Cost {
        self.inner.cost()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn embedding_keeps_the_other_parameter_at_its_reference() {
        let r = (1500.0, 9e4);
        assert_eq!(
            embed_in_d3(VariableSet::D1, &[1.0, 2.0], r),
            Some(vec![1.0, 2.0, 9e4, 9e4])
        );
        assert_eq!(
            embed_in_d3(VariableSet::D2, &[5.0, 6.0], r),
            Some(vec![1500.0, 1500.0, 5.0, 6.0])
        );
        assert_eq!(embed_in_d3(VariableSet::D3, &[1.0], r), None);
    }

    #[test]
    fn start_points_are_labelled_and_seeded_by_case() {
        assert_eq!(StartPoint::of("c", 0, 3), StartPoint::Reference);
        let s = StartPoint::of("c", 2, 3);
        assert_eq!(s.label(), "lhs-2");
        let want = latin_hypercube(&[0.0], &[1.0], 2, case_seed("c", START_SEED))[1].clone();
        assert_eq!(
            s,
            StartPoint::Lhs {
                case_id: "c".into(),
                index: 2,
                count: 2
            }
        );
        assert_ne!(case_seed("a", 1), case_seed("b", 1));
        assert_eq!(want.len(), 1);
    }
}
