//! Convex hulls of point sets, point–polygon distance and containment.
//!
//! The hull is Andrew's monotone chain over a reused buffer, so that recomputing a group's
//! hull every environment step allocates nothing (parry's quickhull, which the tests use as
//! the reference, allocates several vectors per call). Every degenerate case a pedestrian
//! group produces (one member, two members, members in a line, members on one spot) has a
//! defined answer.

use serde::{Deserialize, Serialize};

use crate::{Real, Vec2, distance_point_segment};

/// The convex hull of a finite point set, stored as its vertices in counter-clockwise order
/// without repetition.
///
/// Degenerate sets give degenerate hulls, which the queries treat as what they are:
/// no point gives an empty hull (every distance is infinite, nothing is inside),
/// one distinct point gives that point, and two distinct or collinear points give the
/// segment between the two extreme points.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct ConvexHull {
    vertices: Vec<Vec2>,
    #[serde(skip)]
    scratch: Vec<Vec2>,
}

impl ConvexHull {
    /// Computes the hull of `points`; non-finite points are ignored.
    pub fn from_points(points: &[Vec2]) -> Self {
        let mut hull = Self::default();
        hull.recompute(points);
        hull
    }

    /// Recomputes the hull in place, reusing this hull's storage.
    pub fn recompute(&mut self, points: &[Vec2]) {
        let pts = &mut self.scratch;
        pts.clear();
        pts.extend(points.iter().copied().filter(|p| p.is_finite()));
        pts.sort_unstable_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
        pts.dedup();
        let hull = &mut self.vertices;
        hull.clear();
        if pts.len() <= 2 {
            hull.extend_from_slice(pts);
            return;
        }
        // Lower chain left to right, then upper chain right to left; a turn that is not
        // strictly counter-clockwise is popped, so collinear points drop out.
        let turn = |o: Vec2, a: Vec2, b: Vec2| (a - o).perp_dot(b - o);
        for &p in pts.iter() {
            while hull.len() >= 2 && turn(hull[hull.len() - 2], hull[hull.len() - 1], p) <= 0.0 {
                hull.pop();
            }
            hull.push(p);
        }
        let lower = hull.len() + 1;
        for &p in pts.iter().rev().skip(1) {
            while hull.len() >= lower && turn(hull[hull.len() - 2], hull[hull.len() - 1], p) <= 0.0
            {
                hull.pop();
            }
            hull.push(p);
        }
        hull.pop(); // the first point, reached again
    }

    /// The vertices, counter-clockwise (a point or a segment for degenerate hulls).
    pub fn vertices(&self) -> &[Vec2] {
        &self.vertices
    }

    /// `true` for the hull of no point.
    pub fn is_empty(&self) -> bool {
        self.vertices.is_empty()
    }

    /// Distance from `point` to the hull, 0 inside or on it; infinite for an empty hull.
    pub fn distance_to_point(&self, point: Vec2) -> Real {
        match self.vertices.as_slice() {
            [] => Real::INFINITY,
            [v] => (point - *v).length(),
            [a, b] => distance_point_segment(point, *a, *b),
            polygon => distance_point_polygon(point, polygon),
        }
    }

    /// Whether `point` lies inside or on the hull (on the segment or point when degenerate).
    pub fn contains_point(&self, point: Vec2) -> bool {
        self.distance_to_point(point) == 0.0
    }
}

/// Distance from `point` to the convex polygon with counter-clockwise `vertices`: 0 inside or
/// on the boundary, else the distance to the nearest edge.
///
/// Fewer than three vertices are treated as a point or a segment; no vertex gives infinity.
pub fn distance_point_polygon(point: Vec2, vertices: &[Vec2]) -> Real {
    match vertices {
        [] => Real::INFINITY,
        [v] => (point - *v).length(),
        [a, b] => distance_point_segment(point, *a, *b),
        _ => {
            if parry2d_f64::utils::point_in_convex_poly2d(point, vertices) {
                return 0.0;
            }
            let n = vertices.len();
            (0..n)
                .map(|i| distance_point_segment(point, vertices[i], vertices[(i + 1) % n]))
                .fold(Real::INFINITY, Real::min)
        }
    }
}

