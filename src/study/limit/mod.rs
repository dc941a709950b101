//! `study limit` (docs/design.md#7-decision-variables-and-penalties, #8-criteria,
//! #12-multi-fidelity-optimisation, #13-robustness-and-real-time-alternatives): the semi-active
//! limit — the optimum over every admissible damping and stiffness history on a fine grid, by
//! direct transcription on the seat-decoupled model and sequential convex programming — replayed in
//! the full vehicle with the multi-fidelity correction loop, beside the reference seat, the passive
//! optimum, the paper's 15-node d3 schedule, finer schedules and the clipped skyhook law.
//!
//! Resumable: each case (bump × criterion) is written to `cases/<bump>_<criterion>.json`
//! atomically when it finishes; a rerun into the same folder reuses the files whose inputs
//! key matches, then writes `limit.md`, `limit.csv` and `limit_<bump>.svg`.

pub mod admissible;
pub mod cases;
pub mod plots;
pub mod replay;
pub mod report;

use std::path::{Path, PathBuf};
use std::time::Instant;

use serde::{Deserialize, Serialize};

use self::admissible::AdmissibleSettings;
use self::cases::{run_case, CaseResult};
use super::error::{Result, StudyError};
use super::io::write_json_atomic;
use crate::control::ocp::scp::ScpSettings;
use crate::objective::CriterionKind;
use crate::study::design_case::{Bump, BEST_KNOWN_FILE};

/// The study's settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LimitSettings {
    /// Simulated time t_e, s (the schedules' last node).
    pub duration: f64,
    /// The bumps.
    pub bumps: Vec<Bump>,
    /// The optimised criteria.
    pub criteria: Vec<CriterionKind>,
    /// Node counts of the finer schedules (beyond the paper's 15).
    pub node_counts: Vec<usize>,
    /// Integration steps per node of the limit's control grid.
    pub control_stride: usize,
    /// SCP on the transcription.
    pub scp: ScpSettings,
    /// Multi-fidelity rounds per design.
    pub rounds: usize,
    /// Simulation budget of the paper's 15-node SCP on the full model.
    pub paper_budget: f64,
    /// Simulation budget of the skyhook gain's Hooke–Jeeves.
    pub skyhook_budget: f64,
    /// The admissible limit.
    pub admissible: AdmissibleSettings,
}

impl LimitSettings {
    /// The full study: both bumps, Ω1 and Ω2, 30/60/150 nodes, the limit every 4 steps (5 ms).
    pub fn full() -> Self {
        LimitSettings {
            duration: 3.0,
            bumps: vec![Bump::Smooth, Bump::Sharp],
            criteria: vec![CriterionKind::Omega1, CriterionKind::Omega2],
            node_counts: vec![30, 60, 150],
            control_stride: 4,
            scp: ScpSettings::default(),
            rounds: 4,
            paper_budget: 400.0,
            skyhook_budget: 40.0,
            admissible: AdmissibleSettings::default(),
        }
    }

    /// The quick variant (tests): smooth bump, Ω1, 1.5 s, 30 nodes, the limit every 8 steps.
    pub fn quick() -> Self {
        LimitSettings {
            duration: 1.5,
            bumps: vec![Bump::Smooth],
            criteria: vec![CriterionKind::Omega1],
            node_counts: vec![30],
            control_stride: 8,
            scp: ScpSettings {
                max_iterations: 25,
                ..ScpSettings::default()
            },
            rounds: 2,
            paper_budget: 60.0,
            skyhook_budget: 15.0,
            admissible: AdmissibleSettings {
                scp: ScpSettings {
                    max_iterations: 25,
                    ..ScpSettings::default()
                },
                rounds: 2,
                ..AdmissibleSettings::default()
            },
        }
    }

    /// The inputs key a stored case must carry to be reused (every setting but the lists
    /// of cases, so that a run of some cases feeds a later run of all).
    pub fn key(&self, bump: Bump, criterion: CriterionKind) -> String {
        let own = LimitSettings {
            bumps: Vec::new(),
            criteria: Vec::new(),
            ..self.clone()
        };
        format!(
            "v{} {} {} {} best-known={}",
            env!("CARGO_PKG_VERSION"),
            bump.name(),
            criterion.name(),
            serde_json::to_string(&own).unwrap_or_default(),
            Path::new(BEST_KNOWN_FILE).exists()
        )
    }
}

/// What a run did.
#[derive(Clone, Debug, Default)]
pub struct LimitOutcome {
    /// Cases computed now.
    pub computed: usize,
    /// Cases reused from the folder.
    pub reused: usize,
    /// Files written, relative to the folder.
    pub written: Vec<String>,
    /// Every case's result.
    pub cases: Vec<CaseResult>,
    /// Wall seconds.
    pub wall_seconds: f64,
}

fn case_path(out: &Path, bump: Bump, criterion: CriterionKind) -> PathBuf {
    out.join("cases")
        .join(format!("{}_{}.json", bump.name(), criterion.name()))
}

/// Runs (or reuses) every case, then writes the table and the figures into `out`.
pub fn run_limit(settings: &LimitSettings, out: &Path) -> Result<LimitOutcome> {
    if settings.control_stride < 1 {
        return Err(StudyError::Input("control_stride must be >= 1".into()));
    }
    settings.admissible.validate()?;
    let clock = Instant::now();
    let mut outcome = LimitOutcome::default();
    for &bump in &settings.bumps {
        for &criterion in &settings.criteria {
            let path = case_path(out, bump, criterion);
            let stored: Option<CaseResult> = std::fs::read_to_string(&path)
                .ok()
                .and_then(|t| serde_json::from_str(&t).ok());
            let case = match stored.filter(|c| c.key == settings.key(bump, criterion)) {
                Some(c) => {
                    outcome.reused += 1;
                    c
                }
                None => {
                    let c = run_case(settings, bump, criterion)?;
                    write_json_atomic(&path, &c)?;
                    outcome.computed += 1;
                    c
                }
            };
            outcome.cases.push(case);
        }
    }
    outcome
        .written
        .extend(report::write_tables(&outcome.cases, out)?);
    outcome
        .written
        .extend(plots::write_figures(&outcome.cases, out)?);
    outcome.wall_seconds = clock.elapsed().as_secs_f64();
    Ok(outcome)
}
