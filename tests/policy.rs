//! The learned policy (docs/policy.md): training on the committed small sample is
//! reproducible (same seed, same weights; another seed, other weights), it learns (its loss
//! falls), and the allocation-free inference that the controller runs reproduces the
//! training's own forward pass (the validation loss recomputed from the written file);
//! `study ensemble` of two seeds commands the mean of the two networks.
#![cfg(feature = "train")]

use std::path::Path;

use seatopt::control::policy::{
    PolicyFile, PolicyNetwork, PolicyProvenance, ENSEMBLE_FORMAT, INPUTS,
};
use seatopt::simulation::controlled::ControlSettings;
use seatopt::study::policy::train::{read_examples, train, TrainSettings};

fn sample() -> seatopt::study::policy::train::Examples {
    let bounds = ControlSettings::default();
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/policy-sample");
    read_examples(&[dir], bounds.stiffness_bounds, bounds.damping_bounds).expect("the sample")
}

fn settings(seed: u64) -> TrainSettings {
    TrainSettings {
        hidden: vec![16, 16],
        epochs: 8,
        batch: 64,
        seed,
        ..TrainSettings::default()
    }
}

#[test]
fn training_on_the_sample_is_reproducible_and_learns() {
    let data = sample();
    assert!(data.len() > 200 && data.validation.iter().any(|&v| v));
    let bounds = ControlSettings::default();
    let b = (bounds.stiffness_bounds, bounds.damping_bounds);
    let p = PolicyProvenance::default;
    let a = train(&data, &settings(3), b, p()).unwrap();
    let again = train(&data, &settings(3), b, p()).unwrap();
    assert_eq!(
        a.policy, again.policy,
        "same data and seed: the same weights"
    );
    assert_eq!(a.curve, again.curve);
    let other = train(&data, &settings(4), b, p()).unwrap();
    assert_ne!(a.policy.layers, other.policy.layers);
    assert_eq!(a.policy.provenance.data_checksum, data.checksum);
    let first = a.curve.first().unwrap().1;
    let last = a.curve.last().unwrap().1;
    assert!(last < 0.8 * first, "training loss {first} -> {last}");
}

#[test]
fn the_controllers_inference_reproduces_the_trainings_validation_loss() {
    let data = sample();
    let bounds = ControlSettings::default();
    let b = (bounds.stiffness_bounds, bounds.damping_bounds);
    let out = train(&data, &settings(5), b, PolicyProvenance::default()).unwrap();
    // Through the file format and back, as the controller reads it.
    let text = serde_json::to_string(&out.policy).unwrap();
    let mut net = PolicyNetwork::new(serde_json::from_str(&text).unwrap()).unwrap();
    let (mut sum, mut n) = (0.0, 0);
    for i in (0..data.len()).filter(|&i| data.validation[i]) {
        let mut x = [0.0; INPUTS];
        x.copy_from_slice(&data.x[i * INPUTS..(i + 1) * INPUTS]);
        let u = net.unit_output(&x);
        sum += (u[0] - data.y[2 * i]).powi(2) + (u[1] - data.y[2 * i + 1]).powi(2);
        n += 2;
    }
    let loss = sum / n as f64;
    let want = out.policy.provenance.validation_loss;
    assert!(
        (loss - want).abs() <= 1e-9 * want.max(1e-12),
        "{loss} vs {want}"
    );
}

