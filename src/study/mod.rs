//! Studies and commands (docs/design.md#10-outputs): the commands of the binary, the study definition and
//! its runner, the cases, the tables and figures. This layer ties model, simulation,
//! objective, optimisers and figures together. Each command and study takes its options as
//! plain data and returns its outcome; the binary (`src/bin/study.rs`, a file per command in
//! `src/bin/study/`) parses the arguments, calls it and prints what it returns.

pub mod benchmark;
pub mod case;
pub mod certified;
pub mod certify;
pub mod commands;
pub mod control;
pub mod dataset;
pub mod definition;
pub mod design_case;
pub mod error;
pub mod external;
pub mod inputs;
pub mod io;
pub mod limit;
pub mod plots;
pub mod policy;
pub mod protocol;
pub mod report;
pub mod robustness;
pub mod runner;
pub mod seat_test;
pub mod spectrum;
pub mod starts;
pub mod tracking;
