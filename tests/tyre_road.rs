//! Physics and cross-check tests of the road profile, the contact search and the Fiala tyre
//! (docs/design.md#3-tyre to #4-road-and-contact-point).

use std::io::Write;

use nalgebra::{Vector2, Vector3};
use rand::{Rng, SeedableRng};
use seatopt::error::SimulationError;
use seatopt::model::tyre::TyreParams;
use seatopt::simulation::contact::{contact_point, Contact};
use seatopt::simulation::road::{BumpShape, HeightProfile, RoadSurface, SpeedBump, DEFAULT_DX};
use seatopt::simulation::tyre::{fiala, tyre_axes, TyreKinematics};

const R0: f64 = 0.52;

/// The default truck front tyre of the brief.
fn front_tyre() -> TyreParams {
    TyreParams {
        r0: R0,
        width: 0.33,
        kz: 9e5,
        cz: 2e3,
        cslip: 3.5e5,
        calpha: 1.3e5,
        u_max: 0.9,
        u_min: 0.6,
        rolling_resistance: 0.01,
    }
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol
}

// ---------------------------------------------------------------- road files and settings

fn write_csv(text: &str) -> tempfile::NamedTempFile {
    let mut f = tempfile::NamedTempFile::new().unwrap();
    f.write_all(text.as_bytes()).unwrap();
    f
}

/// Reads `text` as a road file and returns (line, message) of the expected error.
fn road_error(text: &str) -> (usize, String) {
    let f = write_csv(text);
    match HeightProfile::from_csv(f.path()) {
        Err(SimulationError::Road {
            file,
            line,
            message,
        }) => {
            assert_eq!(file, f.path().display().to_string());
            (line, message)
        }
        other => panic!("expected a road error, got {other:?}"),
    }
}

#[test]
fn csv_profile_is_read_as_given() {
    let f = write_csv("# a comment\nx_m,h_m\n0.0,0.0\n0.5,0.02\n2.0, 0.0\n");
    let road = HeightProfile::from_csv(f.path()).unwrap();
    assert_eq!(road.xs(), &[0.0, 0.5, 2.0]);
    assert!(close(road.height(0.25, 7.0), 0.01, 1e-15));
    assert!(close(road.height(1.25, 0.0), 0.01, 1e-15));
    assert_eq!(road.height(-3.0, 0.0), 0.0);
    let g = write_csv("h,note,x\n0.1,a,0\n0.3,b,1\n");
    assert!(close(
        HeightProfile::from_csv(g.path()).unwrap().height_at(0.5),
        0.2,
        1e-15
    ));
}

#[test]
fn csv_non_increasing_x_names_the_line() {
    let (line, message) = road_error("x,h\n0,0\n1,0\n1,0.1\n");
    assert_eq!(line, 4);
    assert!(message.contains("does not increase"), "{message}");
}

#[test]
fn csv_non_finite_or_bad_value_names_the_line() {
    let (line, message) = road_error("x,h\n0,0\n1,inf\n");
    assert_eq!(line, 3);
    assert!(message.contains("not finite"), "{message}");
    let (line, message) = road_error("x,h\n0,0\n1,0\nNaN,0\n");
    assert_eq!(line, 4);
    assert!(message.contains("not finite"), "{message}");
    let (line, message) = road_error("x,h\n0,0\n1,abc\n");
    assert_eq!(line, 3);
    assert!(message.contains("'abc'"), "{message}");
    let (line, _) = road_error("x,h\n0,0\n1\n");
    assert_eq!(line, 3);
}

#[test]
fn csv_missing_column_names_the_header() {
    let (line, message) = road_error("x,height\n0,0\n1,0\n");
    assert_eq!(line, 1);
    assert!(message.contains("missing column 'h'"), "{message}");
    let (line, message) = road_error("0,0\n1,0\n");
    assert_eq!(line, 1);
    assert!(message.contains("missing column 'x'"), "{message}");
}

#[test]
fn csv_needs_two_points() {
    let (line, message) = road_error("x,h\n0,0\n");
    assert_eq!(line, 2);
    assert!(message.contains("at least 2 points"), "{message}");
    let (_, message) = road_error("x,h\n");
    assert!(message.contains("found 0"), "{message}");
    let missing = std::path::Path::new("/nonexistent/road.csv");
    let err = HeightProfile::from_csv(missing).unwrap_err().to_string();
    assert!(
        err.contains("/nonexistent/road.csv") && err.contains("cannot read"),
        "{err}"
    );
}

