//! The starts of a case's certification
//! (docs/design.md#11-certified-optima-and-the-benchmark-protocol): the reference, seeded
//! Latin-hypercube points, the best constant seat of a grid, the replaced best-known file's
//! optimum, for d3 the embedded d1/d2 optima and the constant seat's optimum, and the further
//! batches tried while too few starts reach f*.

use super::*;
use crate::objective::seat::constant_seats;

/// The labelled starts of `case`: reference, Latin hypercube, the best constant seat on a
/// grid ("constant-grid"), the optimum of the best-known file being replaced when it has
/// this case ("previous-best-known"), and for d3 the embedded d1 and d2 optima of `done` and
/// the constant seat's optimum ("constant-seat", Hooke–Jeeves from the grid's best).
pub(super) fn starts(
    ctx: &CaseContext<'_, '_>,
    case: &Case,
    done: &[BestKnown],
) -> Result<Option<Vec<Start>>> {
    let obj = objective(ctx, case)?;
    let (lo, hi) = (obj.lower_bounds().to_vec(), obj.upper_bounds().to_vec());
    let mut out = vec![("reference".to_string(), obj.start())];
    let seed = case_seed(&case.id(), ctx.settings.seed);
    for (k, x) in latin_hypercube(&lo, &hi, ctx.settings.lhs_starts, seed)
        .into_iter()
        .enumerate()
    {
        out.push((format!("lhs-{}", k + 1), x));
    }
    let grid = constant_grid(&obj, case.variables, ctx.settings.constant_grid)?;
    out.push(("constant-grid".to_string(), grid.clone()));
    let inside =
        |x: &[f64]| x.len() == lo.len() && (0..x.len()).all(|i| (lo[i]..=hi[i]).contains(&x[i]));
    if let Some(prior) = ctx.previous.and_then(|f| f.case(&case.id())) {
        if inside(&prior.x_star) {
            out.push(("previous-best-known".to_string(), prior.x_star.clone()));
        }
    }
    if case.variables == VariableSet::D3 {
        let r = obj.start();
        let n = r.len() / 2;
        for prior in done {
            if let Some(x) = embed_in_d3(prior.variables, &prior.x_star, (r[0], r[n])) {
                out.push((format!("{}-optimum", prior.variables), x));
            }
        }
        let constant = ConstantSeat::new(&obj)?;
        let hj = HookeJeeves::default();
        let y0 = vec![grid[0], grid[n]];
        let Some(rec) = run_from(ctx, &constant, y0, &hj, ctx.settings.budget)? else {
            return Ok(None);
        };
        out.push(("constant-seat".to_string(), constant.embed(&rec.x_best)));
    }
    Ok(Some(out))
}

/// Further batches of starts tried when fewer starts than the certificate asks for reach f*
/// (docs/design.md#11-certified-optima-and-the-benchmark-protocol: evidence that f* is not one
/// start's luck). The first is a fresh Latin hypercube of `lhs_starts` points (its own seed), for
/// d3 with the d1 and d2 optima together; the second hops from the best point so far (basin
/// hopping: `lhs_starts` points displaced by up to `hop_radius` of the box in every coordinate, a
/// Latin hypercube of displacements, clipped to the box), which both searches the neighbouring
/// basins and, when the hops fall back to f*, shows that its basin is not a needle. A case whose
/// first starts pass never runs them; the case file names every start.
pub const EXTRA_START_BATCHES: usize = 2;

/// Batch `batch` of the further starts (labels continue from `next_lhs`): a fresh Latin
/// hypercube and, for d3, the d1 and d2 optima together (batch 1), or hops from `best`
/// (batch 2).
pub(super) fn extra_starts(
    ctx: &CaseContext<'_, '_>,
    case: &Case,
    done: &[BestKnown],
    batch: usize,
    next_lhs: &mut usize,
    best: &[f64],
) -> Result<Vec<Start>> {
    let obj = objective(ctx, case)?;
    let (lo, hi) = (obj.lower_bounds().to_vec(), obj.upper_bounds().to_vec());
    let seed = case_seed(&case.id(), ctx.settings.seed.wrapping_add(batch as u64));
    if batch >= 2 {
        return Ok(hops(
            best,
            &lo,
            &hi,
            ctx.settings.hop_radius,
            ctx.settings.lhs_starts,
            seed,
        )
        .into_iter()
        .enumerate()
        .map(|(k, x)| (format!("hop-{}", k + 1), x))
        .collect());
    }
    let mut out = Vec::new();
    for x in latin_hypercube(&lo, &hi, ctx.settings.lhs_starts, seed) {
        out.push((format!("lhs-{next_lhs}"), x));
        *next_lhs += 1;
    }
    if case.variables == VariableSet::D3 && batch == 1 {
        let optimum = |set: VariableSet| {
            done.iter()
                .find(|b| b.variables == set)
                .map(|b| b.x_star.clone())
        };
        if let (Some(d), Some(c)) = (optimum(VariableSet::D1), optimum(VariableSet::D2)) {
            out.push(("d1+d2-optima".to_string(), [d, c].concat()));
        }
    }
    Ok(out)
}

