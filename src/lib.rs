//! # seatopt — ride-comfort dynamic optimisation of a driver seat
//!
//! A 12-body model of a rescue fire-fighting truck in joint coordinates and homogeneous
//! transformations (the paper *Driver comfort improvement by a selection of optimal springing
//! of a seat*, §2; docs/design.md#1-multibody-formalism), driven over a speed bump; the
//! driver-seat acceleration is scored by the paper's criteria (eq. 16, 17, 22, 23) and
//! time-varying seat damping and stiffness are optimised by several methods behind one
//! trait.
//!
//! Layers (dependencies run one way):
//! - [`model`]: the vehicle as data — a validated kinematic tree read from TOML.
//! - [`simulation`]: dynamics (trace and recursive formulations), road and contact, Fiala
//!   tyres, drive, the equilibrium, the integrators (ETDRK4 by default, the paper's RK4),
//!   signals, the seat-decoupled model and the sampled controller interface.
//! - [`objective`]: decision variables, criteria, penalties, the [`objective::Objective`] trait.
//! - [`optimise`]: the optimisers behind one trait; they see only an `Objective`.
//! - [`control`]: seat controllers on the simulation's sampled interface, the optimal-control
//!   problem of the seat and its solver.
//! - [`study`]: the commands and studies — the paper's analysis and the optimiser comparison,
//!   certified optima, robustness, the training set, the semi-active limit.
//! - [`figures`]: SVG plots from plain series.

pub mod control;
pub mod error;
pub mod figures;
pub mod model;
pub mod objective;
pub mod optimise;
pub mod simulation;
pub mod study;

/// Whether this CPU runs what the crate was compiled for: on x86-64 the repository builds for
/// x86-64-v3 (AVX2, FMA, BMI; `.cargo/config.toml`, Intel since 2013, AMD since 2015), and a
/// CPU without those would stop at the first such instruction with no message. `Err` names
/// what is missing and how to build for this CPU instead. The `study` binary and the Python
/// module call it first.
pub fn check_cpu() -> Result<(), String> {
    #[cfg(all(target_arch = "x86_64", target_feature = "avx2"))]
    {
        use std::arch::is_x86_feature_detected as has;
        cpu_verdict(&[
            ("avx2", has!("avx2")),
            ("fma", has!("fma")),
            ("bmi1", has!("bmi1")),
            ("bmi2", has!("bmi2")),
            ("lzcnt", has!("lzcnt")),
            ("movbe", has!("movbe")),
            ("f16c", has!("f16c")),
        ])
    }
    #[cfg(not(all(target_arch = "x86_64", target_feature = "avx2")))]
    Ok(())
}

/// [`check_cpu`]'s verdict from each instruction-set feature the build uses and whether the
/// CPU has it.
#[cfg_attr(
    not(all(target_arch = "x86_64", target_feature = "avx2")),
    allow(dead_code)
)]
fn cpu_verdict(features: &[(&str, bool)]) -> Result<(), String> {
    let missing: Vec<&str> = features
        .iter()
        .filter_map(|&(name, present)| (!present).then_some(name))
        .collect();
    if missing.is_empty() {
        return Ok(());
    }
    Err(format!(
        "this build of seatopt is for x86-64-v3 CPUs (.cargo/config.toml) and this CPU lacks {}; \
         rebuild for it with RUSTFLAGS=\"-C target-cpu=native\" (results are the same bit for bit)",
        missing.join(", ")
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_cpu_check_passes_here_and_names_what_a_cpu_lacks() {
        // The tests run on the CPU they were built for, so it has everything the build uses.
        assert_eq!(check_cpu(), Ok(()));
        assert_eq!(cpu_verdict(&[("avx2", true), ("fma", true)]), Ok(()));
        let e = cpu_verdict(&[("avx2", false), ("fma", true), ("bmi2", false)]).unwrap_err();
        assert!(e.contains("lacks avx2, bmi2;"), "{e}");
        assert!(e.contains("RUSTFLAGS=\"-C target-cpu=native\""), "{e}");
    }
}
