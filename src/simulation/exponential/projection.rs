//! The projections of the step's vectors onto the linear part's modes and the update back,
//! all modes in one pass over the coordinates, bit for bit a dot product per pair.

/// The truck's tyre count, for which [`SlipLinearPart::combine`] and
/// [`SlipLinearPart::remainder`] form all projections in one pass (other counts take a loop
/// per mode, with the same arithmetic).
pub(super) const TYRES: usize = 4;

/// z[k][j] = Ĝ_kᵀ r_j for the M modes (rows of `g`, length `n`) and the K vectors `r`, all in
/// one pass over the coordinates: each sum runs in coordinate order from −0 as `Iterator::sum`
/// does (so bit for bit a dot product per pair), but the M·K sums advance side by side
/// instead of one latency-bound chain after another.
#[inline(always)]
pub(super) fn project<const M: usize, const K: usize>(
    g: &[f64],
    n: usize,
    r: [&[f64]; K],
) -> [[f64; K]; M] {
    let g: [&[f64]; M] = std::array::from_fn(|k| &g[k * n..][..n]);
    let r = r.map(|r| &r[..n]);
    let mut z = [[-0.0; K]; M];
    for i in 0..n {
        for (zk, gk) in z.iter_mut().zip(&g) {
            for (zkj, rj) in zk.iter_mut().zip(&r) {
                *zkj += gk[i] * rj[i];
            }
        }
    }
    z
}

/// out += Σ_k c_k Û_k (rows of `u`, length `n`), the modes added to each entry in order k =
/// 0, 1, … as M passes, one per mode, would.
#[inline(always)]
pub(super) fn update<const M: usize>(u: &[f64], n: usize, c: &[f64; M], out: &mut [f64]) {
    let u: [&[f64]; M] = std::array::from_fn(|k| &u[k * n..][..n]);
    for (i, o) in out[..n].iter_mut().enumerate() {
        for (uk, ck) in u.iter().zip(c) {
            *o += ck * uk[i];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The one-pass projections and update give bit for bit what a dot product per (mode,
    /// vector) pair and one pass per mode give (values of mixed sign and magnitude).
    #[test]
    fn projections_in_one_pass_are_the_per_pair_dot_products_bit_for_bit() {
        let n = 20;
        let value = |seed: usize| {
            let x = (seed as f64 * 0.754_877_666).sin();
            x * 10f64.powi((seed % 7) as i32 - 3)
        };
        let g: Vec<f64> = (0..TYRES * n).map(value).collect();
        let u: Vec<f64> = (0..TYRES * n).map(|i| value(i + 1000)).collect();
        let r: Vec<Vec<f64>> = (0..3)
            .map(|j| (0..n).map(|i| value(i + 2000 + 100 * j)).collect())
            .collect();
        let z = project::<TYRES, 3>(&g, n, [&r[0], &r[1], &r[2]]);
        for (k, zk) in z.iter().enumerate() {
            for (j, zkj) in zk.iter().enumerate() {
                let dot: f64 = g[k * n..][..n].iter().zip(&r[j]).map(|(a, b)| a * b).sum();
                assert_eq!(zkj.to_bits(), dot.to_bits(), "mode {k}, vector {j}");
            }
        }
        let c = [1.5, -0.25, 3.0e-3, -7.0e2];
        let mut one_pass: Vec<f64> = (0..n).map(|i| value(i + 3000)).collect();
        let mut per_mode = one_pass.clone();
        update(&u, n, &c, &mut one_pass);
        for (k, ck) in c.iter().enumerate() {
            for (o, &ui) in per_mode.iter_mut().zip(&u[k * n..][..n]) {
                *o += ck * ui;
            }
        }
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&one_pass), bits(&per_mode));
    }
}
