//! Cost of one evaluation of A(q) and the bias (velocity + gravity terms) on the default
//! vehicle, by the recursive fast path (CRBA + RNEA) and the paper's trace formulation
//! (docs/design.md#1-multibody-formalism). Target for the recursive one: ≤ 2 µs per evaluation.
//!
//! Run: `cargo bench --bench dynamics -- --warm-up-time 1 --measurement-time 3`.

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use seatopt::model::Model;
use seatopt::simulation::recursive;
use seatopt::simulation::trace::trace_dynamics;
use seatopt::simulation::Workspace;

/// A representative driving state: frame at ride height, pitched and rolled a little,
/// moving at 10 km/h with the wheels rolling (ω ≈ v / R), axles and cabin displaced.
fn state(model: &Model) -> (Vec<f64>, Vec<f64>) {
    let mut q = vec![0.0; model.dof()];
    let mut qd = vec![0.0; model.dof()];
    let mut set = |name: &str, position: f64, rate: f64| {
        let i = model
            .coordinate_index(name)
            .expect("default vehicle coordinate");
        q[i] = position;
        qd[i] = rate;
    };
    set("x1", 1.0, 2.78);
    set("z1", 0.41, 0.05);
    set("theta1", 0.01, 0.1);
    set("phi1", 0.005, -0.05);
    set("z4", -0.02, 0.2);
    set("theta4", 0.002, 0.02);
    set("z5", -0.015, -0.1);
    set("theta8", 0.3, 5.35);
    set("theta9", 0.3, 5.35);
    set("theta10", 0.3, 5.35);
    set("theta11", 0.3, 5.35);
    set("theta2", 0.01, 0.05);
    set("z3", -0.01, 0.2);
    (q, qd)
}

fn dynamics(c: &mut Criterion) {
    let model = Model::default_vehicle();
    let (q, qd) = state(&model);
    let mut ws = Workspace::new(&model);
    let mut group = c.benchmark_group("a_plus_bias");
    group.bench_function("recursive", |b| {
        b.iter(|| {
            recursive::dynamics(&model, &mut ws, black_box(&q), black_box(&qd));
            black_box(ws.bias[0])
        })
    });
    group.bench_function("trace", |b| {
        b.iter(|| trace_dynamics(&model, black_box(&q), black_box(&qd)))
    });
    group.finish();
}

criterion_group!(benches, dynamics);
criterion_main!(benches);
