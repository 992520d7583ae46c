//! One frame of a trial: pedestrians as discs coloured by group (shaded by the policy's
//! attention when it has one), group hulls, goals and the robot; as a plotters drawing or
//! as an RGB image.

use crowdnav::StepRecord;
use eval::Trial;
use plotters::coord::Shift;
use plotters::prelude::*;

use crate::{Result, draw_error, group_colour, hull_ring, register_font, world_chart};

/// Farthest point drawn (m): the paper's world puts goals 400 m away and pedestrians walk
/// on past the crossing; the figure shows the crossing.
const MAX_EXTENT: f64 = 9.0;

/// Half-width of the square drawn around the origin (m): the crossing, or the walls.
pub fn extent(trial: &Trial) -> f64 {
    let walls = crate::walls_extent(&trial.walls);
    if walls > 0.0 {
        return walls + 0.5;
    }
    (trial
        .steps
        .iter()
        .flat_map(|s| s.human_positions.iter().chain([&s.robot_position]))
        .chain(&trial.human_goals)
        .map(|p| p.x.abs().max(p.y.abs()))
        .filter(|d| *d <= MAX_EXTENT)
        .fold(4.5, f64::max)
        + 0.8)
        .min(MAX_EXTENT + 0.8)
}

/// A pedestrian's attention weight at step k relative to the largest at that step (1 for
/// policies without attention).
pub fn attention_share(t: &Trial, k: usize, m: usize) -> f64 {
    match t.attention.get(k) {
        Some(w) if !w.is_empty() => {
            let max = w.iter().copied().fold(0f32, f32::max).max(1e-6);
            (w.get(m).copied().unwrap_or(0.0) / max) as f64
        }
        _ => 1.0,
    }
}

/// A wall-aware network's wall rows at step `k`: the pieces it sensed, in orange, shaded by
/// their weight against the largest weight of that step (pedestrians' included).
fn draw_wall_attention(
    chart: &mut crate::chart::WorldChart<'_, '_>,
    t: &Trial,
    k: usize,
) -> Result<()> {
    let Some(pieces) = t.wall_attention.get(k) else {
        return Ok(());
    };
    let people = t.attention.get(k).map_or(&[][..], |w| &w[..]);
    let max = people
        .iter()
        .chain(pieces.iter().map(|p| &p.weight))
        .copied()
        .fold(0f32, f32::max)
        .max(1e-6);
    chart
        .draw_series(pieces.iter().map(|p| {
            let shade = 0.15 + 0.85 * f64::from(p.weight / max);
            PathElement::new(
                vec![(p.a.x, p.a.y), (p.b.x, p.b.y)],
                RGBColor(230, 120, 0).mix(shade).stroke_width(4),
            )
        }))
        .map_err(draw_error)?;
    Ok(())
}

/// Draws the state after step `k` of `t` (`None`: the state at time 0) into `area`.
pub fn draw_frame(
    area: &DrawingArea<BitMapBackend<'_>, Shift>,
    t: &Trial,
    k: Option<usize>,
) -> Result<()> {
    let start;
    let s = match k {
        Some(k) => &t.steps[k],
        None => {
            start = StepRecord {
                robot_position: t.robot_start,
                robot_velocity: t.robot_start_velocity,
                human_positions: t.human_starts.clone(),
                human_velocities: t.human_start_velocities.clone(),
                ..StepRecord::default()
            };
            &start
        }
    };
    // The attention weights behind step k's action (at time 0: the first action's).
    let k_att = k.unwrap_or(0);
    let ext = extent(t);
    let title = format!(
        "{} · {} · trial {} · t = {:.2} s",
        t.policy, t.setting, t.trial, s.time
    );
    let mut chart = world_chart(area, &title, ext, 18)?;
    let ppm = 540.0 / (2.0 * ext);
    let disc = (t.human_radius * ppm).round().max(2.0) as i32;
    crate::draw_walls(&mut chart, &t.walls)?;
    draw_wall_attention(&mut chart, t, k_att)?;
    let inside = |m: &usize| {
        let p = s.human_positions[*m];
        p.x.abs().max(p.y.abs()) <= ext && s.human_active.get(*m).copied().unwrap_or(true)
    };
    for (g, all) in t.groups.iter().enumerate() {
        let colour = group_colour(g);
        // Pedestrians that walked out of the chart are not drawn.
        let members: Vec<usize> = all.iter().copied().filter(inside).collect();
        if members.len() >= 2 && members.len() == all.len() {
            let ring = hull_ring(members.iter().map(|&m| s.human_positions[m]));
            chart
                .draw_series(LineSeries::new(ring, colour.stroke_width(2)))
                .map_err(draw_error)?;
        }
        // With attention, a pedestrian's shade is its weight (darkest: the largest).
        chart
            .draw_series(members.iter().map(|&m| {
                let p = s.human_positions[m];
                let shade = 0.15 + 0.85 * attention_share(t, k_att, m);
                Circle::new((p.x, p.y), disc, colour.mix(shade).filled())
            }))
            .map_err(draw_error)?;
        if let Some(w) = t.attention.get(k_att) {
            chart
                .draw_series(members.iter().map(|&m| {
                    let p = s.human_positions[m];
                    Text::new(
                        format!("{:.2}", w.get(m).copied().unwrap_or(0.0)),
                        (p.x + 0.35, p.y + 0.35),
                        ("sans-serif", 12),
                    )
                }))
                .map_err(draw_error)?;
        }
        chart
            .draw_series(
                members
                    .iter()
                    .map(|&m| t.human_goals[m])
                    .filter(|g| g.x.abs().max(g.y.abs()) <= ext)
                    .map(|g| Cross::new((g.x, g.y), 5, colour.stroke_width(2))),
            )
            .map_err(draw_error)?;
    }
    let r = s.robot_position;
    let robot_disc = (t.robot_radius * ppm).round().max(2.0) as i32;
    let hit = s.outcome == Some(crowdnav::Outcome::Collision);
    let colour = if hit { RED } else { BLACK };
    chart
        .draw_series([Circle::new((r.x, r.y), robot_disc, colour.filled())])
        .map_err(draw_error)?;
    let g = t.robot_goal;
    chart
        .draw_series([TriangleMarker::new((g.x, g.y), 9, RED.filled())])
        .map_err(draw_error)?;
    Ok(())
}

/// The state after step `k` (`None`: time 0) as a `height × width × 3` RGB image.
pub fn frame_rgb(t: &Trial, k: Option<usize>, width: u32, height: u32) -> Result<Vec<u8>> {
    register_font();
    let mut buffer = vec![0u8; (width * height * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buffer, (width, height)).into_drawing_area();
        root.fill(&WHITE).map_err(draw_error)?;
        draw_frame(&root, t, k)?;
        root.present().map_err(draw_error)?;
    }
    Ok(buffer)
}
