//! The one list of optimisers (docs/design.md#9-optimisers): name, label, help text and a
//! constructor from settings for every method. The command line's value list and help, the study
//! files' optimiser names and the tables' order all come from [`REGISTRY`]; a new method is its own
//! file plus one entry here.

use std::collections::BTreeMap;
use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use super::{HookeJeeves, Lbfgs, MultiFidelity, NelderMead, OptimiseError, Optimiser, Scp};

/// Settings of one method by name, e.g. `{"min_step": 1e-4}`; missing ones take the
/// method's documented defaults.
pub type OptimiserSettings = BTreeMap<String, f64>;

/// One registered method.
pub struct Registration {
    /// Name on the command line, in study files and result files (kebab-case).
    pub name: &'static str,
    /// Label in figures and tables.
    pub label: &'static str,
    /// One line of help.
    pub help: &'static str,
    /// Builds the method from settings; refuses unknown names and bad values.
    pub build: fn(&OptimiserSettings) -> Result<Box<dyn Optimiser>, OptimiseError>,
}

/// Every optimiser, in table order.
pub static REGISTRY: &[Registration] = &[
    Registration {
        name: "hooke-jeeves",
        label: "Hooke–Jeeves",
        help: "Hooke–Jeeves pattern search on the penalised criterion (the paper's)",
        build: |s| {
            let mut m = HookeJeeves::default();
            for (key, &v) in s {
                m = match key.as_str() {
                    "initial_step" => m.with_initial_step(v)?,
                    "reduction" => m.with_reduction(v)?,
                    "min_step" => m.with_min_step(v)?,
                    _ => return Err(unknown("hooke-jeeves", key, v)),
                };
            }
            Ok(Box::new(m))
        },
    },
    Registration {
        name: "nelder-mead",
        label: "Nelder–Mead",
        help: "Nelder–Mead simplex with restarts on the penalised criterion (argmin)",
        build: |s| {
            let mut m = NelderMead::default();
            for (key, &v) in s {
                m = match key.as_str() {
                    "initial_edge" => m.with_initial_edge(v)?,
                    "relative_sd_tolerance" => m.with_relative_sd_tolerance(v)?,
                    "max_restarts" => {
                        m.with_max_restarts(count("nelder-mead", "max_restarts", v)?)?
                    }
                    _ => return Err(unknown("nelder-mead", key, v)),
                };
            }
            Ok(Box::new(m))
        },
    },
    Registration {
        name: "lbfgs",
        label: "L-BFGS",
        help: "L-BFGS on box-reparametrised variables with restarted-FD gradients (argmin)",
        build: |s| {
            let mut m = Lbfgs::default();
            for (key, &v) in s {
                m = match key.as_str() {
                    "memory" => m.with_memory(count("lbfgs", "memory", v)?)?,
                    "relative_gradient_tolerance" => m.with_relative_gradient_tolerance(v)?,
                    "relative_cost_tolerance" => m.with_relative_cost_tolerance(v)?,
                    "bound_margin" => m.with_bound_margin(v)?,
                    _ => return Err(unknown("lbfgs", key, v)),
                };
            }
            Ok(Box::new(m))
        },
    },
    Registration {
        name: "scp",
        label: "SCP (Clarabel)",
        help: "sequential convex programming: trust-region convex models solved by Clarabel",
        build: |s| {
            let mut m = Scp::default();
            for (key, &v) in s {
                m = match key.as_str() {
                    "initial_radius" => m.with_initial_radius(v)?,
                    "accept_ratio" => m.with_accept_ratio(v)?,
                    "relative_decrease_tolerance" => m.with_relative_decrease_tolerance(v)?,
                    _ => return Err(unknown("scp", key, v)),
                };
            }
            Ok(Box::new(m))
        },
    },
    Registration {
        name: "multi-fidelity",
        label: "multi-fidelity",
        help:
            "trust region on the seat-decoupled cheap model, corrected at each full run (docs/design.md#12-multi-fidelity-optimisation)",
        build: |s| {
            let mut m = MultiFidelity::default();
            for (key, &v) in s {
                m = match key.as_str() {
                    "initial_radius" => m.with_initial_radius(v)?,
                    "stall_tolerance" => m.with_stall_tolerance(v)?,
                    "relative_decrease_tolerance" => m.with_relative_decrease_tolerance(v)?,
                    "screen_candidates" => m.with_screen_candidates(v)?,
                    _ => return Err(unknown("multi-fidelity", key, v)),
                };
            }
            Ok(Box::new(m))
        },
    },
];

