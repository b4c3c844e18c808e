//! Preparing series for drawing: dropping non-finite points, sample-and-hold expansion, and
//! decimation to the pixel grid.
//!
//! Line decimation works on runs of consecutive points that fall into the same pixel column:
//! each run is replaced by at most four of its points — the first, the lowest, the highest and
//! the last, in their original order. At pixel resolution the drawn line is unchanged: a spike
//! of a single sample (chattering, an impulse) still reaches its extreme. For x-monotone data
//! (time series) a run is a whole column, so `n` points become at most `4 × width`; for paths
//! (x–z plots) runs are shorter but the result is still exact. Markers keep one point per pixel.

use std::collections::HashSet;

use crate::frame::PixelMap;

/// A drawable point in data coordinates.
pub(crate) type Pt = (f64, f64);

/// Splits the pairs `(x[i], y[i])` into runs of finite points; a non-finite `x` or `y` ends a run
/// (the line is broken there rather than bridged).
pub(crate) fn finite_runs(x: &[f64], y: &[f64]) -> Vec<Vec<Pt>> {
    let mut runs = Vec::new();
    let mut cur = Vec::new();
    for (&a, &b) in x.iter().zip(y) {
        if a.is_finite() && b.is_finite() {
            cur.push((a, b));
        } else if !cur.is_empty() {
            runs.push(std::mem::take(&mut cur));
        }
    }
    if !cur.is_empty() {
        runs.push(cur);
    }
    runs
}

/// Sample-and-hold: `y[i]` is held from `x[i]` until `x[i+1]`.
pub(crate) fn steps(run: &[Pt]) -> Vec<Pt> {
    let mut out = Vec::with_capacity(2 * run.len());
    for w in run.windows(2) {
        out.push(w[0]);
        out.push((w[1].0, w[0].1));
    }
    if let Some(&last) = run.last() {
        out.push(last);
    }
    out
}

/// Min/max-per-pixel-column decimation of a line (see the module doc).
pub(crate) fn decimate_line(run: &[Pt], map: &PixelMap) -> Vec<Pt> {
    if run.len() <= 8 {
        return run.to_vec();
    }
    let mut out = Vec::new();
    let mut start = 0;
    while start < run.len() {
        let col = map.col(run[start].0);
        let (mut lo, mut hi) = (start, start);
        let mut end = start + 1;
        while end < run.len() && map.col(run[end].0) == col {
            if run[end].1 < run[lo].1 {
                lo = end;
            }
            if run[end].1 > run[hi].1 {
                hi = end;
            }
            end += 1;
        }
        let last = end - 1;
        let mut keep = [start, lo, hi, last];
        keep.sort_unstable();
        let mut prev = usize::MAX;
        for i in keep {
            if i != prev {
                out.push(run[i]);
                prev = i;
            }
        }
        start = end;
    }
    out
}

/// One marker per pixel: drops points that land on a pixel already used.
pub(crate) fn decimate_points(points: &[Pt], map: &PixelMap) -> Vec<Pt> {
    if points.len() <= 64 {
        return points.to_vec();
    }
    let mut seen = HashSet::with_capacity(points.len().min(1 << 16));
    points
        .iter()
        .copied()
        .filter(|&(x, y)| seen.insert((map.col(x), map.row(y))))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn runs_break_at_non_finite_points() {
        let x = [0.0, 1.0, 2.0, 3.0, 4.0, 5.0];
        let y = [1.0, f64::NAN, 2.0, 3.0, f64::INFINITY, 4.0];
        assert_eq!(
            finite_runs(&x, &y),
            vec![
                vec![(0.0, 1.0)],
                vec![(2.0, 2.0), (3.0, 3.0)],
                vec![(5.0, 4.0)]
            ]
        );
        assert!(finite_runs(&[], &[]).is_empty());
    }

    #[test]
    fn steps_hold_the_value() {
        let s = steps(&[(0.0, 1.0), (1.0, 2.0), (3.0, 0.0)]);
        assert_eq!(
            s,
            vec![(0.0, 1.0), (1.0, 1.0), (1.0, 2.0), (3.0, 2.0), (3.0, 0.0)]
        );
    }

    #[test]
    fn line_decimation_is_bounded_and_keeps_spikes() {
        let n = 100_000;
        let mut run: Vec<Pt> = (0..n)
            .map(|i| {
                let t = i as f64 / n as f64;
                (t, (40.0 * t).sin())
            })
            .collect();
        run[54_321].1 = 7.5; // a one-sample spike
        run[12_345].1 = -9.0;
        let map = PixelMap::new((0.0, 1.0), (-10.0, 10.0), (500, 300));
        let d = decimate_line(&run, &map);
        assert!(d.len() <= 4 * 501, "{} points left", d.len());
        assert!(d.contains(&run[54_321]) && d.contains(&run[12_345]));
        assert_eq!(d.first(), run.first());
        assert_eq!(d.last(), run.last());
        // original order is kept
        assert!(d.windows(2).all(|w| w[0].0 <= w[1].0));
    }

    #[test]
    fn point_decimation_keeps_one_per_pixel() {
        let pts: Vec<Pt> = (0..10_000).map(|i| ((i % 10) as f64, 0.0)).collect();
        let map = PixelMap::new((0.0, 10.0), (-1.0, 1.0), (100, 100));
        assert_eq!(decimate_points(&pts, &map).len(), 10);
    }
}

