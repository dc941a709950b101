//! Decision variables of the seat optimisation (paper eq. 13–14, 18–21;
//! docs/design.md#7-decision-variables-and-penalties): node values of damping and/or stiffness at
//! t_i = i·t_e/n_d, their bounds, the reference start point, and the map to a linear-spline
//! [`SeatSchedule`].

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use crate::error::SettingsError;
use crate::simulation::seat::SeatSchedule;

/// Which seat parameters are optimised (paper eq. 18–20).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum VariableSet {
    /// d1: the n_d damping node values (eq. 18).
    D1,
    /// d2: the n_d stiffness node values (eq. 19).
    D2,
    /// d3: damping then stiffness node values, 2·n_d in all (eq. 20).
    D3,
}

impl VariableSet {
    /// All sets, in the paper's order.
    pub const ALL: [VariableSet; 3] = [VariableSet::D1, VariableSet::D2, VariableSet::D3];

    /// The lowercase name used in files and on the command line ("d1", "d2", "d3").
    pub fn name(self) -> &'static str {
        match self {
            VariableSet::D1 => "d1",
            VariableSet::D2 => "d2",
            VariableSet::D3 => "d3",
        }
    }

    /// Whether the damping nodes are variables.
    pub fn has_damping(self) -> bool {
        matches!(self, VariableSet::D1 | VariableSet::D3)
    }

    /// Whether the stiffness nodes are variables.
    pub fn has_stiffness(self) -> bool {
        matches!(self, VariableSet::D2 | VariableSet::D3)
    }
}

impl fmt::Display for VariableSet {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for VariableSet {
    type Err = String;

    /// Parses "d1", "d2" or "d3" (case and surrounding blanks ignored).
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let key = s.trim().to_ascii_lowercase();
        VariableSet::ALL
            .into_iter()
            .find(|v| v.name() == key)
            .ok_or_else(|| {
                format!(
                    "unknown variable set '{s}': expected d1 (damping), d2 (stiffness) or d3 \
                     (damping and stiffness)"
                )
            })
    }
}

/// Settings of the decision variables (docs/design.md#7-decision-variables-and-penalties); every
/// field but `set` has the paper's value as default.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VariableSettings {
    /// Which parameters are optimised.
    pub set: VariableSet,
    /// Number of nodes n_d per parameter (default 15).
    #[serde(default = "defaults::n_d")]
    pub n_d: usize,
    /// Duration t_e of the manoeuvre, s (default 3.0); the last node sits at t_e.
    #[serde(default = "defaults::duration")]
    pub duration: f64,
    /// Reference (and start) seat stiffness, N/m (default 90 000).
    #[serde(default = "defaults::reference_stiffness")]
    pub reference_stiffness: f64,
    /// Reference (and start) seat damping, N·s/m (default 1500).
    #[serde(default = "defaults::reference_damping")]
    pub reference_damping: f64,
    /// Damping bounds (lower, upper), N·s/m (default (10, 4000)).
    #[serde(default = "defaults::damping_bounds")]
    pub damping_bounds: (f64, f64),
    /// Stiffness bounds (lower, upper), N/m (default (1e4, 1.5e5)).
    #[serde(default = "defaults::stiffness_bounds")]
    pub stiffness_bounds: (f64, f64),
}

mod defaults {
    pub fn n_d() -> usize {
        15
    }
    pub fn duration() -> f64 {
        3.0
    }
    pub fn reference_stiffness() -> f64 {
        90_000.0
    }
    pub fn reference_damping() -> f64 {
        1500.0
    }
    pub fn damping_bounds() -> (f64, f64) {
        (10.0, 4000.0)
    }
    pub fn stiffness_bounds() -> (f64, f64) {
        (1e4, 1.5e5)
    }
}

impl VariableSettings {
    /// The paper's settings (docs/design.md#7-decision-variables-and-penalties) for variable set
    /// `set`.
    pub fn new(set: VariableSet) -> Self {
        Self {
            set,
            n_d: defaults::n_d(),
            duration: defaults::duration(),
            reference_stiffness: defaults::reference_stiffness(),
            reference_damping: defaults::reference_damping(),
            damping_bounds: defaults::damping_bounds(),
            stiffness_bounds: defaults::stiffness_bounds(),
        }
    }