#[test]
fn the_weights_count_each_example_by_its_floor_and_seat_acceleration() {
    let data = sample();
    let bounds = ControlSettings::default();
    let b = (bounds.stiffness_bounds, bounds.damping_bounds);
    let plain = train(&data, &settings(6), b, PolicyProvenance::default()).unwrap();
    for (kf, ks) in [(10.0, 0.0), (0.0, 4.0), (10.0, 4.0)] {
        let weighted = TrainSettings {
            floor_weight: kf,
            seat_weight: ks,
            ..settings(6)
        };
        let out = train(&data, &weighted, b, PolicyProvenance::default()).unwrap();
        assert_ne!(out.policy.layers, plain.policy.layers);
        // Σ w·|u − y|² / (2 Σ w) with w = 1 + kf·x̂² + ks·ŝ², x̂ and ŝ the normalised floor
        // and seat accelerations (inputs 5 and 4), recomputed from the written file: the
        // validation loss the training reports.
        let mut net = PolicyNetwork::new(out.policy.clone()).unwrap();
        let p = &out.policy;
        let normalised = |x: &[f64; INPUTS], i: usize| (x[i] - p.input_mean[i]) / p.input_scale[i];
        let (mut num, mut den) = (0.0, 0.0);
        for i in (0..data.len()).filter(|&i| data.validation[i]) {
            let mut x = [0.0; INPUTS];
            x.copy_from_slice(&data.x[i * INPUTS..(i + 1) * INPUTS]);
            let u = net.unit_output(&x);
            let w = 1.0 + kf * normalised(&x, 5).powi(2) + ks * normalised(&x, 4).powi(2);
            num += w * ((u[0] - data.y[2 * i]).powi(2) + (u[1] - data.y[2 * i + 1]).powi(2));
            den += 2.0 * w;
        }
        let want = p.provenance.validation_loss;
        assert!(
            (num / den - want).abs() <= 1e-9 * want,
            "weights {kf}, {ks}: {} vs {want}",
            num / den
        );
    }
}

#[test]
fn study_ensemble_averages_two_seeds_and_names_a_bad_file() {
    let data = sample();
    let bounds = ControlSettings::default();
    let b = (bounds.stiffness_bounds, bounds.damping_bounds);
    let dir = tempfile::tempdir().unwrap();
    let mut paths = Vec::new();
    let mut nets = Vec::new();
    for seed in [5, 6] {
        let out = train(&data, &settings(seed), b, PolicyProvenance::default()).unwrap();
        let path = dir.path().join(format!("seed{seed}.json"));
        std::fs::write(&path, serde_json::to_string(&out.policy).unwrap()).unwrap();
        nets.push(PolicyNetwork::new(out.policy).unwrap());
        paths.push(path);
    }
    let both = dir.path().join("ensemble.json");
    // `study ensemble --policy A --policy B --out OUT`.
    let study_ensemble = |a: &Path, b: &Path, out: &Path| {
        std::process::Command::new(env!("CARGO_BIN_EXE_study"))
            .arg("ensemble")
            .args([
                "--policy".as_ref(),
                a.as_os_str(),
                "--policy".as_ref(),
                b.as_os_str(),
            ])
            .args(["--out".as_ref(), out.as_os_str()])
            .output()
            .unwrap()
    };
    let run = study_ensemble(&paths[0], &paths[1], &both);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let file = PolicyFile::read(&both).unwrap();
    assert_eq!(
        (file.format.as_str(), file.members.len()),
        (ENSEMBLE_FORMAT, 1)
    );
    let mut ensemble = PolicyNetwork::new(file).unwrap();
    for i in (0..data.len()).step_by(97) {
        let mut x = [0.0; INPUTS];
        x.copy_from_slice(&data.x[i * INPUTS..(i + 1) * INPUTS]);
        let (u1, u2) = (nets[0].unit_output(&x), nets[1].unit_output(&x));
        let u = ensemble.unit_output(&x);
        assert_eq!(
            u,
            [(u1[0] + u2[0]) / 2.0, (u1[1] + u2[1]) / 2.0],
            "example {i}"
        );
    }
    let missing = dir.path().join("missing.json");
    let run = study_ensemble(&paths[0], &missing, &dir.path().join("x.json"));
    let err = String::from_utf8_lossy(&run.stderr);
    assert!(
        !run.status.success() && err.contains("missing.json"),
        "{err}"
    );
}