/// The vertices of a polyline in pixel coordinates that change how it is drawn: consecutive
/// duplicates dropped, then Douglas–Peucker with a tolerance of half a pixel, so that every
/// vertex that deviates by a pixel or more from the simplified line — a peak, a corner, a
/// spike — is kept. The endpoints always stay.
pub(crate) fn simplify_pixels(path: &[(i32, i32)]) -> Vec<(i32, i32)> {
    let mut pts: Vec<(i32, i32)> = Vec::with_capacity(path.len());
    for &p in path {
        if pts.last() != Some(&p) {
            pts.push(p);
        }
    }
    if pts.len() <= 2 {
        return pts;
    }
    let mut keep = vec![false; pts.len()];
    keep[0] = true;
    keep[pts.len() - 1] = true;
    let mut stack = vec![(0usize, pts.len() - 1)];
    while let Some((a, b)) = stack.pop() {
        if b <= a + 1 {
            continue;
        }
        let (ax, ay) = (f64::from(pts[a].0), f64::from(pts[a].1));
        let (bx, by) = (f64::from(pts[b].0), f64::from(pts[b].1));
        let (dx, dy) = (bx - ax, by - ay);
        let len = dx.hypot(dy);
        let (mut far, mut dmax) = (a, 0.0);
        for (k, p) in pts.iter().enumerate().take(b).skip(a + 1) {
            let (px, py) = (f64::from(p.0) - ax, f64::from(p.1) - ay);
            let d = if len == 0.0 {
                px.hypot(py)
            } else {
                (dx * py - dy * px).abs() / len
            };
            if d > dmax {
                dmax = d;
                far = k;
            }
        }
        if dmax > 0.5 {
            keep[far] = true;
            stack.push((a, far));
            stack.push((far, b));
        }
    }
    pts.iter()
        .zip(&keep)
        .filter(|(_, k)| **k)
        .map(|(p, _)| *p)
        .collect()
}

#[cfg(test)]
mod simplify_tests {
    use super::simplify_pixels;

    #[test]
    fn keeps_peaks_and_drops_collinear_points() {
        // A straight ramp collapses to its ends.
        let ramp: Vec<(i32, i32)> = (0..100).map(|i| (i, 2 * i)).collect();
        assert_eq!(simplify_pixels(&ramp), vec![(0, 0), (99, 198)]);
        // A one-sample spike survives.
        let mut flat: Vec<(i32, i32)> = (0..100).map(|i| (i, 50)).collect();
        flat[40].1 = 10;
        let s = simplify_pixels(&flat);
        assert!(s.contains(&(40, 10)), "{s:?}");
        assert_eq!(s.len(), 5);
        // Duplicates go; a single point stays.
        assert_eq!(simplify_pixels(&[(3, 3), (3, 3)]), vec![(3, 3)]);
        assert!(simplify_pixels(&[]).is_empty());
    }
}