#[test]
fn bump_settings_deserialise_with_design_defaults() {
    let b: SpeedBump = toml::from_str("").unwrap();
    assert_eq!(b, SpeedBump::default());
    assert_eq!(
        b.shape,
        BumpShape::Smooth {
            height: 0.06,
            length: 0.5
        }
    );
    let b: SpeedBump = toml::from_str("leading_edge = 3.0\nshape = { kind = \"sharp\" }").unwrap();
    assert_eq!(b.leading_edge, 3.0);
    assert_eq!(b.shape, BumpShape::sharp());
    let s: BumpShape = toml::from_str("kind = \"sharp\"\ntop = 0.3").unwrap();
    assert_eq!(s.length(), 0.5);
    assert!(toml::from_str::<BumpShape>("kind = \"smooth\"\nwidth = 1").is_err());
}

#[test]
fn bump_profiles_sample_the_shapes() {
    let smooth = SpeedBump::default()
        .profile(-2.0, 10.0, DEFAULT_DX)
        .unwrap();
    assert!(close(smooth.height_at(1.25), 0.06, 1e-15));
    assert!(close(smooth.height_at(1.125), 0.03, 1e-12));
    assert!(smooth.xs()[0] <= -2.0 && *smooth.xs().last().unwrap() >= 10.0);
    let bad = SpeedBump {
        leading_edge: 1.0,
        shape: BumpShape::Sharp {
            height: 0.1,
            up_ramp: 0.0,
            top: 0.25,
            down_ramp: 0.1,
        },
    };
    let err = bad.profile(0.0, 5.0, DEFAULT_DX).unwrap_err().to_string();
    assert!(err.contains("up_ramp") && err.contains('0'), "{err}");
    let err = SpeedBump::default()
        .profile(0.0, 5.0, -0.01)
        .unwrap_err()
        .to_string();
    assert!(err.contains("dx = -0.01"), "{err}");
}

fn section(road: &HeightProfile, origin: (f64, f64), dir: (f64, f64)) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    let (o, d) = (Vector2::new(origin.0, origin.1), Vector2::new(dir.0, dir.1));
    road.visit_section(o, d, -0.25, 0.25, &mut |s, h| out.push((s, h)));
    out
}

#[test]
fn section_visits_end_points_and_vertices_in_order() {
    let road = HeightProfile::new(vec![0.0, 0.1, 0.2, 0.3], vec![0.0, 1.0, 0.0, 2.0]).unwrap();
    let fwd = section(&road, (0.15, 3.0), (1.0, 0.0));
    let expected = [
        (-0.25, 0.0),
        (-0.15, 0.0),
        (-0.05, 1.0),
        (0.05, 0.0),
        (0.15, 2.0),
        (0.25, 2.0),
    ];
    assert_eq!(fwd.len(), expected.len());
    for (a, b) in fwd.iter().zip(&expected) {
        assert!(
            (a.0 - b.0).abs() < 1e-12 && (a.1 - b.1).abs() < 1e-12,
            "{a:?} vs {b:?}"
        );
    }
    // Backwards: the same points mirrored, still with increasing s.
    let back = section(&road, (0.15, 3.0), (-1.0, 0.0));
    assert!(back.windows(2).all(|w| w[0].0 < w[1].0));
    assert!((back[1].1 - 2.0).abs() < 1e-12 && (back[4].1 - 0.0).abs() < 1e-12);
    // Across the road (direction ⟂ x): only the end points, at the local height.
    let across = section(&road, (0.05, 0.0), (0.0, 1.0));
    assert_eq!(across, vec![(-0.25, 0.5), (0.25, 0.5)]);
}

#[test]
fn sharp_bump_corners_are_exact_for_any_leading_edge() {
    for le in [1.0, 1.003_7] {
        let bump = SpeedBump {
            leading_edge: le,
            shape: BumpShape::sharp(),
        };
        let road = bump.profile(0.0, 3.0, DEFAULT_DX).unwrap();
        for (c, h) in [(0.0, 0.0), (0.1, 0.1), (0.35, 0.1), (0.45, 0.0)] {
            assert!(
                road.xs().iter().any(|&x| (x - (le + c)).abs() < 1e-12),
                "corner {c}"
            );
            assert!((road.height_at(le + c) - h).abs() < 1e-12);
        }
        assert!((road.height_at(le + 0.05) - 0.05).abs() < 1e-12);
        assert_eq!(road.height_at(-5.0), 0.0);
    }
}

// ---------------------------------------------------------------- contact point

