//! Line segments: point–segment and segment–segment distance, crossing, closest point, and
//! PySocialForce's sampling of a wall segment into points.

use serde::{Deserialize, Serialize};

use crate::{Real, Vec2};

/// A line segment from `start` to `end` (metres).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Segment {
    /// First end point.
    pub start: Vec2,
    /// Second end point.
    pub end: Vec2,
}

impl Segment {
    /// A segment between two points.
    pub fn new(start: Vec2, end: Vec2) -> Self {
        Self { start, end }
    }

    /// Builds a segment from PySocialForce's obstacle tuple `(startx, endx, starty, endy)`.
    ///
    /// Note the order: x-range first, then y-range, *not* `(x1, y1, x2, y2)`.
    pub fn from_pysocialforce(line: [Real; 4]) -> Self {
        Self::new(Vec2::new(line[0], line[2]), Vec2::new(line[1], line[3]))
    }

    /// The tuple `(startx, endx, starty, endy)` that [`Segment::from_pysocialforce`] reads.
    pub fn to_pysocialforce(&self) -> [Real; 4] {
        [self.start.x, self.end.x, self.start.y, self.end.y]
    }

    /// Euclidean length.
    pub fn length(&self) -> Real {
        (self.end - self.start).length()
    }

    /// Distance from `point` to the nearest point of the segment.
    pub fn distance_to_point(&self, point: Vec2) -> Real {
        distance_point_segment(point, self.start, self.end)
    }
}

/// The point of segment `[a, b]` nearest to `point`.
///
/// A degenerate segment (`a == b`) is the point `a`.
pub fn closest_point_segment(point: Vec2, a: Vec2, b: Vec2) -> Vec2 {
    let ab = b - a;
    let len_sq = ab.length_squared();
    if len_sq == 0.0 {
        return a;
    }
    let t = ((point - a).dot(ab) / len_sq).clamp(0.0, 1.0);
    a + ab * t
}

/// Distance from `point` to segment `[a, b]` (`|point - a|` when `a == b`).
pub fn distance_point_segment(point: Vec2, a: Vec2, b: Vec2) -> Real {
    (point - closest_point_segment(point, a, b)).length()
}

/// Whether segments `[a0, a1]` and `[b0, b1]` share a point (touching counts).
pub fn intersect_segment_segment(a0: Vec2, a1: Vec2, b0: Vec2, b1: Vec2) -> bool {
    let orient = |p: Vec2, q: Vec2, r: Vec2| (q - p).perp_dot(r - p);
    let (d1, d2) = (orient(b0, b1, a0), orient(b0, b1, a1));
    let (d3, d4) = (orient(a0, a1, b0), orient(a0, a1, b1));
    if ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0))
        && ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0))
    {
        return true;
    }
    // Collinear or touching cases: an end point on the other segment.
    (d1 == 0.0 && distance_point_segment(a0, b0, b1) == 0.0)
        || (d2 == 0.0 && distance_point_segment(a1, b0, b1) == 0.0)
        || (d3 == 0.0 && distance_point_segment(b0, a0, a1) == 0.0)
        || (d4 == 0.0 && distance_point_segment(b1, a0, a1) == 0.0)
}

/// Smallest distance between segments `[a0, a1]` and `[b0, b1]` (0 when they meet).
///
/// A disc moving linearly from `a0` to `a1` touches wall `[b0, b1]` during the move exactly
/// when this is below its radius: the swept-disc test against a wall.
pub fn distance_segment_segment(a0: Vec2, a1: Vec2, b0: Vec2, b1: Vec2) -> Real {
    if intersect_segment_segment(a0, a1, b0, b1) {
        return 0.0;
    }
    distance_point_segment(a0, b0, b1)
        .min(distance_point_segment(a1, b0, b1))
        .min(distance_point_segment(b0, a0, a1))
        .min(distance_point_segment(b1, a0, a1))
}

/// Samples a segment into points the way PySocialForce 1.1.2's `EnvState` does.
///
/// The number of points is `m = trunc(L · resolution)` with `L` the length computed as
/// `sqrt(fma(dy, dy, dx·dx))` (numpy's BLAS dot), and the points are numpy's
/// `linspace(start, end, m)` per coordinate: `start + k·(end − start)/(m − 1)`, the last point
/// set exactly to `end`.
/// Where PySocialForce would produce no point at all (a segment shorter than
/// `1/resolution`, which crashes the package) this returns the single point `start`,
/// so that every segment is seen by the obstacle force.
pub fn sample_segment_pysocialforce(segment: &Segment, resolution: Real) -> Vec<Vec2> {
    let count = (sample_count_pysocialforce(segment, resolution) as usize).max(1);
    let xs = linspace(segment.start.x, segment.end.x, count);
    let ys = linspace(segment.start.y, segment.end.y, count);
    xs.zip(ys).map(|(x, y)| Vec2::new(x, y)).collect()
}

