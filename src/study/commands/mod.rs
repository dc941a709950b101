//! The commands of the `study` binary (docs/design.md#10-outputs), one module each: `model`
//! (inspect a vehicle), `simulate`, `evaluate`, `optimise`, `compare-optimisers` and `merge`. Each
//! takes its options as plain data and returns what the binary prints. The studies' own commands
//! (`robustness`, `dataset`, `certify`, `limit`) are entry points of their modules.

pub mod compare;
pub mod evaluate;
pub mod model;
pub mod optimise;
pub mod simulate;