fn contact(road: &dyn RoadSurface, x: f64, z: f64) -> Option<Contact> {
    contact_point(road, &Vector3::new(x, 0.4, z), &Vector3::y(), R0)
}

#[test]
fn step_ahead_is_met_at_its_corner_before_the_centre_is_above_it() {
    let road =
        HeightProfile::new(vec![-5.0, 1.0, 1.0 + 1e-6, 5.0], vec![0.0, 0.0, 0.1, 0.1]).unwrap();
    let c = contact(&road, 0.8, 0.5).unwrap();
    assert!((c.point - Vector3::new(1.0 + 1e-6, 0.4, 0.1)).norm() < 1e-12);
    let d = Vector3::new(0.8, 0.4, 0.5) - c.point;
    assert!((c.normal - d / d.norm()).norm() < 1e-12);
    assert!(
        c.normal.x < -0.4 && c.normal.z > 0.0,
        "normal tilted backwards: {:?}",
        c.normal
    );
    assert!(close(c.penetration, R0 - d.norm(), 1e-15));
    // Far enough back, the flat road is closer again.
    let far = contact(&road, 0.4, 0.5).unwrap();
    assert!(close(far.penetration, 0.02, 1e-15) && far.normal.z == 1.0);
}

#[test]
fn sharp_bump_is_felt_on_its_ramp_ahead_of_the_wheel() {
    let road = SpeedBump {
        leading_edge: 1.0,
        shape: BumpShape::sharp(),
    }
    .profile(-2.0, 5.0, DEFAULT_DX)
    .unwrap();
    let c = contact(&road, 0.85, 0.51).unwrap();
    assert!(
        c.point.x > 1.0,
        "contact ahead of the centre: {:?}",
        c.point
    );
    assert!(c.normal.x < 0.0);
    assert!(close(c.point.z, road.height_at(c.point.x), 1e-12));
}

#[test]
fn normal_is_perpendicular_to_a_slope() {
    let road = HeightProfile::new(vec![-10.0, 10.0], vec![-1.0, 1.0]).unwrap();
    let c = contact(&road, 2.0, 0.2 + 0.5).unwrap();
    let tangent = Vector3::new(1.0, 0.0, 0.1).normalize();
    assert!(c.normal.dot(&tangent).abs() < 1e-14);
    assert!(close(c.normal.norm(), 1.0, 1e-15) && c.normal.z > 0.0);
    assert!(close(c.penetration, R0 - 0.5 / 1.01f64.sqrt(), 1e-14));
}

/// Rolls a wheel at fixed centre height over the smooth bump in 1 mm steps. δ is continuous;
/// the contact point and normal are continuous too except where two parts of the section are
/// equally close (the closest point then switches from under the wheel to the bump's flank
/// ahead, and back behind it): at most two such switches.
#[test]
fn penetration_is_continuous_over_a_smooth_bump() {
    let road = SpeedBump::default().profile(-2.0, 5.0, DEFAULT_DX).unwrap();
    let mut prev: Option<Contact> = None;
    let mut switches = 0;
    for i in 0..2000 {
        let c = contact(&road, 0.3 + 1e-3 * i as f64, 0.5).unwrap();
        if let Some(p) = prev {
            // Slope of the bump ≤ 0.06 π / 0.5 ≈ 0.38: δ changes < 0.4 mm per mm.
            assert!((c.penetration - p.penetration).abs() < 4e-4, "step {i}");
            if (c.normal - p.normal).norm() > 1e-2 {
                switches += 1;
                assert!(
                    (c.point - p.point).norm() > 0.1,
                    "normal jump without a switch"
                );
            }
        }
        prev = Some(c);
    }
    assert!(switches <= 2, "{switches} switches");
}

/// Smallest distance from `centre` to the section, by dense sampling of the road height.
fn brute_force_distance(road: &HeightProfile, centre: &Vector3<f64>, dir: (f64, f64)) -> f64 {
    let n = 50_000;
    (0..=n)
        .map(|i| {
            let s = -R0 + 2.0 * R0 * i as f64 / n as f64;
            let (x, y) = (centre.x + s * dir.0, centre.y + s * dir.1);
            let p = Vector3::new(x, y, road.height(x, y));
            (centre - p).norm()
        })
        .fold(f64::INFINITY, f64::min)
}

