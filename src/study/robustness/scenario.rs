//! The scenarios of the robustness study (docs/design.md#13-robustness-and-real-time-alternatives)
//! and one design's run on one of them: speed, bump arrival time, bump height and driver mass off
//! the design case, and ISO 8608 random roads; metrics Ω_ref, Ω2, a_w, VDV, ISO 2631-5 S_ed, SEAT,
//! peak and the relative seat travel against the end stops.

use crate::study::error::{Result, StudyError};
use serde::{Deserialize, Serialize};

use super::definition::{Bump, Design, RobustnessStudy};
use super::designs::DesignSet;
use crate::model::Model;
use crate::objective::{seat_value_of_signals, Metrics, Scoring};
use crate::simulation::any_road::simulate_on_road;
use crate::simulation::integrator::TimeGrid;
use crate::simulation::manoeuvre::{front_contact_x, step_for_speed, Manoeuvre, ManoeuvreSettings};
use crate::simulation::random_road::{IsoRoadSettings, RoadClass, TwoTrackRoad};
use crate::simulation::road::{BumpShape, HeightProfile};
use crate::simulation::seat::SeatSchedule;
use crate::simulation::signals::{col, Signals};
use crate::study::design_case::bump_shape;

pub use crate::study::design_case::{design_manoeuvre_settings, scenario_model, DESIGN_DURATION};

/// The group a scenario belongs to (one table and figure each).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Group {
    /// Speed off the design speed.
    Speed,
    /// Bump arrival time off the design.
    Arrival,
    /// Bump height scaled.
    Height,
    /// Driver mass off the nominal.
    Driver,
    /// ISO 8608 random road.
    RandomRoad,
}

/// One scenario.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Scenario {
    /// Id (file names, tables).
    pub id: String,
    /// Group.
    pub group: Group,
    /// The bump (None on a random road).
    pub bump: Option<Bump>,
    /// Speed, km/h.
    pub speed_kmh: f64,
    /// Arrival shift of the bump, s (positive: later).
    pub arrival_shift_s: f64,
    /// Bump height factor.
    pub height_factor: f64,
    /// Driver mass, kg.
    pub driver_mass_kg: f64,
    /// Random road class.
    pub road_class: Option<RoadClass>,
}

/// Every scenario of the study, in table order.
pub fn scenarios(study: &RobustnessStudy) -> Vec<Scenario> {
    let nominal = |group, bump: Bump, id: String| Scenario {
        id,
        group,
        bump: Some(bump),
        speed_kmh: study.design_speed_kmh,
        arrival_shift_s: 0.0,
        height_factor: 1.0,
        driver_mass_kg: study.nominal_driver_mass_kg,
        road_class: None,
    };
    let mut out = Vec::new();
    for &bump in &study.bumps {
        let b = bump.name();
        for &v in &study.speeds_kmh {
            out.push(Scenario {
                speed_kmh: v,
                ..nominal(Group::Speed, bump, format!("{b}-speed-{v}"))
            });
        }
        for &s in &study.arrival_shifts_s {
            out.push(Scenario {
                arrival_shift_s: s,
                ..nominal(Group::Arrival, bump, format!("{b}-arrival-{s:+}"))
            });
        }
        for &f in &study.height_factors {
            out.push(Scenario {
                height_factor: f,
                ..nominal(Group::Height, bump, format!("{b}-height-x{f}"))
            });
        }
        for &m in &study.driver_masses_kg {
            out.push(Scenario {
                driver_mass_kg: m,
                ..nominal(Group::Driver, bump, format!("{b}-driver-{m}kg"))
            });
        }
    }
    for &class in &study.road_classes {
        for &v in &study.road_speeds_kmh {
            out.push(Scenario {
                id: format!("road-{}-{v}", class.name()),
                group: Group::RandomRoad,
                bump: None,
                speed_kmh: v,
                arrival_shift_s: 0.0,
                height_factor: 1.0,
                driver_mass_kg: study.nominal_driver_mass_kg,
                road_class: Some(class),
            });
        }
    }
    out
}

/// One design's result on one scenario.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Outcome {
    /// The design.
    pub design: Design,
    /// Criteria of the seat acceleration (over the scored window).
    pub metrics: Metrics,
    /// Largest |z − z(0)| of the seat coordinate, m.
    pub travel_m: f64,
    /// Whether the travel exceeds the end stops.
    pub end_stop_hit: bool,
    /// SEAT value (ISO 10326-1) over the scored window, on the floor motion the run recorded
    /// (None where the floor did not move or in records written before it was scored).
    #[serde(default)]
    pub seat_value: Option<f64>,
}

/// A scenario's outcomes for every applicable design.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ScenarioResult {
    /// The scenario.
    pub scenario: Scenario,
    /// Inputs key for reuse.
    pub key: String,
    /// Scored window [t_start, t_end], s.
    pub window_s: (f64, f64),
    /// One per applicable design, in the study's order.
    pub outcomes: Vec<Outcome>,
    /// CPU seconds.
    pub cpu_seconds: f64,
}

/// The seat of `design` on a bump scenario. The distance schedule's node times are mapped
/// from the design case's time axis to this scenario's, about the front tyres' arrival at the
/// bump's leading edge: t' = t'_a + (t − t_a)·v₀/v (constant-speed preview).
fn bump_seat(design: Design, set: &DesignSet, timing: (f64, f64, f64)) -> Result<SeatSchedule> {
    let (arrival_design, arrival, speed_ratio) = timing;
    Ok(match design {
        Design::Reference => SeatSchedule::constant(set.reference.0, set.reference.1),
        Design::Passive => SeatSchedule::constant(set.passive.0, set.passive.1),
        Design::TimeSchedule => set.time_schedule()?,
        Design::DistanceSchedule => {
            let s = set.time_schedule()?;
            let times = s.node_times();
            let mapped = times
                .iter()
                .map(|&t| arrival + (t - arrival_design) * speed_ratio)
                .collect();
            let stiffness = times.iter().map(|&t| s.stiffness(t)).collect();
            let damping = times.iter().map(|&t| s.damping(t)).collect();
            SeatSchedule::from_nodes(mapped, stiffness, damping).map_err(StudyError::Design)?
        }
        d => set.semi_active(d).expect("a semi-active design"),
    })
}

