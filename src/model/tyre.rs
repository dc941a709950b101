//! Fiala tyre parameters as read from the vehicle file (docs/design.md#2-the-default-vehicle to
//! #3-tyre).

use serde::{Deserialize, Serialize};

/// Parameters of one Fiala tyre.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TyreParams {
    /// Unloaded radius R0, m.
    pub r0: f64,
    /// Tread width, m (aligning moment arm).
    pub width: f64,
    /// Radial stiffness k_z, N/m.
    pub kz: f64,
    /// Radial damping c_z, N·s/m.
    pub cz: f64,
    /// Longitudinal slip stiffness CSLIP, N (per unit slip).
    pub cslip: f64,
    /// Cornering stiffness CALPHA, N/rad.
    pub calpha: f64,
    /// Friction coefficient at zero slip.
    pub u_max: f64,
    /// Friction coefficient at full slide.
    pub u_min: f64,
    /// Rolling-resistance coefficient (moment arm = coefficient · R0).
    pub rolling_resistance: f64,
}
