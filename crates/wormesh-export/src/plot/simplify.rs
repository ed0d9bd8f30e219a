//! Polylines thinned to what the output resolution shows (Ramer-Douglas-Peucker in
//! pixels): a path of 20,000 samples draws the same with a few hundred, and the SVG stays
//! small.

/// How far a dropped sample may lie from the drawn line, px.
pub const TOLERANCE_PX: f64 = 0.5;

/// The indices of `points` (pixels) that a polyline within `tolerance` px of every point
/// keeps, in order, the first and last always.
pub fn keep(points: &[(f64, f64)], tolerance: f64) -> Vec<usize> {
    let n = points.len();
    if n <= 2 {
        return (0..n).collect();
    }
    let mut kept = vec![false; n];
    kept[0] = true;
    kept[n - 1] = true;
    let mut stack = vec![(0usize, n - 1)];
    while let Some((a, b)) = stack.pop() {
        let mut worst = (0.0, a);
        for k in a + 1..b {
            let d = distance_to_segment(points[k], points[a], points[b]);
            if d > worst.0 {
                worst = (d, k);
            }
        }
        if worst.0 > tolerance {
            kept[worst.1] = true;
            stack.push((a, worst.1));
            stack.push((worst.1, b));
        }
    }
    (0..n).filter(|&k| kept[k]).collect()
}

/// The distance of `p` from the segment `a`-`b`.
pub fn distance_to_segment(p: (f64, f64), a: (f64, f64), b: (f64, f64)) -> f64 {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let len2 = dx * dx + dy * dy;
    let t = if len2 > 0.0 {
        (((p.0 - a.0) * dx + (p.1 - a.1) * dy) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p.0 - a.0 - t * dx).hypot(p.1 - a.1 - t * dy)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A sidewinding-like path: drift plus a wiggle per cycle plus a fine jitter.
    fn path(n: usize) -> Vec<(f64, f64)> {
        (0..n)
            .map(|k| {
                let t = k as f64 / n as f64;
                let w = (t * 20.0 * std::f64::consts::TAU).sin();
                let jitter = ((k * 7919) % 13) as f64 / 13.0 - 0.5;
                (
                    50.0 + 600.0 * t + 15.0 * w,
                    650.0 - 500.0 * t + 10.0 * w.abs() + 0.2 * jitter,
                )
            })
            .collect()
    }

    #[test]
    fn the_thinned_path_stays_within_the_tolerance_of_every_sample() {
        let p = path(20_000);
        let kept = keep(&p, TOLERANCE_PX);
        assert_eq!(kept[0], 0);
        assert_eq!(*kept.last().unwrap(), p.len() - 1);
        let line: Vec<(f64, f64)> = kept.iter().map(|&k| p[k]).collect();
        // Every sample between two kept points is within half a pixel of their segment.
        for w in kept.windows(2) {
            for q in &p[w[0]..=w[1]] {
                let d = distance_to_segment(*q, p[w[0]], p[w[1]]);
                assert!(d <= TOLERANCE_PX + 1e-9, "{d} px");
            }
        }
        // 20 wiggles of ~40 px draw with a few hundred points, not 20,000.
        assert!(line.len() < 2000, "{} points kept", line.len());
        assert!(line.len() > 100, "{} points kept", line.len());
    }

    #[test]
    fn a_straight_line_keeps_its_ends() {
        let p: Vec<(f64, f64)> = (0..100).map(|k| (k as f64, 2.0 * k as f64)).collect();
        assert_eq!(keep(&p, 0.5), vec![0, 99]);
        assert_eq!(keep(&p[..1], 0.5), vec![0]);
    }

    #[test]
    fn the_distance_is_to_the_segment_not_the_line() {
        assert!((distance_to_segment((3.0, 4.0), (0.0, 0.0), (0.0, 0.0)) - 5.0).abs() < 1e-12);
        assert!(
            (distance_to_segment((2.0, 1.0), (0.0, 0.0), (1.0, 0.0)) - 2f64.sqrt()).abs() < 1e-12
        );
        assert!((distance_to_segment((0.5, 1.0), (0.0, 0.0), (1.0, 0.0)) - 1.0).abs() < 1e-12);
    }
}
