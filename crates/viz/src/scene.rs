//! The figure of one scene before it runs: the walls, pedestrians by group with their goals
//! (and routes) and the groups' hulls, the robot's start and goal (`cargo xtask scenarios
//! --render`).

use std::path::Path;

use crowdnav::{Scene, WallConfig};
use plotters::prelude::*;

use crate::{Error, Result, draw_error, group_colour, hull_ring, register_font, world_chart};

/// Draws one scene: pedestrians (filled discs at their starts, crosses at their goals,
/// coloured by group), each multi-member group's convex hull at the start, and the robot's
/// start and goal, over the walls; a scripted scene's routes are dashed, its late starters
/// hollow, its empty slots left out. Writes a PNG (written to a temporary file, then
/// renamed).
pub fn draw_scene(
    scene: &Scene,
    walls: &[WallConfig],
    radius: f64,
    title: &str,
    path: &Path,
) -> Result<()> {
    register_font();
    let name = path
        .file_name()
        .and_then(|n| n.to_str())
        .ok_or_else(|| Error(format!("{}: the path has no file name", path.display())))?;
    // A temporary sibling that keeps the `.png` extension (the encoder picks the format
    // from it), renamed into place once complete.
    let tmp = path.with_file_name(format!(".{name}.tmp.png"));
    {
        let root = BitMapBackend::new(&tmp, (900, 900)).into_drawing_area();
        root.fill(&WHITE).map_err(draw_error)?;
        let present = |m: usize| scene.plan.get(m).is_none_or(|p| p.present);
        let extent = scene
            .starts
            .iter()
            .chain(&scene.goals)
            .enumerate()
            .filter(|(k, _)| present(k % scene.starts.len().max(1)))
            .map(|(_, p)| p)
            .chain([&scene.robot_start, &scene.robot_goal])
            .map(|p| p.x.abs().max(p.y.abs()))
            .fold(crate::walls_extent(walls), f64::max)
            + 1.0;
        let mut chart = world_chart(&root, title, extent, 26)?;
        crate::draw_walls(&mut chart, walls)?;
        // Pixels per metre, to draw discs at their true radius.
        let ppm = 820.0 / (2.0 * extent);
        let disc = (radius * ppm).round().max(2.0) as i32;
        for (g, members) in scene.groups.iter().enumerate() {
            let colour = group_colour(g);
            let label = if members.len() == 1 {
                format!("individual {g}")
            } else {
                format!("group {g} ({})", members.len())
            };
            if members.len() >= 2 {
                let ring = hull_ring(members.iter().map(|&m| scene.starts[m]));
                chart
                    .draw_series(LineSeries::new(ring, colour.stroke_width(2)))
                    .map_err(draw_error)?;
            }
            for &m in members {
                if let Some(plan) = scene.plan.get(m).filter(|p| !p.waypoints.is_empty()) {
                    let route: Vec<(f64, f64)> = std::iter::once(scene.starts[m])
                        .chain(plan.waypoints.iter().copied())
                        .chain([scene.goals[m]])
                        .map(|p| (p.x, p.y))
                        .collect();
                    chart
                        .draw_series(DashedLineSeries::new(route, 6, 4, colour.stroke_width(1)))
                        .map_err(draw_error)?;
                }
            }
            let late = |m: usize| scene.plan.get(m).is_some_and(|p| p.start_time > 0.0);
            chart
                .draw_series(members.iter().map(|&m| {
                    let p = scene.starts[m];
                    let style = if late(m) {
                        colour.stroke_width(2)
                    } else {
                        colour.mix(0.7).filled()
                    };
                    Circle::new((p.x, p.y), disc, style)
                }))
                .map_err(draw_error)?
                .label(label)
                .legend(move |(x, y)| Circle::new((x, y), 6, colour.filled()));
            chart
                .draw_series(members.iter().map(|&m| {
                    let p = scene.goals[m];
                    Cross::new((p.x, p.y), 6, colour.stroke_width(2))
                }))
                .map_err(draw_error)?;
        }
        let robot = BLACK;
        let (s, g) = (scene.robot_start, scene.robot_goal);
        chart
            .draw_series([Circle::new((s.x, s.y), disc, robot.filled())])
            .map_err(draw_error)?
            .label("robot start")
            .legend(move |(x, y)| Circle::new((x, y), 6, robot.filled()));
        crate::chart::robot_goal_and_legend(&mut chart, g, 15)?;
        root.present().map_err(draw_error)?;
    }
    std::fs::rename(&tmp, path).map_err(|e| Error(format!("cannot write {}: {e}", path.display())))
}