    /// Checks every field; the error names the field and its value.
    pub fn validate(&self) -> Result<(), SettingsError> {
        if self.n_d == 0 {
            return Err(SettingsError::new(
                "variables.n_d",
                0,
                "at least one node is needed",
            ));
        }
        if !(self.duration.is_finite() && self.duration > 0.0) {
            return Err(SettingsError::new(
                "variables.duration",
                self.duration,
                "must be finite and > 0 (s)",
            ));
        }
        check_box("damping_bounds", self.damping_bounds)?;
        check_box("stiffness_bounds", self.stiffness_bounds)?;
        check_reference(
            "reference_damping",
            self.reference_damping,
            self.set.has_damping().then_some(self.damping_bounds),
        )?;
        check_reference(
            "reference_stiffness",
            self.reference_stiffness,
            self.set.has_stiffness().then_some(self.stiffness_bounds),
        )
    }
}

/// Bounds must be finite with 0 ≤ lower < upper.
fn check_box(field: &str, (lo, hi): (f64, f64)) -> Result<(), SettingsError> {
    if lo.is_finite() && hi.is_finite() && lo >= 0.0 && lo < hi {
        Ok(())
    } else {
        Err(SettingsError::new(
            format!("variables.{field}"),
            format!("({lo}, {hi})"),
            "must be finite with 0 <= lower < upper",
        ))
    }
}

/// A reference value must be finite and > 0, and inside its bounds when it is a variable
/// (the start point must be feasible).
fn check_reference(
    field: &str,
    value: f64,
    bounds: Option<(f64, f64)>,
) -> Result<(), SettingsError> {
    let field = format!("variables.{field}");
    if !(value.is_finite() && value > 0.0) {
        return Err(SettingsError::new(field, value, "must be finite and > 0"));
    }
    match bounds {
        Some((lo, hi)) if !(lo..=hi).contains(&value) => Err(SettingsError::new(
            field,
            value,
            format!("must lie within its bounds [{lo}, {hi}]"),
        )),
        _ => Ok(()),
    }
}

/// The seat parameter a variable sets.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Parameter {
    Damping,
    Stiffness,
}

/// The decision vector x of one optimisation: layout, bounds, start point and the map to a
/// [`SeatSchedule`] (the linear spline through the nodes, held at d_1 before t_1).
///
/// Layout: d1 → x = (d_1 … d_nd); d2 → x = (c_1 … c_nd); d3 → x = (d_1 … d_nd, c_1 … c_nd).
#[derive(Clone, Debug, PartialEq)]
pub struct DecisionVariables {
    set: VariableSet,
    duration: f64,
    node_times: Vec<f64>,
    reference_stiffness: f64,
    reference_damping: f64,
    lower: Vec<f64>,
    upper: Vec<f64>,
}

impl DecisionVariables {
    /// Validates `settings` and builds the variables, nodes t_i = i·t_e/n_d, i = 1..n_d.
    pub fn new(settings: &VariableSettings) -> Result<Self, SettingsError> {
        settings.validate()?;
        let n = settings.n_d;
        let node_times = (1..=n)
            .map(|i| i as f64 * settings.duration / n as f64)
            .collect();
        let mut vars = Self {
            set: settings.set,
            duration: settings.duration,
            node_times,
            reference_stiffness: settings.reference_stiffness,
            reference_damping: settings.reference_damping,
            lower: Vec::new(),
            upper: Vec::new(),
        };
        for k in 0..vars.dimension() {
            let (lo, hi) = match vars.parameter_of(k) {
                Parameter::Damping => settings.damping_bounds,
                Parameter::Stiffness => settings.stiffness_bounds,
            };
            vars.lower.push(lo);
            vars.upper.push(hi);
        }
        Ok(vars)
    }

    /// The variable set.
    pub fn set(&self) -> VariableSet {
        self.set
    }

    /// Duration t_e, s.
    pub fn duration(&self) -> f64 {
        self.duration
    }

    /// Number of variables: n_d for d1 and d2, 2·n_d for d3.
    pub fn dimension(&self) -> usize {
        let n = self.node_times.len();
        if self.set == VariableSet::D3 {
            2 * n
        } else {
            n
        }
    }

    /// Lower bounds, one per variable.
    pub fn lower_bounds(&self) -> &[f64] {
        &self.lower
    }

    /// Upper bounds, one per variable.
    pub fn upper_bounds(&self) -> &[f64] {
        &self.upper
    }

