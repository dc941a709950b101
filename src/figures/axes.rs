//! Axis ranges and clipping for the SVG figures: automatic ranges with margins over the finite
//! points, and polylines clipped to the plotted box.

use super::Figure;

/// Fraction of the data span added on each side of an automatic range.
const MARGIN: f64 = 0.05;

/// Maps x to the axis' linear space (log10 x on a log axis), `None` where not plottable.
pub(crate) fn to_axis(x: f64, log: bool) -> Option<f64> {
    match (x.is_finite(), log) {
        (false, _) => None,
        (true, true) if x <= 0.0 => None,
        (true, true) => Some(x.log10()),
        (true, false) => Some(x),
    }
}

/// Inverse of [`to_axis`].
pub(crate) fn from_axis(u: f64, log: bool) -> f64 {
    if log {
        10f64.powf(u)
    } else {
        u
    }
}

/// Whether a point can be drawn on this figure's axes (finite; > 0 on a log axis).
pub(crate) fn plottable(fig: &Figure, p: (f64, f64)) -> bool {
    to_axis(p.0, fig.log_x).is_some() && to_axis(p.1, fig.log_y).is_some()
}

/// The x and y ranges of a figure: the given ones, else the plottable points' extent with a
/// 5 % margin (multiplicative on a log axis); (0, 1) (or (1, 10) on a log axis) without data.
pub(crate) fn ranges(fig: &Figure) -> ((f64, f64), (f64, f64)) {
    let points = || {
        fig.series
            .iter()
            .flat_map(|s| s.points.iter().copied())
            .filter(|&p| plottable(fig, p))
    };
    let x = fig.x_range.unwrap_or_else(|| {
        let us = points().filter_map(|p| to_axis(p.0, fig.log_x));
        let (lo, hi) = padded(extent(us).unwrap_or((0.0, 1.0)));
        (from_axis(lo, fig.log_x), from_axis(hi, fig.log_x))
    });
    let y = fig.y_range.unwrap_or_else(|| {
        let vs = points().filter_map(|p| to_axis(p.1, fig.log_y));
        let (lo, hi) = padded(extent(vs).unwrap_or((0.0, 1.0)));
        (from_axis(lo, fig.log_y), from_axis(hi, fig.log_y))
    });
    (x, y)
}

/// Smallest and largest value, `None` for no values.
fn extent(values: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    values.fold(None, |acc, v| match acc {
        None => Some((v, v)),
        Some((lo, hi)) => Some((lo.min(v), hi.max(v))),
    })
}

/// Adds the margin; a degenerate (single-value) range is widened by ±10 % of the value, or ±1.
fn padded((lo, hi): (f64, f64)) -> (f64, f64) {
    let span = hi - lo;
    if span > 1e-12 * lo.abs().max(hi.abs()) && span > 0.0 {
        (lo - MARGIN * span, hi + MARGIN * span)
    } else {
        let pad = if lo != 0.0 { 0.1 * lo.abs() } else { 1.0 };
        (lo - pad, hi + pad)
    }
}

/// Whether the validated ranges are usable: finite, increasing, positive on a log axis.
pub(crate) fn check_range(r: (f64, f64), log: bool) -> bool {
    r.0.is_finite() && r.1.is_finite() && r.0 < r.1 && (!log || r.0 > 0.0)
}

/// Splits the plottable points of a polyline into runs clipped to the box `x × y` (clipping is
/// done in axis space, so it is exact on log axes too). Non-plottable points are skipped.
pub(crate) fn clip_polyline(
    points: &[(f64, f64)],
    x: (f64, f64),
    y: (f64, f64),
    (log_x, log_y): (bool, bool),
) -> Vec<Vec<(f64, f64)>> {
    let to_u = |p: (f64, f64)| Some((to_axis(p.0, log_x)?, to_axis(p.1, log_y)?));
    let span = |r: (f64, f64), log| {
        (
            to_axis(r.0, log).unwrap_or(f64::NAN),
            to_axis(r.1, log).unwrap_or(f64::NAN),
        )
    };
    let (ux, uy) = (span(x, log_x), span(y, log_y));
    let valid: Vec<(f64, f64)> = points.iter().filter_map(|&p| to_u(p)).collect();
    let mut runs: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut current: Vec<(f64, f64)> = Vec::new();
    let back = |(u, v): (f64, f64)| (from_axis(u, log_x), from_axis(v, log_y));
    if valid.len() == 1 && inside(valid[0], ux, uy) {
        return vec![vec![back(valid[0])]];
    }
    for w in valid.windows(2) {
        match clip_segment(w[0], w[1], ux, uy) {
            Some((a, b, a_moved, b_moved)) => {
                if a_moved || current.is_empty() {
                    flush(&mut runs, &mut current);
                    current.push(back(a));
                }
                current.push(back(b));
                if b_moved {
                    flush(&mut runs, &mut current);
                }
            }
            None => flush(&mut runs, &mut current),
        }
    }
    flush(&mut runs, &mut current);
    runs
}

/// Moves a non-empty run into `runs`.
fn flush(runs: &mut Vec<Vec<(f64, f64)>>, current: &mut Vec<(f64, f64)>) {
    if !current.is_empty() {
        runs.push(std::mem::take(current));
    }
}

