//! Studies and commands (DESIGN §10): the commands of the binary, the study definition and
//! its runner, the cases, the tables and figures. This layer ties model, simulation,
//! objective, optimisers and figures together; the binary only parses arguments, calls
//! [`commands`] and prints.

pub mod benchmark;
pub mod case;
pub mod certified;
pub mod certify;
pub mod commands;
pub mod control;
pub mod dataset;
pub mod definition;
pub mod error;
pub mod external;
pub mod inputs;
pub mod io;
pub mod limit;
pub mod plots;
pub mod protocol;
pub mod report;
pub mod robustness;
pub mod runner;
pub mod spectrum;
pub mod starts;
pub mod tracking;
