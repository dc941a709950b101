//! Argument groups that several commands share: the integrator and its step.

use clap::Args;
use seatopt::simulation::integrator::IntegratorKind;
use seatopt::simulation::manoeuvre::ManoeuvreSettings;

/// The integrator and its step, shared by simulate, evaluate and optimise.
#[derive(Args)]
pub struct IntegrationArgs {
    /// Integration step, s (default: the integrator's, 0.004 for etdrk4-substeps, 0.00125 for
    /// the others)
    #[arg(long, value_name = "S")]
    pub step: Option<f64>,
    /// Integrator: rk4 (the paper's), rk4-frozen-mass, etdrk4, etdrk4-substeps (default)
    #[arg(long, value_name = "NAME", default_value = "etdrk4-substeps")]
    pub integrator: IntegratorKind,
}

impl IntegrationArgs {
    /// The manoeuvre settings of these arguments, the rest at their defaults.
    pub fn settings(&self) -> ManoeuvreSettings {
        ManoeuvreSettings {
            step: self.step.unwrap_or(self.integrator.default_step()),
            integrator: self.integrator,
            ..Default::default()
        }
    }
}