/// Area of the simple polygon `vertices` (shoelace formula; any orientation, 0 for fewer
/// than three vertices).
pub fn area_polygon(vertices: &[Vec2]) -> Real {
    let n = vertices.len();
    if n < 3 {
        return 0.0;
    }
    let twice: Real = (0..n)
        .map(|i| vertices[i].perp_dot(vertices[(i + 1) % n]))
        .sum();
    twice.abs() / 2.0
}

/// Whether `point` is inside the simple polygon `vertices` (any orientation, convex or not).
pub fn point_in_polygon(point: Vec2, vertices: &[Vec2]) -> bool {
    parry2d_f64::utils::point_in_poly2d(point, vertices)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(x: Real, y: Real) -> Vec2 {
        Vec2::new(x, y)
    }

    #[test]
    fn polygon_areas() {
        let square = [v(0.0, 0.0), v(2.0, 0.0), v(2.0, 2.0), v(0.0, 2.0)];
        assert_eq!(area_polygon(&square), 4.0);
        let mut cw = square;
        cw.reverse();
        assert_eq!(area_polygon(&cw), 4.0);
        assert_eq!(area_polygon(&square[..2]), 0.0);
    }

    #[test]
    fn square_with_interior_point_and_duplicates() {
        let pts = [
            v(0.0, 0.0),
            v(1.0, 0.0),
            v(1.0, 1.0),
            v(0.0, 1.0),
            v(0.5, 0.5),
            v(1.0, 1.0),
        ];
        let hull = ConvexHull::from_points(&pts);
        assert_eq!(hull.vertices().len(), 4);
        let area: Real = (0..4)
            .map(|i| hull.vertices()[i].perp_dot(hull.vertices()[(i + 1) % 4]))
            .sum::<Real>()
            / 2.0;
        assert!(
            (area - 1.0).abs() < 1e-12,
            "counter-clockwise, unit area: {area}"
        );
        assert_eq!(hull.distance_to_point(v(0.5, 0.5)), 0.0);
        assert_eq!(hull.distance_to_point(v(1.0, 0.5)), 0.0);
        assert!((hull.distance_to_point(v(2.0, 2.0)) - 2.0_f64.sqrt()).abs() < 1e-12);
        assert!((hull.distance_to_point(v(0.5, -0.25)) - 0.25).abs() < 1e-12);
    }

    #[test]
    fn degenerate_sets() {
        assert!(ConvexHull::from_points(&[]).is_empty());
        assert_eq!(
            ConvexHull::from_points(&[]).distance_to_point(v(0.0, 0.0)),
            Real::INFINITY
        );

        let one = ConvexHull::from_points(&[v(1.0, 1.0), v(1.0, 1.0)]);
        assert_eq!(one.vertices(), &[v(1.0, 1.0)]);
        assert_eq!(one.distance_to_point(v(4.0, 5.0)), 5.0);

        let two = ConvexHull::from_points(&[v(0.0, 0.0), v(2.0, 0.0)]);
        assert_eq!(two.vertices().len(), 2);
        assert_eq!(two.distance_to_point(v(1.0, 0.0)), 0.0);
        assert_eq!(two.distance_to_point(v(1.0, 0.5)), 0.5);

        let line = ConvexHull::from_points(&[v(1.0, 1.0), v(0.0, 0.0), v(3.0, 3.0), v(2.0, 2.0)]);
        assert_eq!(line.vertices(), &[v(0.0, 0.0), v(3.0, 3.0)]);
        assert_eq!(line.distance_to_point(v(2.0, 2.0)), 0.0);

        let with_nan = ConvexHull::from_points(&[v(Real::NAN, 0.0), v(1.0, 2.0)]);
        assert_eq!(with_nan.vertices(), &[v(1.0, 2.0)]);
    }

    #[test]
    fn point_in_nonconvex_polygon() {
        let l_shape = [
            v(0.0, 0.0),
            v(2.0, 0.0),
            v(2.0, 1.0),
            v(1.0, 1.0),
            v(1.0, 2.0),
            v(0.0, 2.0),
        ];
        assert!(point_in_polygon(v(0.5, 1.5), &l_shape));
        assert!(!point_in_polygon(v(1.5, 1.5), &l_shape));
    }
}