#[test]
fn closest_point_agrees_with_brute_force() {
    let mut rng = rand::rngs::StdRng::seed_from_u64(7);
    let roads = [
        SpeedBump::default().profile(-2.0, 5.0, DEFAULT_DX).unwrap(),
        SpeedBump {
            leading_edge: 1.003,
            shape: BumpShape::sharp(),
        }
        .profile(-2.0, 5.0, DEFAULT_DX)
        .unwrap(),
    ];
    for road in &roads {
        for _ in 0..60 {
            let yaw: f64 = rng.gen_range(-0.5..0.5);
            let axis = Vector3::new(-yaw.sin(), yaw.cos(), 0.0);
            let centre = Vector3::new(
                rng.gen_range(0.4..2.0),
                rng.gen_range(-1.0..1.0),
                rng.gen_range(0.45..0.6),
            );
            let brute = brute_force_distance(road, &centre, (yaw.cos(), yaw.sin()));
            match contact_point(road, &centre, &axis, R0) {
                Some(c) => {
                    let d = (centre - c.point).norm();
                    assert!(d <= brute + 1e-12 && brute - d < 2e-5, "{d} vs {brute}");
                    assert!(close(c.penetration, R0 - d, 1e-12));
                    assert!(close(c.point.z, road.height(c.point.x, c.point.y), 1e-12));
                    assert!((c.normal - (centre - c.point) / d).norm() < 1e-9);
                }
                None => assert!(brute >= R0 - 2e-5, "missed contact at {brute}"),
            }
        }
    }
}

// ---------------------------------------------------------------- Fiala tyre

fn rolling(delta: f64, vx: f64) -> TyreKinematics {
    TyreKinematics {
        penetration: delta,
        penetration_rate: 0.0,
        vx,
        vy: 0.0,
        omega: vx / (R0 - delta),
    }
}

#[test]
fn pure_rolling_gives_no_slip_force() {
    let f = fiala(&front_tyre(), &rolling(0.03, 2.7778));
    assert!(f.fx.abs() < 1e-9 && f.fy == 0.0 && f.mz == 0.0);
    assert!(close(f.fz, 27_000.0, 1e-9));
    assert!(close(f.my, -0.01 * 27_000.0 * R0, 1e-9));
}

#[test]
fn small_slip_is_linear() {
    let p = front_tyre();
    let mut k = rolling(0.03, 2.5);
    k.omega = 2.5 * 1.001 / (R0 - 0.03); // κ = 0.001
    let f = fiala(&p, &k);
    assert!(close(f.slip_ratio, 1e-3, 1e-12));
    assert!(close(f.fx, p.cslip * 1e-3, 1e-6));
}

#[test]
fn large_slip_saturates_at_friction_limit() {
    let p = front_tyre();
    let mut k = rolling(0.03, 2.5);
    k.omega = 0.0; // locked wheel: κ = −1
    let f = fiala(&p, &k);
    let limit = p.u_min * f.fz;
    assert!(
        f.fx < 0.0 && f.fx.abs() < limit && f.fx.abs() > 0.95 * limit,
        "{}",
        f.fx
    );
    let mut k = rolling(0.03, 2.5);
    k.vy = 2.5; // α = 45°
    let f = fiala(&p, &k);
    assert!(close(f.fy, -limit, 1e-9) && f.mz == 0.0);
}

#[test]
fn forces_are_continuous_in_slip() {
    let p = front_tyre();
    let base = rolling(0.03, 2.5);
    let (mut prev_fx, mut prev_fy) = (0.0, 0.0);
    for i in 0..20_000 {
        let kappa = 1e-5 * i as f64;
        let mut k = base;
        k.omega = 2.5 * (1.0 + kappa) / (R0 - 0.03);
        let fx = fiala(&p, &k).fx;
        k = base;
        k.vy = 2.5 * (1e-5 * i as f64);
        let fy = fiala(&p, &k).fy;
        if i > 0 {
            assert!(
                (fx - prev_fx).abs() < 2.0 * p.cslip * 1e-5,
                "F_x jump at κ = {kappa}"
            );
            assert!(
                (fy - prev_fy).abs() < 2.0 * p.calpha * 1e-5,
                "F_y jump at tan α = {kappa}"
            );
        }
        (prev_fx, prev_fy) = (fx, fy);
    }
}

#[test]
fn no_force_without_penetration_and_no_pull_when_leaving() {
    let p = front_tyre();
    let mut k = rolling(-0.01, 2.5);
    k.vy = 0.3;
    assert_eq!(fiala(&p, &k), Default::default());
    let mut k = rolling(0.01, 2.5);
    k.penetration_rate = -10.0;
    k.omega = 0.0;
    let f = fiala(&p, &k);
    assert!(f.fz == 0.0 && f.fx == 0.0 && f.fy == 0.0 && f.my == 0.0);
}

