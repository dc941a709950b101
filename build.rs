//! Records the optimisation level the package is compiled at (cargo's `OPT_LEVEL`), so that the
//! `study` binary can say at start-up when it was built without optimisation.

fn main() {
    let level = std::env::var("OPT_LEVEL").unwrap_or_else(|_| "unknown".to_owned());
    println!("cargo:rustc-env=SEATOPT_OPT_LEVEL={level}");
    println!("cargo:rerun-if-changed=build.rs");
}
