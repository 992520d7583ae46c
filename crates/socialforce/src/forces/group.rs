//! The three group forces of Moussaïd et al. (2010) as PySocialForce implements them:
//! coherence (towards the group's centre), repulsion (between members that stand too close)
//! and gaze (keeping the others in view).
//!
//! Groups are given as one flat member list and a range per group, in the caller's order:
//! that order sets the summation order, as in the package.

use std::ops::Range;

use crate::forces::normalize_with;
use crate::{Real, Vec2};

/// Members of every group, flattened.
pub(crate) struct Groups<'a> {
    pub(crate) members: &'a [usize],
    pub(crate) ranges: &'a [Range<usize>],
}

impl Groups<'_> {
    fn iter(&self) -> impl Iterator<Item = &[usize]> {
        self.ranges.iter().map(|r| &self.members[r.clone()])
    }
}

/// Sequential centre of mass of the members, skipping list position `skip` (if any).
#[inline]
fn centre(positions: &[Vec2], members: &[usize], skip: Option<usize>) -> Vec2 {
    let mut sum = Vec2::ZERO;
    let mut count = 0usize;
    for (a, &m) in members.iter().enumerate() {
        if Some(a) != skip {
            sum.x += positions[m].x;
            sum.y += positions[m].y;
            count += 1;
        }
    }
    Vec2::new(sum.x / count as Real, sum.y / count as Real)
}

/// Coherence, PySocialForce's `GroupCoherenceForceAlt`: the distance to the centre is read
/// from an empty slice and is always 0, so each member is pulled by the linear spring
/// `(c − p) · (tanh(−(k − 1)/2) + 1)/2`.
pub(crate) fn coherence_pysocialforce(
    positions: &[Vec2],
    groups: &Groups<'_>,
    factor: Real,
    out: &mut [Vec2],
) {
    coherence(positions, groups, factor, out, |_, threshold| {
        ((0.0 - threshold).tanh() + 1.0) / 2.0
    });
}

/// Coherence as intended (pedsim_ros): `(c − p) · (tanh(‖c − p‖ − (k − 1)/2) + 1)/2`,
/// evaluated as the equal logistic `1/(1 + exp(−2(‖c − p‖ − (k − 1)/2)))` (one `exp`
/// instead of a `tanh`, which costs three times as much).
pub(crate) fn coherence_corrected(
    positions: &[Vec2],
    groups: &Groups<'_>,
    factor: Real,
    out: &mut [Vec2],
) {
    coherence(positions, groups, factor, out, |to_centre, threshold| {
        1.0 / (1.0 + (-2.0 * (to_centre.length() - threshold)).exp())
    });
}

fn coherence(
    positions: &[Vec2],
    groups: &Groups<'_>,
    factor: Real,
    out: &mut [Vec2],
    softened: impl Fn(Vec2, Real) -> Real,
) {
    out.fill(Vec2::ZERO);
    for members in groups.iter() {
        let threshold = (members.len() - 1) as Real / 2.0;
        let c = centre(positions, members, None);
        for &m in members {
            let to_centre = c - positions[m];
            let w = softened(to_centre, threshold);
            out[m].x += to_centre.x * w;
            out[m].y += to_centre.y * w;
        }
    }
    scale(out, factor);
}

/// Repulsion between members closer than the threshold: `Σ_{j≠i} (p_i − p_j)` over the
/// pairs for which `within(p_i − p_j)` holds (`‖p_i − p_j‖ ≤ threshold`: a pair exactly at
/// the threshold still counts), unnormalised. Same in both profiles but for how the
/// distance is compared.
pub(crate) fn repulsive(
    positions: &[Vec2],
    groups: &Groups<'_>,
    factor: Real,
    within: impl Fn(Vec2) -> bool,
    out: &mut [Vec2],
) {
    out.fill(Vec2::ZERO);
    for members in groups.iter() {
        for (a, &i) in members.iter().enumerate() {
            let mut acc = Vec2::ZERO;
            for (b, &j) in members.iter().enumerate() {
                if a != b {
                    let diff = positions[i] - positions[j];
                    if within(diff) {
                        acc.x += diff.x;
                        acc.y += diff.y;
                    }
                }
            }
            out[i].x += acc.x;
            out[i].y += acc.y;
        }
    }
    scale(out, factor);
}

/// Gaze, PySocialForce's `GroupGazeForceAlt`: `((ℓ·α)/D) · ê` with `ê, D` the goal
/// direction and distance, `ℓ` the distance to the other members' centre and `α` the cosine
/// between the two directions (`np.dot`, an FMA on the recording machine).
///
/// At the goal `D = 0` and the package gives `0/0 = NaN`; `corrected` gives 0 there
/// instead, and takes the cosine as a plain dot product (an FMA is a library call on the
/// baseline x86-64 target).
pub(crate) fn gaze(
    positions: &[Vec2],
    goal_dir: &[(Vec2, Real)],
    groups: &Groups<'_>,
    factor: Real,
    corrected: bool,
    norm: impl Fn(Vec2) -> Real + Copy,
    out: &mut [Vec2],
) {
    out.fill(Vec2::ZERO);
    for members in groups.iter() {
        if members.len() <= 1 {
            continue;
        }
        // The corrected profile takes the others' centre as (sum − own)/(k − 1), O(k) per
        // group; the package sums the others afresh for each member, O(k²).
        let sum: Vec2 = members.iter().map(|&m| positions[m]).sum();
        let others_count = (members.len() - 1) as Real;
        for (a, &i) in members.iter().enumerate() {
            let others = if corrected {
                (sum - positions[i]) / others_count
            } else {
                centre(positions, members, Some(a))
            };
            let (e, goal_dist) = goal_dir[i];
            let s = if corrected {
                if goal_dist == 0.0 {
                    continue;
                }
                // ℓ·(ê·q̂) = ê·(c − p): no square root or division needed.
                e.dot(others - positions[i]) / goal_dist
            } else {
                let (q, dist) = normalize_with(others - positions[i], norm);
                let alpha = e.y.mul_add(q.y, e.x * q.x);
                (dist * alpha) / goal_dist
            };
            out[i].x += s * e.x;
            out[i].y += s * e.y;
        }
    }
    scale(out, factor);
}

fn scale(out: &mut [Vec2], factor: Real) {
    for f in out {
        f.x *= factor;
        f.y *= factor;
    }
}
