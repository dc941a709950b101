//! The ISO 8608 generator (docs/design.md#13-robustness-and-real-time-alternatives) against its
//! target spectrum G_d(n) = G_d(n₀)(n/n₀)^−2.
//!
//! Check: Welch's estimate (Hann window, 1024-sample segments, 50 % overlap) averaged over
//! 8 independent tracks; in each octave band from 0.1 to 3.2 cycle/m the mean of P̂(n_j)/G_d(n_j)
//! is χ²_ν/ν-distributed about 1. ν is counted conservatively (only non-overlapping
//! segments, every other bin, since Hann correlates neighbours): ν = 2·K·⌈bins/2⌉·tracks. The
//! test asserts |ratio − 1| < 4·√(2/ν) (normal approximation; a false alarm ~6·10⁻⁵ per band).
//! A factor-2 error (one- versus two-sided PSD) or a wrong slope fails by far.

use std::f64::consts::PI;

use seatopt::simulation::random_road::{IsoRoadSettings, RoadClass};

const SEGMENT: usize = 1024;

/// One-sided Welch PSD estimate (m³) at bins j = 0..SEGMENT/2 of the samples `h` (spacing dx).
fn welch(h: &[f64], dx: f64) -> (Vec<f64>, usize) {
    let w: Vec<f64> = (0..SEGMENT)
        .map(|m| 0.5 - 0.5 * (2.0 * PI * m as f64 / SEGMENT as f64).cos())
        .collect();
    let w2: f64 = w.iter().map(|v| v * v).sum();
    let (cos, sin): (Vec<f64>, Vec<f64>) = (0..SEGMENT)
        .map(|m| (2.0 * PI * m as f64 / SEGMENT as f64).sin_cos())
        .map(|(s, c)| (c, s))
        .unzip();
    let mut psd = vec![0.0; SEGMENT / 2 + 1];
    let mut segments = 0;
    let mut start = 0;
    while start + SEGMENT <= h.len() {
        let seg = &h[start..start + SEGMENT];
        let mean = seg.iter().sum::<f64>() / SEGMENT as f64;
        for (j, p) in psd.iter_mut().enumerate().skip(1) {
            let (mut re, mut im) = (0.0, 0.0);
            for (m, (&v, &wm)) in seg.iter().zip(&w).enumerate() {
                let i = j * m % SEGMENT;
                re += wm * (v - mean) * cos[i];
                im -= wm * (v - mean) * sin[i];
            }
            *p += 2.0 * (re * re + im * im) * dx / w2;
        }
        segments += 1;
        start += SEGMENT / 2;
    }
    psd.iter_mut().for_each(|p| *p /= segments as f64);
    (psd, segments)
}

#[test]
fn sampled_psd_matches_iso8608_within_statistical_error() {
    let settings = IsoRoadSettings::new(RoadClass::B, 11, 0.0, 410.0);
    let dx = settings.dx;
    let tracks: Vec<Vec<f64>> = (0..8)
        .map(|seed| settings.track_samples(100 + seed).unwrap())
        .collect();
    let estimates: Vec<(Vec<f64>, usize)> = tracks.iter().map(|h| welch(h, dx)).collect();
    let segments = estimates[0].1;
    let non_overlapping = segments.div_ceil(2);
    let dn = 1.0 / (SEGMENT as f64 * dx);
    let mut band = 0.1;
    while band < 3.2 {
        let bins: Vec<usize> = (1..=SEGMENT / 2)
            .filter(|&j| {
                let n = j as f64 * dn;
                n >= band && n < 2.0 * band
            })
            .collect();
        let ratio: f64 = bins
            .iter()
            .map(|&j| {
                let mean: f64 = estimates.iter().map(|(p, _)| p[j]).sum::<f64>() / 8.0;
                mean / settings.psd(j as f64 * dn)
            })
            .sum::<f64>()
            / bins.len() as f64;
        let nu = 2.0 * non_overlapping as f64 * bins.len().div_ceil(2) as f64 * 8.0;
        let bound = 4.0 * (2.0 / nu).sqrt();
        eprintln!(
            "band {band:.1}–{:.1} cycle/m: P̂/G_d = {ratio:.4} (bound ±{bound:.4})",
            2.0 * band
        );
        assert!(
            (ratio - 1.0).abs() < bound,
            "band {band}–{} cycle/m: P̂/G_d = {ratio}, allowed 1 ± {bound} (ν = {nu})",
            2.0 * band
        );
        band *= 2.0;
    }
}

#[test]
fn sampled_variance_matches_the_integral_of_the_psd() {
    // Var h = Σ G_d(n_k) Δn, the midpoint rule of ∫ G_d dn over the band the lines represent,
    // [n_min − Δn/2, n_max + Δn/2]: G_d(n₀) n₀² (1/(n_min − Δn/2) − 1/(n_max + Δn/2)).
    let settings = IsoRoadSettings::new(RoadClass::C, 3, 0.0, 200.0);
    let target = settings.variance();
    let half = 0.5 / settings.length;
    let integral = settings.class.g0()
        * 0.01
        * (1.0 / (settings.n_min - half) - 1.0 / (settings.n_max + half));
    assert!(
        (target / integral - 1.0).abs() < 0.05,
        "{target} vs {integral}"
    );
    // The sample variance over tracks: each component carries G_k Δn·χ²₂/2, so the estimate
    // has ν_eff = (Σ g_k)² / Σ g_k² degrees of freedom per track.
    let dn = 1.0 / settings.length;
    let g: Vec<f64> = (2..=1000)
        .map(|k| settings.psd(k as f64 * dn) * dn)
        .collect();
    let nu_track = 2.0 * g.iter().sum::<f64>().powi(2) / g.iter().map(|v| v * v).sum::<f64>();
    let tracks = 24;
    let mean_var: f64 = (0..tracks)
        .map(|seed| {
            let h = settings.track_samples(seed).unwrap();
            let n = (h.len() - 1) as f64; // one period: drop the repeated end sample
            h[..h.len() - 1].iter().map(|v| v * v).sum::<f64>() / n
        })
        .sum::<f64>()
        / tracks as f64;
    let bound = 4.0 * (2.0 / (nu_track * tracks as f64)).sqrt();
    eprintln!(
        "variance ratio {:.4} (bound ±{bound:.4})",
        mean_var / target
    );
    assert!(
        (mean_var / target - 1.0).abs() < bound,
        "variance {mean_var} vs {target}, allowed ratio 1 ± {bound}"
    );
}
