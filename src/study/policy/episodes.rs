//! The training roads of the learned policy (docs/policy.md#the-dataset) and one closed-loop
//! episode on each: the preview MPC drives the seat, every control period is recorded.
//!
//! The roads are drawn from a seeded generator and differ from the control study's: bumps of
//! both families with random height, length and ramps, potholes (negative smooth bumps), and
//! ISO 8608 roads of classes A–C on seeds other than the study's, at random speeds, driver
//! masses and bump arrival times.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::control::policy::{
    Example, PolicyController, PolicyFile, PolicyNetwork, Recorder, INPUTS,
};
use crate::objective::CriterionKind;
use crate::simulation::random_road::RoadClass;
use crate::simulation::road::BumpShape;
use crate::study::control::controllers::ControllerKind;
use crate::study::control::definition::ControlStudy;
use crate::study::control::scenario::{prepare_bump, prepare_random_road, Integration};
use crate::study::control::simulate::{build_controller, policy_tracker, run_controlled};
use crate::study::design_case::scenario_model;
use crate::study::error::Result;
use crate::study::robustness::definition::Bump;
use crate::study::robustness::designs::DesignSet;

/// The road of one episode.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum EpisodeRoad {
    /// One bump (or pothole, negative height) of any shape.
    Bump(BumpShape),
    /// An ISO 8608 road.
    Iso {
        /// Class A–D.
        class: RoadClass,
        /// Left track's seed (right: seed + 1).
        seed: u64,
        /// Length, m.
        length_m: f64,
    },
}

/// One episode: a road, a speed, a driver, a criterion.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EpisodeSpec {
    /// Id (file names; the validation split is by episode, that is by road).
    pub id: String,
    /// The criterion the MPC's cost fits.
    pub criterion: CriterionKind,
    /// The road.
    pub road: EpisodeRoad,
    /// Speed, km/h.
    pub speed_kmh: f64,
    /// Driver mass, kg.
    pub driver_mass_kg: f64,
    /// Bump arrival shift, s.
    pub arrival_shift_s: f64,
    /// Whose designs (nominal seat) the MPC runs around.
    pub design_case: Bump,
    /// Whether the episode is in the validation split.
    pub validation: bool,
}

/// How many episodes of which kind.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct EpisodeCounts {
    /// Bumps and potholes per criterion.
    pub bumps: usize,
    /// ISO 8608 roads per criterion.
    pub roads: usize,
}

/// Every `VALIDATION_EVERY`-th episode of each kind, from the second, is held out for
/// validation.
pub const VALIDATION_EVERY: usize = 5;

/// The seeded list of episodes for `criteria` (the same list for the same seed and counts).
pub fn episodes(seed: u64, counts: EpisodeCounts, criteria: &[CriterionKind]) -> Vec<EpisodeSpec> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut out = Vec::new();
    for &criterion in criteria {
        for i in 0..counts.bumps {
            let kind = i % 5; // 2 smooth, 2 sharp, 1 pothole in every 5
            let (road, design_case) = match kind {
                0 | 1 => (
                    BumpShape::Smooth {
                        height: rng.gen_range(0.03..0.12),
                        length: rng.gen_range(0.3..3.0),
                    },
                    Bump::Smooth,
                ),
                2 | 3 => (
                    BumpShape::Sharp {
                        height: rng.gen_range(0.04..0.14),
                        up_ramp: rng.gen_range(0.05..0.4),
                        top: rng.gen_range(0.05..0.8),
                        down_ramp: rng.gen_range(0.05..0.4),
                    },
                    Bump::Sharp,
                ),
                _ => (
                    BumpShape::Smooth {
                        height: -rng.gen_range(0.03..0.10),
                        length: rng.gen_range(0.4..1.5),
                    },
                    Bump::Smooth,
                ),
            };
            out.push(EpisodeSpec {
                id: format!("{}-bump{i:03}", criterion.name()),
                criterion,
                road: EpisodeRoad::Bump(road),
                speed_kmh: rng.gen_range(5.0..30.0),
                driver_mass_kg: rng.gen_range(60.0..120.0),
                arrival_shift_s: rng.gen_range(-0.1..0.1),
                design_case,
                validation: i % VALIDATION_EVERY == 1,
            });
        }
        for i in 0..counts.roads {
            let class = [RoadClass::A, RoadClass::B, RoadClass::C][i % 3];
            out.push(EpisodeSpec {
                id: format!("{}-road{i:03}", criterion.name()),
                criterion,
                road: EpisodeRoad::Iso {
                    class,
                    // Far from the control study's seeds (8608 and its neighbours).
                    seed: 100_000 + rng.gen_range(0..1_000_000u64),
                    length_m: 60.0,
                },
                speed_kmh: rng.gen_range(10.0..40.0),
                driver_mass_kg: rng.gen_range(60.0..120.0),
                arrival_shift_s: 0.0,
                design_case: Bump::Smooth,
                validation: i % VALIDATION_EVERY == 1,
            });
        }
    }
    out
}

