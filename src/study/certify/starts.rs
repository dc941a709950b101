//! The starts of a case's certification (DESIGN §11): the reference, seeded Latin-hypercube
//! points, for d3 the embedded d1/d2 optima and the best constant seat, and the further
//! batches tried while too few starts reach f*.

use super::*;

/// The labelled starts of `case`: reference, Latin hypercube, and for d3 the embedded d1
/// and d2 optima of `done` and the best constant seat.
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
        let Some(rec) = run_from(ctx, &constant, constant.start(), &hj, ctx.settings.budget)?
        else {
            return Ok(None);
        };
        out.push(("constant-seat".to_string(), constant.embed(&rec.x_best)));
    }
    Ok(Some(out))
}

/// Further batches of starts tried when fewer starts than the certificate asks for reach f*
/// (DESIGN §11: evidence that f* is not one start's luck): each batch is a fresh Latin
/// hypercube of `lhs_starts` points (its own seed), and for d3 the first batch also starts
/// from the d1 and d2 optima together. A case whose first starts pass never runs them.
pub const EXTRA_START_BATCHES: usize = 2;

/// Batch `batch` of the further starts: a fresh Latin hypercube (labels continue from
/// `next_lhs`) and, for d3 in the first batch, the d1 and d2 optima together.
pub(super) fn extra_starts(
    ctx: &CaseContext<'_, '_>,
    case: &Case,
    done: &[BestKnown],
    batch: usize,
    next_lhs: &mut usize,
) -> Result<Vec<Start>> {
    let obj = objective(ctx, case)?;
    let (lo, hi) = (obj.lower_bounds().to_vec(), obj.upper_bounds().to_vec());
    let seed = case_seed(&case.id(), ctx.settings.seed.wrapping_add(batch as u64));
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
