//! The vehicle as data: a kinematic tree of rigid bodies in joint coordinates, read from TOML and
//! validated (docs/design.md#1-multibody-formalism to #2-the-default-vehicle), and its URDF export.

pub mod build;
pub mod elements;
pub mod inertia;
pub mod joint;
pub mod spec;
pub mod summary;
pub mod tree;
pub mod tyre;
pub mod urdf;

pub use build::{DEFAULT_VEHICLE_NAME, DEFAULT_VEHICLE_TOML};
pub use inertia::BodyInertia;
pub use joint::JointKind;
pub use tree::{Body, BodyFrame, Link, Model};