fn unknown(solver: &'static str, key: &str, value: f64) -> OptimiseError {
    OptimiseError::UnknownSetting {
        solver,
        field: key.to_string(),
        value,
    }
}

/// A setting that counts something: a whole number ≥ 0.
fn count(solver: &'static str, field: &'static str, value: f64) -> Result<usize, OptimiseError> {
    if value.is_finite() && value >= 0.0 && value.fract() == 0.0 {
        Ok(value as usize)
    } else {
        Err(OptimiseError::setting(
            solver,
            field,
            value,
            "must be a whole number >= 0",
        ))
    }
}

/// A registered method, by its position in [`REGISTRY`] (so ordering is table order).
/// Written and read as its name.
#[derive(Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(try_from = "String", into = "String")]
pub struct OptimiserKind(usize);

impl OptimiserKind {
    /// Every registered method, in table order.
    pub fn all() -> impl Iterator<Item = OptimiserKind> {
        (0..REGISTRY.len()).map(OptimiserKind)
    }

    /// The method named `name`, if registered.
    pub fn named(name: &str) -> Option<OptimiserKind> {
        REGISTRY
            .iter()
            .position(|r| r.name == name)
            .map(OptimiserKind)
    }

    /// Its registration.
    pub fn registration(self) -> &'static Registration {
        &REGISTRY[self.0]
    }

    /// Command-line name.
    pub fn name(self) -> &'static str {
        self.registration().name
    }

    /// Label in figures and tables.
    pub fn label(self) -> &'static str {
        self.registration().label
    }

    /// The method with its documented default settings.
    pub fn build(self) -> Box<dyn Optimiser> {
        (self.registration().build)(&OptimiserSettings::new())
            .expect("default settings are valid (checked by tests)")
    }

    /// The method with `settings`.
    pub fn build_with(
        self,
        settings: &OptimiserSettings,
    ) -> Result<Box<dyn Optimiser>, OptimiseError> {
        (self.registration().build)(settings)
    }

    /// The names of every method, joined by `, ` (for messages and help).
    pub fn names() -> String {
        REGISTRY
            .iter()
            .map(|r| r.name)
            .collect::<Vec<_>>()
            .join(", ")
    }
}

impl fmt::Debug for OptimiserKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl fmt::Display for OptimiserKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for OptimiserKind {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        OptimiserKind::named(s).ok_or_else(|| {
            format!(
                "unknown optimiser '{s}' (expected one of {})",
                OptimiserKind::names()
            )
        })
    }
}

impl TryFrom<String> for OptimiserKind {
    type Error = String;
    fn try_from(s: String) -> Result<Self, String> {
        s.parse()
    }
}

impl From<OptimiserKind> for String {
    fn from(k: OptimiserKind) -> String {
        k.name().to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_method_builds_with_defaults_under_its_own_name() {
        for k in OptimiserKind::all() {
            assert_eq!(k.name().parse::<OptimiserKind>(), Ok(k));
            let built = k.build_with(&OptimiserSettings::new()).unwrap();
            assert!(built.solver().is_ok(), "{}", k.name());
        }
        let names: Vec<_> = OptimiserKind::all().map(|k| k.name()).collect();
        assert_eq!(
            names,
            [
                "hooke-jeeves",
                "nelder-mead",
                "lbfgs",
                "scp",
                "multi-fidelity"
            ]
        );
        assert!(OptimiserKind::all().is_sorted());
    }

    #[test]
    fn settings_are_applied_and_refused_by_name() {
        let hj = OptimiserKind::named("hooke-jeeves").unwrap();
        let good = OptimiserSettings::from([("min_step".to_string(), 1e-4)]);
        assert!(hj.build_with(&good).is_ok());
        let bad = OptimiserSettings::from([("min_step".to_string(), -1.0)]);
        let e = hj.build_with(&bad).err().unwrap().to_string();
        assert!(e.contains("min_step") && e.contains("-1"), "{e}");
        let odd = OptimiserSettings::from([("step".to_string(), 1.0)]);
        let e = hj.build_with(&odd).err().unwrap().to_string();
        assert!(e.contains("unknown setting 'step'"), "{e}");
        let lb = OptimiserKind::named("lbfgs").unwrap();
        let frac = OptimiserSettings::from([("memory".to_string(), 2.5)]);
        assert!(lb
            .build_with(&frac)
            .err()
            .unwrap()
            .to_string()
            .contains("whole"));
        let e = "bfgs".parse::<OptimiserKind>().unwrap_err();
        assert!(
            e.contains("hooke-jeeves, nelder-mead, lbfgs, scp, multi-fidelity"),
            "{e}"
        );
    }
}