#[test]
fn rolling_resistance_fades_out_at_rest() {
    let p = front_tyre();
    assert_eq!(fiala(&p, &rolling(0.03, 0.0)).my, 0.0);
    let slow = fiala(&p, &rolling(0.03, 0.25)).my;
    let fast = fiala(&p, &rolling(0.03, 1.0)).my;
    assert!(slow < 0.0 && slow > fast && close(fast, -0.01 * 27_000.0 * R0, 1e-9));
    assert!(fiala(&p, &rolling(0.03, -1.0)).my > 0.0);
}

#[test]
fn hand_computed_front_tyre_case() {
    // δ = 0.03, δ̇ = 0.1: F_z = 9e5·0.03 + 2e3·0.1 = 27 200 N. V_x = 2.5, ω = 2.55 / 0.49:
    // v_sx = −0.05, κ = 0.02; V_y = 0.05: tan α = 0.02. S = 0.02·√2,
    // U = 0.9 − 0.3 S = 0.891514718625761, U F_z = 24 249.2003466207.
    // S* = 0.0346 > κ → F_x = 3.5e5·0.02 = 7000. H = 1 − 1.3e5·0.02 / (3 U F_z) = 0.96425999,
    // F_y = −U F_z (1 − H³) = −2508.18300881, M_z = U F_z·0.33·(1 − H) H³ = 256.417979551,
    // M_y = −0.01·27 200·0.52 = −141.44.
    let k = TyreKinematics {
        penetration: 0.03,
        penetration_rate: 0.1,
        vx: 2.5,
        vy: 0.05,
        omega: 2.55 / 0.49,
    };
    let f = fiala(&front_tyre(), &k);
    assert!(close(f.fz, 27_200.0, 1e-9));
    assert!(close(f.slip_ratio, 0.02, 1e-12));
    assert!(close(f.slip_angle, 0.019997333973150535, 1e-15));
    assert!(close(f.fx, 7000.0, 1e-6));
    assert!(close(f.fy, -2508.1830088098486, 1e-6));
    assert!(close(f.mz, 256.41797955124775, 1e-6));
    assert!(close(f.my, -141.44, 1e-9));
}

#[test]
fn tyre_axes_follow_the_contact_normal() {
    let road = HeightProfile::new(vec![-10.0, 10.0], vec![-1.0, 1.0]).unwrap();
    let c = contact(&road, 0.0, 0.5).unwrap();
    let (ex, ey) = tyre_axes(&Vector3::y(), &c.normal).unwrap();
    assert!(ex.dot(&c.normal).abs() < 1e-15 && ey.dot(&c.normal).abs() < 1e-15);
    assert!(
        ex.z > 0.0 && close(ex.norm(), 1.0, 1e-15),
        "e_x climbs the slope: {ex:?}"
    );
    assert!((ex.cross(&ey) - c.normal).norm() < 1e-15);
}

// ---------------------------------------------------------------- no allocation on the hot path

#[path = "common/counting_allocator.rs"]
mod counting_allocator;

#[test]
fn contact_and_tyre_allocate_nothing() {
    let roads = [
        SpeedBump::default().profile(-2.0, 5.0, DEFAULT_DX).unwrap(),
        SpeedBump {
            leading_edge: 1.0,
            shape: BumpShape::sharp(),
        }
        .profile(-2.0, 5.0, DEFAULT_DX)
        .unwrap(),
    ];
    let p = front_tyre();
    let (allocations, sum) = counting_allocator::allocations_in(|| {
        let mut sum = 0.0;
        for road in &roads {
            let road: &dyn RoadSurface = road;
            for i in 0..1000 {
                let centre = Vector3::new(0.5 + 1.5e-3 * i as f64, 0.3, 0.49);
                if let Some(c) = contact_point(road, &centre, &Vector3::y(), R0) {
                    let (ex, _ey) = tyre_axes(&Vector3::y(), &c.normal).unwrap();
                    let k = TyreKinematics {
                        penetration: c.penetration,
                        vx: 2.7 * ex.x,
                        ..rolling(0.0, 0.0)
                    };
                    sum += fiala(&p, &k).fz;
                }
            }
        }
        sum
    });
    assert_eq!(allocations, 0, "allocations on the hot path");
    assert!(sum > 0.0);
    let (probed, probe) = counting_allocator::allocations_in(|| std::hint::black_box(vec![1u8; 8]));
    assert!(probed > 0 && probe.len() == 8, "counter works");
}