    /// Node times t_1 … t_nd, s.
    pub fn node_times(&self) -> &[f64] {
        &self.node_times
    }

    /// The start point: the reference seat (constant damping and stiffness) at every node.
    pub fn start(&self) -> Vec<f64> {
        (0..self.dimension())
            .map(|k| self.reference_of(self.parameter_of(k)))
            .collect()
    }

    /// Variable names, e.g. "damping_t0.20", "stiffness_t3.00" (two decimals, more if needed
    /// to keep the names distinct).
    pub fn names(&self) -> Vec<String> {
        let decimals = (2..=9)
            .find(|&p| {
                let labels: Vec<String> =
                    self.node_times.iter().map(|t| format!("{t:.p$}")).collect();
                labels.windows(2).all(|w| w[0] != w[1])
            })
            .unwrap_or(12);
        (0..self.dimension())
            .map(|k| {
                let what = match self.parameter_of(k) {
                    Parameter::Damping => "damping",
                    Parameter::Stiffness => "stiffness",
                };
                format!("{what}_t{:.*}", decimals, self.node_times[self.node_of(k)])
            })
            .collect()
    }

    /// The seat schedule for `x`: the linear splines through the node values; a parameter
    /// not in the set stays at its reference constant. Errors on a wrong length or
    /// non-finite values.
    pub fn schedule(&self, x: &[f64]) -> Result<SeatSchedule, String> {
        self.check_length(x)?;
        let n = self.node_times.len();
        let mut damping = vec![self.reference_damping; n];
        let mut stiffness = vec![self.reference_stiffness; n];
        for (k, &v) in x.iter().enumerate() {
            match self.parameter_of(k) {
                Parameter::Damping => damping[self.node_of(k)] = v,
                Parameter::Stiffness => stiffness[self.node_of(k)] = v,
            }
        }
        SeatSchedule::from_nodes(self.node_times.clone(), stiffness, damping)
    }

    /// The 0-based node index j of variable `index` (its node time is `node_times()[j]`,
    /// t_{j+1} in the paper's 1-based numbering).
    ///
    /// # Panics
    /// If `index >= dimension()`.
    pub fn node_of(&self, index: usize) -> usize {
        assert!(
            index < self.dimension(),
            "variable index {index} out of range (dimension {})",
            self.dimension()
        );
        index % self.node_times.len()
    }

    /// The earliest time the variable `index` can change the schedule: t_{i−1} for node i
    /// (t_0 = 0). Node i only changes the spline on (t_{i−1}, t_{i+1}); the first node also
    /// for t < t_1, where the spline is held at its value, so its influence starts at 0.
    ///
    /// # Panics
    /// If `index >= dimension()`.
    pub fn influence_start(&self, index: usize) -> f64 {
        match self.node_of(index) {
            0 => 0.0,
            j => self.node_times[j - 1],
        }
    }

    /// Checks lower ≤ x_k ≤ upper for every variable; the error names the first offending
    /// variable, its value and its bounds (NaN is out of bounds).
    pub fn check_bounds(&self, x: &[f64]) -> Result<(), String> {
        self.check_length(x)?;
        for (k, &v) in x.iter().enumerate() {
            let (lo, hi) = (self.lower[k], self.upper[k]);
            if !(lo..=hi).contains(&v) {
                let name = &self.names()[k];
                return Err(format!("{name} = {v} is outside its bounds [{lo}, {hi}]"));
            }
        }
        Ok(())
    }

    fn check_length(&self, x: &[f64]) -> Result<(), String> {
        if x.len() == self.dimension() {
            Ok(())
        } else {
            Err(format!(
                "x has {} values, variable set {} has {} variables",
                x.len(),
                self.set,
                self.dimension()
            ))
        }
    }

    fn parameter_of(&self, index: usize) -> Parameter {
        match self.set {
            VariableSet::D1 => Parameter::Damping,
            VariableSet::D2 => Parameter::Stiffness,
            VariableSet::D3 if index < self.node_times.len() => Parameter::Damping,
            VariableSet::D3 => Parameter::Stiffness,
        }
    }

    fn reference_of(&self, p: Parameter) -> f64 {
        match p {
            Parameter::Damping => self.reference_damping,
            Parameter::Stiffness => self.reference_stiffness,
        }
    }
}

#[cfg(test)]
mod tests;
