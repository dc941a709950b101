//! The benchmark protocol's arithmetic
//! (docs/design.md#11-certified-optima-and-the-benchmark-protocol), after COCO/BBOB and Moré &
//! Wild's data profiles (SIAM J. Optim. 20(1), 2009): targets f_τ relative to the best-known
//! optimum, runtime to a target from a run's history, aRT with failures and its seeded bootstrap 95
//! % interval, data-profile curves, seeded Latin-hypercube starts and the stale-optimum test. Pure
//! functions of numbers: nothing here knows of vehicles or optimisers.

use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// The default target precisions τ.
pub const TAUS: [f64; 3] = [1e-1, 1e-2, 1e-3];

/// One point of a run's history: cost so far and the best feasible criterion so far.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Progress {
    /// CPU seconds spent so far.
    pub cpu_seconds: f64,
    /// Simulation-equivalents spent so far.
    pub simulation_equivalents: f64,
    /// Best unpenalised criterion at a feasible point so far (∞ before the first).
    pub best: f64,
}

/// A cost in both measures.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Spent {
    /// CPU seconds.
    pub cpu_seconds: f64,
    /// Simulation-equivalents.
    pub simulation_equivalents: f64,
}

/// Which cost measure a figure of merit uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Measure {
    /// CPU seconds.
    CpuSeconds,
    /// Simulation-equivalents.
    SimulationEquivalents,
}

impl Spent {
    /// The cost in `measure`.
    pub fn get(&self, measure: Measure) -> f64 {
        match measure {
            Measure::CpuSeconds => self.cpu_seconds,
            Measure::SimulationEquivalents => self.simulation_equivalents,
        }
    }
}

/// f_τ = f* + τ·(f(x₀) − f*).
pub fn target(f_star: f64, f_start: f64, tau: f64) -> f64 {
    f_star + tau * (f_start - f_star)
}

/// The cost at the first history point whose best feasible criterion is ≤ `target`.
pub fn runtime_to_target(history: &[Progress], target: f64) -> Option<Spent> {
    history.iter().find(|p| p.best <= target).map(|p| Spent {
        cpu_seconds: p.cpu_seconds,
        simulation_equivalents: p.simulation_equivalents,
    })
}

/// One run against one target: its runtime to the target (if reached) and all it spent.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Attempt {
    /// Runtime to the target, `None` when the run never reached it.
    pub hit: Option<Spent>,
    /// Everything the run spent.
    pub total: Spent,
}

impl Attempt {
    /// The cost this run adds to aRT: its runtime when it succeeded, else all it spent.
    fn charged(&self, measure: Measure) -> f64 {
        self.hit.unwrap_or(self.total).get(measure)
    }
}

/// aRT: the cost of all runs (runtime to target for successes, everything for failures)
/// divided by the number of successes; ∞ when none succeeded, `None` for no runs.
pub fn average_runtime(runs: &[Attempt], measure: Measure) -> Option<f64> {
    if runs.is_empty() {
        return None;
    }
    let successes = runs.iter().filter(|r| r.hit.is_some()).count();
    let cost: f64 = runs.iter().map(|r| r.charged(measure)).sum();
    Some(if successes == 0 {
        f64::INFINITY
    } else {
        cost / successes as f64
    })
}