/// Whether a point lies in the box (boundaries included).
fn inside(p: (f64, f64), x: (f64, f64), y: (f64, f64)) -> bool {
    (x.0..=x.1).contains(&p.0) && (y.0..=y.1).contains(&p.1)
}

/// A clipped segment: its end points and whether each was moved onto the box.
type ClippedSegment = ((f64, f64), (f64, f64), bool, bool);

/// Liang–Barsky clipping of segment a → b to the box; returns the clipped end points and
/// whether each was moved, or `None` when the segment misses the box.
fn clip_segment(
    a: (f64, f64),
    b: (f64, f64),
    x: (f64, f64),
    y: (f64, f64),
) -> Option<ClippedSegment> {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    let edges = [
        (-dx, a.0 - x.0),
        (dx, x.1 - a.0),
        (-dy, a.1 - y.0),
        (dy, y.1 - a.1),
    ];
    for (p, q) in edges {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let t = q / p;
            if p < 0.0 {
                t0 = t0.max(t);
            } else {
                t1 = t1.min(t);
            }
        }
    }
    if t0 > t1 {
        return None;
    }
    let at = |t: f64| (a.0 + t * dx, a.1 + t * dy);
    Some((at(t0), at(t1), t0 > 0.0, t1 < 1.0))
}

/// Tick label for `v`, exact to `tol`: the fewest decimals that represent it, "0" for |v| < tol
/// (no "-0.0"), scientific notation below 1e-4 or from 1e6 in magnitude.
pub(crate) fn tick_label(v: f64, tol: f64) -> String {
    let tol = tol.abs().max(f64::MIN_POSITIVE);
    if v.abs() < tol || v == 0.0 {
        return "0".into();
    }
    if v.abs() >= 1e6 || v.abs() < 1e-4 {
        let text = format!("{v:.3e}");
        let (mantissa, exponent) = text.split_once('e').unwrap_or((&text, "0"));
        let mantissa = mantissa.trim_end_matches('0').trim_end_matches('.');
        return format!("{mantissa}e{exponent}");
    }
    for decimals in 0..=12 {
        let scale = 10f64.powi(decimals);
        let rounded = (v * scale).round() / scale;
        if (rounded - v).abs() < tol {
            return format!("{rounded:.*}", decimals as usize);
        }
    }
    format!("{v}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tick_labels_are_short_and_never_negative_zero() {
        assert_eq!(tick_label(-1e-17, 1e-6), "0");
        assert_eq!(tick_label(0.30000000000000004, 1e-6), "0.3");
        assert_eq!(tick_label(-0.2, 1e-6), "-0.2");
        assert_eq!(tick_label(50_000.0, 1e-1), "50000");
        assert_eq!(tick_label(2.5e6, 1.0), "2.5e6");
        assert_eq!(tick_label(1e-5, 1e-11), "1e-5");
    }

    #[test]
    fn padding_and_degenerate_ranges() {
        assert_eq!(padded((0.0, 10.0)), (-0.5, 10.5));
        assert_eq!(padded((2.0, 2.0)), (1.8, 2.2));
        assert_eq!(padded((0.0, 0.0)), (-1.0, 1.0));
    }

    #[test]
    fn clipping_splits_runs_at_the_box() {
        let pts = [(0.0, 0.0), (1.0, 2.0), (2.0, 0.0), (3.0, 0.5)];
        let runs = clip_polyline(&pts, (0.0, 3.0), (-1.0, 1.0), (false, false));
        assert_eq!(runs.len(), 2);
        assert_eq!(runs[0], vec![(0.0, 0.0), (0.5, 1.0)]);
        assert_eq!(runs[1], vec![(1.5, 1.0), (2.0, 0.0), (3.0, 0.5)]);
        let skip = [(0.0, 0.0), (0.5, f64::NAN), (1.0, 1.0)];
        assert_eq!(
            clip_polyline(&skip, (0.0, 1.0), (0.0, 1.0), (false, false)).len(),
            1
        );
        let log = clip_polyline(
            &[(0.1, 0.0), (0.0, 1.0), (100.0, 1.0)],
            (1.0, 10.0),
            (0.0, 1.0),
            (true, false),
        );
        assert_eq!(log.len(), 1);
        assert!((log[0][0].0 - 1.0).abs() < 1e-12 && (log[0][1].0 - 10.0).abs() < 1e-12);
        // Log y: a segment from 1e-3 to 10 clipped at 1e-2 and 1 in log space: the clipped
        // ends lie at 1/4 and 3/4 of the segment's log-x length.
        let both = clip_polyline(
            &[(1.0, 1e-3), (1e4, 10.0)],
            (1.0, 1e4),
            (1e-2, 1.0),
            (true, true),
        );
        assert_eq!(both.len(), 1);
        let (a, b) = (both[0][0], both[0][1]);
        assert!(
            (a.0 - 10.0).abs() < 1e-9 && (a.1 - 1e-2).abs() < 1e-14,
            "{a:?}"
        );
        assert!(
            (b.0 - 1e3).abs() < 1e-9 && (b.1 - 1.0).abs() < 1e-12,
            "{b:?}"
        );
    }
}
