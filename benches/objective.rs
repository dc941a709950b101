//! Cost of the seat objective (docs/design.md#7-decision-variables-and-penalties to #9-optimisers)
//! on the sharp bump with Ω2 and the d3 variables (30): one criterion value (one full 3 s
//! simulation) and one full Jacobian by restarted finite differences (a base run plus 30 restarted
//! columns, in parallel). The objective caches its last point, so every iteration perturbs x to
//! make it simulate.
//!
//! Run: `cargo bench --bench objective`.

#[path = "../tests/common/mod.rs"]
mod common;

use common::sharp_bump;
use criterion::{black_box, criterion_group, criterion_main, Criterion};
use seatopt::model::Model;
use seatopt::objective::variables::{VariableSet, VariableSettings};
use seatopt::objective::{CriterionKind, Objective, SeatObjective, SeatObjectiveSettings};

/// A point inside the box, different at every `k`, so no evaluation hits the cache.
fn point(obj: &SeatObjective<'_>, k: usize) -> Vec<f64> {
    let mut x = obj.start();
    for (i, v) in x.iter_mut().enumerate() {
        *v *= 1.0 + 0.1 * ((i as f64) * 0.7 + k as f64 * 0.01).sin();
    }
    x
}

fn objective(c: &mut Criterion) {
    let model = Model::default_vehicle();
    let m = sharp_bump(&model);
    let settings = SeatObjectiveSettings::new(
        CriterionKind::Omega2,
        VariableSettings::new(VariableSet::D3),
    );
    let obj = SeatObjective::new(&m, settings).expect("objective");
    let mut group = c.benchmark_group("objective_sharp_omega2_d3");
    group.sample_size(10);
    let mut k = 0;
    group.bench_function("value", |b| {
        b.iter(|| {
            k += 1;
            black_box(obj.value(&point(&obj, k)).unwrap())
        })
    });
    group.bench_function("jacobian", |b| {
        b.iter(|| {
            k += 1;
            black_box(obj.linearise(&point(&obj, k)).unwrap().jacobian[(0, 0)])
        })
    });
    group.finish();
}

criterion_group!(benches, objective);
criterion_main!(benches);
