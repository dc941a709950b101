//! Objectives: decision variables and splines, the paper's criteria, ISO 2631 metrics, penalties,
//! and the [`Objective`] trait every optimiser sees (paper §3–4,
//! docs/design.md#7-decision-variables-and-penalties to #9-optimisers).

pub mod criteria;
pub mod decoupled;
pub mod iso2631;
pub mod iso2631_5;
pub mod metrics;
pub mod penalty;
pub mod problem;
pub mod seat;
pub mod seat_value;
pub mod variables;

pub use crate::error::SettingsError;
pub use decoupled::{DecoupledObjective, LOW_FIDELITY_COST};
pub use metrics::{CriterionKind, Metrics, Scoring};
pub use penalty::PenaltySettings;
pub use problem::{Cost, CriterionForm, Linearisation, Objective, ObjectiveError, SampledSignal};
pub use seat::{SeatObjective, SeatObjectiveSettings, SignalKind};
pub use seat_value::{seat_value, seat_value_of_signals};