/// `count` points displaced from `centre` by a Latin hypercube of displacements in
/// ±`radius`·(hi − lo), clipped to the box [lo, hi].
pub(super) fn hops(
    centre: &[f64],
    lo: &[f64],
    hi: &[f64],
    radius: f64,
    count: usize,
    seed: u64,
) -> Vec<Vec<f64>> {
    let span: Vec<f64> = lo.iter().zip(hi).map(|(l, h)| radius * (h - l)).collect();
    let neg: Vec<f64> = span.iter().map(|s| -s).collect();
    latin_hypercube(&neg, &span, count, seed)
        .into_iter()
        .map(|dx| {
            (0..centre.len())
                .map(|i| (centre[i] + dx[i]).clamp(lo[i], hi[i]))
                .collect()
        })
        .collect()
}

/// The constant seat of `variables` with the lowest criterion on a grid of `points` values
/// per free parameter, each from its lower to its upper bound (bounds included, so the
/// corners are among them): the damping for d1, the stiffness for d2, both for d3 (points²
/// seats). The other parameter stays at its reference, as in the case itself. The grid's
/// simulations run in parallel.
pub(super) fn constant_grid(
    obj: &SeatObjective<'_>,
    variables: VariableSet,
    points: usize,
) -> Result<Vec<f64>> {
    let (lo, hi) = (obj.lower_bounds(), obj.upper_bounds());
    let mut candidates = constant_seats(variables, lo, hi, points);
    let values: Vec<f64> = candidates
        .par_iter()
        .map(|x| obj.value(x))
        .collect::<std::result::Result<_, _>>()?;
    let best = (0..values.len())
        .min_by(|&a, &b| values[a].total_cmp(&values[b]))
        .ok_or_else(|| StudyError::Results("empty constant-seat grid".into()))?;
    Ok(candidates.swap_remove(best))
}

/// The best criterion per start (over its optimisers), in start order.
pub(super) fn group_by_start(runs: &[Finished]) -> Vec<f64> {
    let mut labels: Vec<&str> = Vec::new();
    let mut bests: Vec<f64> = Vec::new();
    for (r, _) in runs {
        match labels.iter().position(|l| *l == r.start) {
            Some(i) => bests[i] = bests[i].min(r.best),
            None => {
                labels.push(&r.start);
                bests.push(r.best);
            }
        }
    }
    bests
}

#[cfg(test)]
mod tests {
    use super::hops;

    #[test]
    fn hops_stay_in_the_box_and_within_the_radius() {
        let (lo, hi) = ([0.0, 10.0, -1.0], [1.0, 20.0, 1.0]);
        let centre = [0.95, 15.0, -1.0];
        let pts = hops(&centre, &lo, &hi, 0.2, 4, 7);
        assert_eq!(pts.len(), 4);
        for p in &pts {
            for i in 0..3 {
                assert!(lo[i] <= p[i] && p[i] <= hi[i], "{p:?}");
                assert!(
                    (p[i] - centre[i]).abs() <= 0.2 * (hi[i] - lo[i]) + 1e-12,
                    "{p:?}"
                );
            }
        }
        // A Latin hypercube of displacements: in the unclipped coordinate every quarter of
        // [−2, 2] holds one hop.
        let mut strata: Vec<usize> = pts
            .iter()
            .map(|p| (((p[1] - 15.0) + 2.0) / 1.0).floor() as usize)
            .collect();
        strata.sort();
        assert_eq!(strata, [0, 1, 2, 3]);
        assert_ne!(pts, hops(&centre, &lo, &hi, 0.2, 4, 8));
    }
}
