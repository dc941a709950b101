//! Studies and commands: simulate, evaluate, the paper's analysis and the optimiser
//! comparison (DESIGN §10). This layer ties model, simulation, objective, optimisers and
//! figures together; the binary only parses arguments and calls it.

pub mod benchmark;
pub mod certified;
pub mod certify;
pub mod compare;
pub mod definition;
pub mod evaluate;
pub mod inputs;
pub mod io;
pub mod optimise;
pub mod plots;
pub mod protocol;
pub mod report;
pub mod runner;
pub mod simulate;
pub mod spectrum;
pub mod starts;
pub mod tracking;