/// A 95 % percentile bootstrap interval of aRT: `resamples` resamples of the runs with
/// replacement (ChaCha8 seeded with `seed`); the bounds are the ⌈0.025·B⌉-th and
/// ⌈0.975·B⌉-th smallest resampled aRT (either may be ∞). `None` for no runs.
pub fn bootstrap_interval(
    runs: &[Attempt],
    measure: Measure,
    resamples: usize,
    seed: u64,
) -> Option<(f64, f64)> {
    if runs.is_empty() || resamples == 0 {
        return None;
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut values: Vec<f64> = (0..resamples)
        .map(|_| {
            let (mut cost, mut successes) = (0.0, 0usize);
            for _ in 0..runs.len() {
                let r = &runs[rng.gen_range(0..runs.len())];
                cost += r.charged(measure);
                successes += usize::from(r.hit.is_some());
            }
            if successes == 0 {
                f64::INFINITY
            } else {
                cost / successes as f64
            }
        })
        .collect();
    values.sort_by(f64::total_cmp);
    let rank = |p: f64| ((p * resamples as f64).ceil() as usize).clamp(1, resamples) - 1;
    Some((values[rank(0.025)], values[rank(0.975)]))
}

/// A data profile (Moré & Wild): the fraction of runs that reached the target within each
/// cost, as the corners of a step function: sorted (cost, fraction) for each success.
/// `costs` holds each run's (normalised) runtime to target, `None` for a failure.
pub fn data_profile(costs: &[Option<f64>]) -> Vec<(f64, f64)> {
    let mut hits: Vec<f64> = costs.iter().flatten().copied().collect();
    hits.sort_by(f64::total_cmp);
    let n = costs.len() as f64;
    hits.iter()
        .enumerate()
        .map(|(i, &c)| (c, (i + 1) as f64 / n))
        .collect()
}

/// `count` points of a Latin hypercube in the box [`lower`, `upper`]: in every coordinate
/// each of the `count` equal strata holds exactly one point, placed uniformly inside it.
/// Seeded (ChaCha8), so the same `seed` gives the same points on every machine.
pub fn latin_hypercube(lower: &[f64], upper: &[f64], count: usize, seed: u64) -> Vec<Vec<f64>> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut points = vec![vec![0.0; lower.len()]; count];
    for (j, (&lo, &hi)) in lower.iter().zip(upper).enumerate() {
        let mut strata: Vec<usize> = (0..count).collect();
        strata.shuffle(&mut rng);
        for (p, &s) in points.iter_mut().zip(&strata) {
            let u = (s as f64 + rng.gen::<f64>()) / count as f64;
            p[j] = lo + u * (hi - lo);
        }
    }
    points
}

/// A run that beat the best-known optimum: f* is stale.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Stale {
    /// The stored f*.
    pub f_star: f64,
    /// The better value found.
    pub value: f64,
    /// Who found it (an optimiser name).
    pub found_by: String,
}

/// The lowest of `found` (name, value) that lies below `f_star` by more than
/// `relative_tolerance`·|f*|, if any: then f* is stale.
pub fn stale(f_star: f64, found: &[(String, f64)], relative_tolerance: f64) -> Option<Stale> {
    found
        .iter()
        .filter(|(_, v)| *v < f_star - relative_tolerance * f_star.abs())
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(name, v)| Stale {
            f_star,
            value: *v,
            found_by: name.clone(),
        })
}

/// Figures of merit of one optimiser at one target
/// (docs/design.md#11-certified-optima-and-the-benchmark-protocol).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Merit {
    /// Runs counted.
    pub runs: usize,
    /// Runs that reached the target.
    pub successes: usize,
    /// aRT in CPU seconds (∞ without successes).
    pub art_cpu_seconds: f64,
    /// 95 % bootstrap interval of aRT in CPU seconds.
    pub art_cpu_interval: (f64, f64),
    /// aRT in simulation-equivalents.
    pub art_simulations: f64,
    /// 95 % bootstrap interval of aRT in simulation-equivalents.
    pub art_simulations_interval: (f64, f64),
}

impl Merit {
    /// The figures of merit of `runs` (at least one), with `resamples` bootstrap resamples
    /// seeded by `seed`.
    pub fn of(runs: &[Attempt], resamples: usize, seed: u64) -> Option<Merit> {
        let m = |measure| {
            Some((
                average_runtime(runs, measure)?,
                bootstrap_interval(runs, measure, resamples, seed)?,
            ))
        };
        let (cpu, cpu_ci) = m(Measure::CpuSeconds)?;
        let (sims, sims_ci) = m(Measure::SimulationEquivalents)?;
        Some(Merit {
            runs: runs.len(),
            successes: runs.iter().filter(|r| r.hit.is_some()).count(),
            art_cpu_seconds: cpu,
            art_cpu_interval: cpu_ci,
            art_simulations: sims,
            art_simulations_interval: sims_ci,
        })
    }

    /// Fraction of runs that reached the target.
    pub fn success_fraction(&self) -> f64 {
        self.successes as f64 / self.runs.max(1) as f64
    }
}

#[cfg(test)]
mod tests;