/// One recorded episode.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Episode {
    /// What was run.
    pub spec: EpisodeSpec,
    /// The inputs key (a stored episode is reused only if it matches).
    pub key: String,
    /// Sample times, s.
    pub time: Vec<f64>,
    /// Features, one row of [`INPUTS`] per sample.
    pub features: Vec<Vec<f64>>,
    /// The MPC's stiffness per sample, N/m.
    pub stiffness: Vec<f64>,
    /// The MPC's damping per sample, N·s/m.
    pub damping: Vec<f64>,
    /// CPU seconds of the episode.
    pub cpu_seconds: f64,
}

/// Runs the MPC in closed loop on `spec` with the designs `set` and records every period;
/// with a `driver` policy (dataset aggregation) the policy drives and the MPC labels the
/// states it visits.
pub fn run_episode(
    study: &ControlStudy,
    spec: &EpisodeSpec,
    set: &DesignSet,
    driver: Option<&PolicyFile>,
    key: &str,
) -> Result<Episode> {
    let cpu = cpu_time::ThreadTime::now();
    let model = scenario_model(
        spec.speed_kmh,
        spec.driver_mass_kg,
        study.base.nominal_driver_mass_kg,
    )?;
    let prepared = match &spec.road {
        EpisodeRoad::Bump(shape) => prepare_bump(
            study,
            shape.clone(),
            (spec.speed_kmh, spec.arrival_shift_s),
            &model,
            Integration::Study,
        )?,
        EpisodeRoad::Iso {
            class,
            seed,
            length_m,
        } => prepare_random_road(
            (*class, *seed, *length_m),
            spec.speed_kmh,
            &model,
            Integration::Study,
        )?,
    };
    let mpc = build_controller(
        ControllerKind::Mpc,
        study,
        spec.criterion,
        set,
        &prepared,
        None,
    )?;
    let tracker = policy_tracker(study, spec.criterion, set, &prepared)?;
    let driver = match driver {
        Some(file) => Some(PolicyController::new(
            PolicyNetwork::new(file.clone())?,
            tracker.clone(),
        )),
        None => None,
    };
    let mut recorder = Recorder::new(mpc, driver, tracker);
    run_controlled(study, &prepared, &mut recorder)?;
    Ok(episode_of(
        spec,
        key,
        &recorder.examples,
        cpu.elapsed().as_secs_f64(),
    ))
}

fn episode_of(spec: &EpisodeSpec, key: &str, examples: &[Example], cpu_seconds: f64) -> Episode {
    debug_assert!(examples.iter().all(|e| e.features.len() == INPUTS));
    Episode {
        spec: spec.clone(),
        key: key.to_string(),
        time: examples.iter().map(|e| e.time).collect(),
        features: examples.iter().map(|e| e.features.to_vec()).collect(),
        stiffness: examples.iter().map(|e| e.command.stiffness).collect(),
        damping: examples.iter().map(|e| e.command.damping).collect(),
        cpu_seconds,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_episode_list_is_seeded_split_by_road_and_kept_off_the_studys_roads() {
        let counts = EpisodeCounts {
            bumps: 10,
            roads: 5,
        };
        let criteria = [CriterionKind::Omega1, CriterionKind::Omega2];
        let a = episodes(7, counts, &criteria);
        assert_eq!(a, episodes(7, counts, &criteria));
        assert_ne!(a, episodes(8, counts, &criteria));
        assert_eq!(a.len(), 30);
        // One in five of each kind is held out: 2 bumps + 1 road per criterion.
        assert_eq!(a.iter().filter(|e| e.validation).count(), 6);
        let potholes = a
            .iter()
            .filter(|e| matches!(&e.road, EpisodeRoad::Bump(BumpShape::Smooth { height, .. }) if *height < 0.0))
            .count();
        assert_eq!(potholes, 4);
        for e in &a {
            assert!(
                (5.0..30.0).contains(&e.speed_kmh) || matches!(&e.road, EpisodeRoad::Iso { .. })
            );
            if let EpisodeRoad::Iso { seed, .. } = &e.road {
                let seed = *seed;
                assert!(seed >= 100_000, "not the control study's road seed");
            }
            // None is the control study's smooth or sharp bump.
            if let EpisodeRoad::Bump(shape) = &e.road {
                assert!(*shape != Bump::Smooth.shape() && *shape != Bump::Sharp.shape());
            }
        }
    }
}
