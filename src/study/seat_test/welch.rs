//! Welch's averaged periodogram (docs/design.md#16-what-seat-laboratories-measure): the one-sided
//! PSD of a record and the H1 transfer estimate P_xy/P_xx between two records, over segments of
//! a chosen length with a boxcar (no overlap; for periodic records analysed over whole periods)
//! or Hann (50 % overlap) window.

use rustfft::{num_complex::Complex, FftPlanner};

/// The segment window.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Window {
    /// Rectangular, segments end to end.
    Boxcar,
    /// Hann, segments overlapping by half.
    Hann,
}

/// Spectra of a pair of records on the frequency lines k/(L·dt), k = 0 … L/2.
#[derive(Clone, Debug, PartialEq)]
pub struct CrossSpectra {
    /// Frequencies, Hz.
    pub frequency: Vec<f64>,
    /// One-sided PSD of x, unit²/Hz.
    pub pxx: Vec<f64>,
    /// One-sided PSD of y.
    pub pyy: Vec<f64>,
    /// One-sided cross spectrum conj(X)·Y.
    pub pxy: Vec<Complex<f64>>,
}

impl CrossSpectra {
    /// The H1 estimate |P_xy / P_xx| at every line (NaN where P_xx = 0).
    pub fn transmissibility(&self) -> Vec<f64> {
        self.pxy
            .iter()
            .zip(&self.pxx)
            .map(|(c, &p)| if p > 0.0 { c.norm() / p } else { f64::NAN })
            .collect()
    }
}

/// Welch's estimate of `x`'s and `y`'s spectra (step `dt` s, segments of `segment` samples,
/// at least 2); segments that do not fit whole are left out. Both records must be as long.
pub fn cross_spectra(
    x: &[f64],
    y: &[f64],
    dt: f64,
    segment: usize,
    window: Window,
) -> CrossSpectra {
    assert!(
        segment >= 2 && x.len() == y.len(),
        "welch: segment {segment}, lengths {} / {}",
        x.len(),
        y.len()
    );
    let w: Vec<f64> = match window {
        Window::Boxcar => vec![1.0; segment],
        Window::Hann => (0..segment)
            .map(|i| {
                let s = (std::f64::consts::PI * i as f64 / segment as f64).sin();
                s * s
            })
            .collect(),
    };
    let hop = match window {
        Window::Boxcar => segment,
        Window::Hann => segment / 2,
    };
    let fft = FftPlanner::new().plan_fft_forward(segment);
    let lines = segment / 2 + 1;
    let (mut pxx, mut pyy) = (vec![0.0; lines], vec![0.0; lines]);
    let mut pxy = vec![Complex::new(0.0, 0.0); lines];
    let mut count = 0;
    let mut start = 0;
    while start + segment <= x.len() {
        let windowed = |r: &[f64]| -> Vec<Complex<f64>> {
            let mut v: Vec<Complex<f64>> = r[start..start + segment]
                .iter()
                .zip(&w)
                .map(|(a, w)| Complex::new(a * w, 0.0))
                .collect();
            fft.process(&mut v);
            v
        };
        let (fx, fy) = (windowed(x), windowed(y));
        for k in 0..lines {
            pxx[k] += fx[k].norm_sqr();
            pyy[k] += fy[k].norm_sqr();
            pxy[k] += fx[k].conj() * fy[k];
        }
        count += 1;
        start += hop;
    }
    let power: f64 = w.iter().map(|v| v * v).sum();
    for k in 0..lines {
        let one_sided = if k == 0 || 2 * k == segment { 1.0 } else { 2.0 };
        let scale = one_sided * dt / (power * count.max(1) as f64);
        pxx[k] *= scale;
        pyy[k] *= scale;
        pxy[k] *= scale;
    }
    CrossSpectra {
        frequency: (0..lines)
            .map(|k| k as f64 / (segment as f64 * dt))
            .collect(),
        pxx,
        pyy,
        pxy,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    /// A sinusoid of amplitude A on a line: its PSD line holds A²/2 / df (boxcar, whole periods);
    /// y = 3x gives H1 = 3; a Hann estimate keeps the total power A²/2 (Parseval over the lines).
    #[test]
    fn sinusoid_by_hand() {
        let (dt, n) = (0.01, 1000);
        let f = 5.0; // 50 cycles per 10 s segment: line 50
        let x: Vec<f64> = (0..3 * n)
            .map(|i| 2.0 * (2.0 * PI * f * i as f64 * dt).cos())
            .collect();
        let y: Vec<f64> = x.iter().map(|v| 3.0 * v).collect();
        let s = cross_spectra(&x, &y, dt, n, Window::Boxcar);
        let df = 1.0 / (n as f64 * dt);
        assert!((s.pxx[50] * df - 2.0).abs() < 1e-9);
        assert!(s.pxx[49] < 1e-12 && s.pxx[51] < 1e-12);
        assert!((s.transmissibility()[50] - 3.0).abs() < 1e-12);
        let hann = cross_spectra(&x, &x, dt, n, Window::Hann);
        let total: f64 = hann.pxx.iter().sum::<f64>() * df;
        assert!((total - 2.0).abs() < 1e-9, "{total}");
    }
}