/// How many points [`sample_segment_pysocialforce`] makes of `segment`, before the floor of
/// one, as a real number (`L · resolution`, truncated): what a caller bounds before sampling.
pub fn sample_count_pysocialforce(segment: &Segment, resolution: Real) -> Real {
    let d = segment.start - segment.end;
    let length = d.y.mul_add(d.y, d.x * d.x).sqrt();
    (length * resolution).trunc()
}

/// numpy's `linspace(start, stop, num)` with `endpoint=True`.
fn linspace(start: Real, stop: Real, num: usize) -> impl Iterator<Item = Real> {
    let div = num.saturating_sub(1).max(1) as Real;
    let delta = stop - start;
    let step = delta / div;
    (0..num).map(move |k| {
        if num > 1 && k == num - 1 {
            stop
        } else if step == 0.0 {
            (k as Real / div) * delta + start
        } else {
            k as Real * step + start
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distance_to_interior_end_and_degenerate_segment() {
        let a = Vec2::new(0.0, 0.0);
        let b = Vec2::new(4.0, 0.0);
        assert_eq!(distance_point_segment(Vec2::new(2.0, 3.0), a, b), 3.0);
        assert_eq!(distance_point_segment(Vec2::new(-3.0, 4.0), a, b), 5.0);
        assert_eq!(distance_point_segment(Vec2::new(7.0, 4.0), a, b), 5.0);
        assert_eq!(distance_point_segment(Vec2::new(3.0, 4.0), a, a), 5.0);
    }

    #[test]
    fn pysocialforce_sampling_counts_and_end_points() {
        // 4 m at 10 points per metre: 40 points, spacing 4/39, last point exactly the end.
        let seg = Segment::from_pysocialforce([0.0, 4.0, 2.0, 2.0]);
        let pts = sample_segment_pysocialforce(&seg, 10.0);
        assert_eq!(pts.len(), 40);
        assert_eq!(pts[0], Vec2::new(0.0, 2.0));
        assert_eq!(pts[39], Vec2::new(4.0, 2.0));
        assert_eq!(pts[1].x, 4.0 / 39.0);
        // The truncation quirk from the spec: nominal 27.7 m gives 276 points, not 277.
        let seg = Segment::from_pysocialforce([0.0, 16.619999999999997, 0.0, 22.16]);
        assert_eq!(sample_segment_pysocialforce(&seg, 10.0).len(), 276);
        // Shorter than the spacing: one point instead of PySocialForce's crash.
        let seg = Segment::from_pysocialforce([1.0, 1.05, 2.0, 2.0]);
        assert_eq!(
            sample_segment_pysocialforce(&seg, 10.0),
            vec![Vec2::new(1.0, 2.0)]
        );
    }

    #[test]
    fn segment_pairs_cross_touch_and_keep_apart() {
        let v = Vec2::new;
        // An X crosses; a T touches; parallel segments keep their gap.
        assert!(intersect_segment_segment(
            v(0.0, 0.0),
            v(2.0, 2.0),
            v(0.0, 2.0),
            v(2.0, 0.0)
        ));
        assert!(intersect_segment_segment(
            v(1.0, 0.0),
            v(1.0, 1.0),
            v(0.0, 1.0),
            v(2.0, 1.0)
        ));
        assert!(!intersect_segment_segment(
            v(0.0, 0.0),
            v(2.0, 0.0),
            v(0.0, 1.0),
            v(2.0, 1.0)
        ));
        assert_eq!(
            distance_segment_segment(v(0.0, 0.0), v(2.0, 2.0), v(0.0, 2.0), v(2.0, 0.0)),
            0.0
        );
        assert_eq!(
            distance_segment_segment(v(0.0, 0.0), v(2.0, 0.0), v(0.0, 1.0), v(2.0, 1.0)),
            1.0
        );
        // Collinear, apart along the line.
        assert_eq!(
            distance_segment_segment(v(0.0, 0.0), v(1.0, 0.0), v(3.0, 0.0), v(4.0, 0.0)),
            2.0
        );
        // Collinear and overlapping.
        assert!(intersect_segment_segment(
            v(0.0, 0.0),
            v(2.0, 0.0),
            v(1.0, 0.0),
            v(3.0, 0.0)
        ));
        // A point-like move next to a wall.
        assert_eq!(
            distance_segment_segment(v(1.0, 0.5), v(1.0, 0.5), v(0.0, 0.0), v(2.0, 0.0)),
            0.5
        );
    }

    #[test]
    fn pysocialforce_tuple_round_trips() {
        let line = [1.0, 2.0, 3.0, 4.0];
        let seg = Segment::from_pysocialforce(line);
        assert_eq!(seg.start, Vec2::new(1.0, 3.0));
        assert_eq!(seg.to_pysocialforce(), line);
    }
}
