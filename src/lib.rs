//! # seatopt — ride-comfort dynamic optimisation of a driver seat
//!
//! A 12-body model of a rescue fire-fighting truck in joint coordinates and homogeneous
//! transformations (the paper in `shared/seeds/`, §2), driven over a speed bump; the
//! driver-seat acceleration is scored by the paper's criteria (eq. 16, 17, 22, 23) and
//! time-varying seat damping and stiffness are optimised by several methods behind one
//! trait.
//!
//! Layers (dependencies run one way):
//! - [`model`]: the vehicle as data — a validated kinematic tree read from TOML.
//! - [`simulation`]: dynamics (trace and recursive formulations), road, tyres, drive, RK4.
//! - [`objective`]: decision variables, criteria, penalties, the [`objective::Objective`] trait.
//! - [`optimise`]: the optimisers behind one trait; they see only an `Objective`.
//! - [`study`]: the paper's analysis and the optimiser comparison.
//! - [`figures`]: SVG plots from plain series.

pub mod error;
pub mod figures;
pub mod model;
pub mod objective;
pub mod optimise;
pub mod simulation;
pub mod study;
