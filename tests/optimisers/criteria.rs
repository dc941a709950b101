//! The paper's criteria of a linear signal (eq. 16, 17, 22): SCP against a fine grid and,
//! at a realistic size, against L-BFGS.

use super::problems::*;

#[test]
fn scp_omega2_agrees_with_a_fine_grid() {
    let p = linear_signal(CriterionForm::Omega2 {
        c: 1.0,
        duration: 3.0,
    });
    let (x_grid, f_grid) = grid_minimum(&p);
    let r = run(&Scp::default(), &p, Budget::simulations(500.0));
    assert!(
        r.criterion_best <= f_grid * (1.0 + 1e-9),
        "{} vs grid {f_grid}",
        r.criterion_best
    );
    assert!(r.criterion_best >= f_grid * (1.0 - 1e-4));
    assert!(
        dist(&r.x_best, &x_grid) < 2e-3,
        "{:?} vs {x_grid:?}",
        r.x_best
    );
    let lb = run(&Lbfgs::default(), &p, Budget::simulations(500.0));
    assert!((lb.criterion_best - r.criterion_best).abs() < 1e-6 * r.criterion_best);
}

#[test]
fn scp_omega1_and_omega_ref_improve_towards_the_grid_minimum() {
    for form in [
        CriterionForm::Omega1 { c: 1.0 },
        CriterionForm::OmegaRef { duration: 3.0 },
    ] {
        let p = linear_signal(form);
        let (_, f_grid) = grid_minimum(&p);
        let r = run(&Scp::default(), &p, Budget::simulations(500.0));
        eprintln!("{form:?}: grid {f_grid}");
        assert!(r.criterion_best < r.criterion_start);
        assert!(
            r.criterion_best <= f_grid * 1.005,
            "{form:?}: {} vs grid {f_grid}",
            r.criterion_best
        );
    }
}

/// Ω2 at a realistic size (3001 samples, 30 variables, one SOC per sample): SCP and L-BFGS
/// agree (Ω2 of an affine signal is convex, so both must find its minimum).
#[test]
fn scp_omega2_at_realistic_size_agrees_with_lbfgs() {
    let n = 30;
    let t: Vec<f64> = (0..3001).map(|k| k as f64 * 0.001).collect();
    let b: Vec<f64> = t
        .iter()
        .map(|t| 8.0 * (9.0 * t).sin() * (-t).exp() + 2.0 * (31.0 * t).sin())
        .collect();
    let m = DMatrix::from_fn(3001, n, |r, c| {
        let d = (t[r] - 0.1 * (c + 1) as f64) / 0.15;
        (-d * d).exp() * (5.0 + c as f64) * (9.0 * t[r]).sin() * 0.3
    });
    let form = CriterionForm::Omega2 {
        c: 1.0,
        duration: 3.0,
    };
    let (lo, hi, x0) = (vec![-1.0; n], vec![1.0; n], vec![0.0; n]);
    let p = linear(b, m, lo, hi, x0, form, trapezoid_weights(&t));
    let scp = run(&Scp::default(), &p, Budget::simulations(2000.0));
    let lb = run(&Lbfgs::default(), &p, Budget::simulations(20000.0));
    assert!((scp.criterion_best - lb.criterion_best).abs() < 1e-7 * lb.criterion_best);
    assert!(scp.criterion_best < 0.7 * scp.criterion_start && scp.evaluations < 300.0);
}