/// Runs every design of the study that applies on `scenario`; `designs` holds the design
/// sets of the bumps (the random roads use `study.road_design_case`'s).
pub fn run_scenario(
    study: &RobustnessStudy,
    scenario: &Scenario,
    designs: &[DesignSet],
    key: &str,
) -> Result<ScenarioResult> {
    let cpu = cpu_time::ThreadTime::now();
    let model = scenario_model(
        scenario.speed_kmh,
        scenario.driver_mass_kg,
        study.nominal_driver_mass_kg,
    )?;
    let v = scenario.speed_kmh / 3.6;
    let v0 = study.design_speed_kmh / 3.6;
    let case = scenario.bump.unwrap_or(study.road_design_case);
    let set = designs
        .iter()
        .find(|d| d.bump == case)
        .ok_or_else(|| StudyError::Results(format!("no designs for the {} bump", case.name())))?;
    let mut outcomes = Vec::new();
    let window;
    if let Some(bump) = scenario.bump {
        let base = design_manoeuvre_settings();
        let settings = ManoeuvreSettings {
            step: step_for_speed(scenario.speed_kmh),
            duration: (DESIGN_DURATION * v0 / v).max(DESIGN_DURATION),
            bump_distance: base.bump_distance + v * scenario.arrival_shift_s,
            ..base
        };
        let shape = scaled(bump_shape(bump), scenario.height_factor);
        // ETDRK4 where an RK4 setting would be unstable (the lowest speeds).
        let m = Manoeuvre::with_bump(&model, shape, &settings)?.with_stable_integrator();
        let timing = (base.bump_distance / v0, settings.bump_distance / v, v0 / v);
        window = (0.0, settings.duration);
        for &design in &study.designs {
            let run = m.simulate(&bump_seat(design, set, timing)?)?;
            outcomes.push(outcome(study, &model, design, &run.signals, window));
        }
    } else {
        let class = scenario.road_class.expect("a random road");
        let flat = HeightProfile::flat(-20.0, 20.0)?;
        let lead = 2.0; // m from the front tyres to the road's start
        let mut settings = design_manoeuvre_settings();
        settings.duration = (lead + study.road_length_m - 1.0) / v;
        settings.step = step_for_speed(scenario.speed_kmh);
        let m = Manoeuvre::on_profile(&model, &flat, &settings)?.with_stable_integrator();
        let x0 = front_contact_x(&model, &flat, &m.initial)? + lead;
        let road_settings = IsoRoadSettings::new(class, study.road_seed, x0, study.road_length_m);
        let road = TwoTrackRoad::iso8608(&road_settings)?;
        // Scored once the fade-in has passed under the rear axle too (wheelbase < 6 m).
        window = ((lead + road_settings.ramp_in + 6.0) / v, settings.duration);
        for &design in study.designs.iter().filter(|d| !d.needs_bump()) {
            let seat = bump_seat(design, set, (0.0, 0.0, 1.0))?;
            let run = simulate_on_road(&m, &road, &seat)?;
            outcomes.push(outcome(study, &model, design, &run.signals, window));
        }
    }
    Ok(ScenarioResult {
        scenario: scenario.clone(),
        key: key.to_string(),
        window_s: window,
        outcomes,
        cpu_seconds: cpu.elapsed().as_secs_f64(),
    })
}

/// The bump with its height scaled.
pub fn scaled(shape: BumpShape, factor: f64) -> BumpShape {
    match shape {
        BumpShape::Smooth { height, length } => BumpShape::Smooth {
            height: height * factor,
            length,
        },
        BumpShape::Sharp {
            height,
            up_ramp,
            top,
            down_ramp,
        } => BumpShape::Sharp {
            height: height * factor,
            up_ramp,
            top,
            down_ramp,
        },
    }
}

/// Metrics over the window and the seat travel over the whole run.
fn outcome(
    study: &RobustnessStudy,
    model: &Model,
    design: Design,
    s: &Signals,
    window: (f64, f64),
) -> Outcome {
    let times = s.column(col::TIME);
    let acc = s.column(col::SEAT_ACC);
    let first = times.partition_point(|&t| t < window.0 - 1e-9);
    let a = &acc[first..];
    // The window's own uniform grid (the paper's n_e = 10, C = 1).
    let grid = TimeGrid {
        step: times.get(1).map_or(1e-3, |t1| t1 - times[0]),
        steps: a.len().saturating_sub(1),
    };
    let metrics = Scoring::paper(&grid).metrics(a);
    let seat = model
        .seat
        .as_ref()
        .map(|st| &model.coordinates[st.coordinate]);
    let column = seat.and_then(|name| s.index(&format!("q_{name}_m")));
    let travel_m = column.map_or(0.0, |c| {
        let z = s.column(c);
        z.iter().fold(0.0, |m: f64, v| m.max((v - z[0]).abs()))
    });
    Outcome {
        design,
        metrics,
        travel_m,
        end_stop_hit: travel_m > study.end_stop_m,
        seat_value: seat_value_of_signals(s, first).filter(|v| v.is_finite()),
    }
}
