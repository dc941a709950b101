//! The φ-functions of exponential integrators, φ_0 … φ_4 of a real argument.

/// φ_k(x) for k = 0..=4 (φ_0 = eˣ, φ_(k+1)(x) = (φ_k(x) − 1/k!)/x), for real x ≤ 0.
pub fn phi_functions(x: f64) -> [f64; 5] {
    const INV_FACT: [f64; 5] = [1.0, 1.0, 0.5, 1.0 / 6.0, 1.0 / 24.0];
    if x.abs() > 1.0 {
        let mut p = [x.exp(), 0.0, 0.0, 0.0, 0.0];
        for k in 0..4 {
            p[k + 1] = (p[k] - INV_FACT[k]) / x;
        }
        return p;
    }
    // φ_k(x) = Σ_j x^j / (j + k)!: Horner over 20 terms (|x| ≤ 1: error < 1e-19).
    let mut p = [0.0; 5];
    for (k, pk) in p.iter_mut().enumerate() {
        let mut s = 0.0;
        for j in (0..20).rev() {
            // 1/(j + k)! = (1/k!) / ((k+1)…(k+j)).
            s = 1.0 + s * x / (j + k + 1) as f64;
        }
        *pk = s * INV_FACT[k];
    }
    p
}

#[cfg(test)]
mod tests {
    use super::*;

    /// φ_1..φ_3 in closed form.
    fn closed_form(x: f64) -> [f64; 4] {
        let e = x.exp();
        [
            e,
            (e - 1.0) / x,
            (e - 1.0 - x) / (x * x),
            (e - 1.0 - x - 0.5 * x * x) / (x * x * x),
        ]
    }

    #[test]
    fn phi_functions_match_their_closed_forms_on_both_branches() {
        for x in [-0.5, -0.999, -1.001, -3.0, -40.0] {
            let p = phi_functions(x);
            for (k, c) in closed_form(x).iter().enumerate() {
                assert!((p[k] - c).abs() < 1e-12, "φ_{k}({x}) = {} vs {c}", p[k]);
            }
        }
        assert_eq!(phi_functions(0.0), [1.0, 1.0, 0.5, 1.0 / 6.0, 1.0 / 24.0]);
    }
}
