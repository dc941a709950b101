//! Times one 3 s sharp-bump manoeuvre with the reference seat and the default integrator, as
//! `cargo bench --bench simulation` does, but as N runs in one process printing the minimum,
//! the 10th percentile and the median in ms. For comparing two builds on this shared VM:
//! pinned to one core (`taskset -c 0`) and alternated a few times, a build's medians stay
//! within about 1–2 % of each other while the host's load holds, where unpinned criterion
//! runs minutes apart spread by up to 50 % (docs/speed.md).
//!
//! `taskset -c 0 cargo run --release --example manoeuvre_time [N]` (default 100)

use std::time::Instant;

use seatopt::model::Model;
use seatopt::simulation::manoeuvre::{reference_schedule, Manoeuvre, ManoeuvreSettings};
use seatopt::simulation::road::{Bump, Road};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let runs: usize = std::env::args().nth(1).map_or(Ok(100), |s| s.parse())?;
    if runs == 0 {
        return Err("N must be at least 1".into());
    }
    let model = Model::default_vehicle();
    let seat = reference_schedule(&model);
    let m = Manoeuvre::new(
        &model,
        &Road::Bump(Bump::Sharp),
        &ManoeuvreSettings::default(),
    )?;
    let mut ms = Vec::with_capacity(runs);
    for _ in 0..runs {
        let start = Instant::now();
        std::hint::black_box(m.simulate(&seat)?.signals.data.len());
        ms.push(start.elapsed().as_secs_f64() * 1e3);
    }
    ms.sort_by(f64::total_cmp);
    println!(
        "{runs} manoeuvres: min {:.3} ms, p10 {:.3} ms, median {:.3} ms",
        ms[0],
        ms[runs / 10],
        ms[runs / 2]
    );
    Ok(())
}
