//! `study limit` (DESIGN §7, §8, §12, §13): the semi-active limit — the optimum over every
//! admissible damping and stiffness history on a fine grid, by direct transcription on the
//! seat-decoupled model and sequential convex programming — replayed in the full vehicle
//! with the multi-fidelity correction loop, beside the parametrised designs.

pub mod scp;
pub mod transcription;

#[cfg(test)]
mod tests;
