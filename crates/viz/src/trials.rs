//! Figures of whole trials: one trial's paths (pedestrians by group, hulls, the robot's
//! timed path), two policies on the same scene side by side with the paper's Fig. 4 (right)
//! time series, or an animation; what `cargo xtask render` and `cargo xtask table1`'s
//! Fig. 4 draw.

use std::path::Path;

use eval::Trial;
use plotters::coord::Shift;
use plotters::prelude::*;

use crate::chart::WorldChart;
use crate::{
    Error, Result, attention_share, draw_error, extent, group_colour, hull_ring, world_chart,
};

/// Draws trials (one, or two side by side with the time series) into `out`: `.png`
/// (trajectories) or `.gif` (animation), written atomically.
pub fn draw_trials(trials: &[Trial], out: &Path) -> Result<()> {
    let ext = out.extension().and_then(|x| x.to_str()).unwrap_or("");
    let name = out
        .file_name()
        .and_then(|n| n.to_str())
        .ok_or_else(|| Error(format!("{}: the path has no file name", out.display())))?;
    let tmp = out.with_file_name(format!(".{name}.tmp.{ext}"));
    match ext {
        "png" => draw_png(trials, &tmp)?,
        "gif" => draw_gif(trials, &tmp)?,
        _ => {
            return Err(Error(format!(
                "{}: the file must end in .png or .gif",
                out.display()
            )));
        }
    }
    std::fs::rename(&tmp, out).map_err(|e| Error(format!("cannot write {}: {e}", out.display())))
}

fn draw_png(trials: &[Trial], path: &Path) -> Result<()> {
    let (w, h) = if trials.len() == 2 {
        (1600, 1400)
    } else {
        (900, 900)
    };
    let root = BitMapBackend::new(path, (w, h)).into_drawing_area();
    root.fill(&WHITE).map_err(draw_error)?;
    if trials.len() == 2 {
        let (top, bottom) = root.split_vertically(800);
        let panels = top.split_evenly((1, 2));
        for (area, t) in panels.iter().zip(trials) {
            trajectories(area, t)?;
        }
        let series = bottom.split_evenly((1, 2));
        time_series(
            &series[0],
            trials,
            "Mean robot–pedestrian distance",
            "distance (m)",
            |s| mean_present(s, s.human_distances.iter().copied()),
        )?;
        time_series(
            &series[1],
            trials,
            "Mean pedestrian speed",
            "speed (m/s)",
            |s| mean_present(s, s.human_velocities.iter().map(|v| v.length())),
        )?;
    } else {
        trajectories(&root, &trials[0])?;
    }
    root.present().map_err(draw_error)?;
    Ok(())
}

/// The mean of `values` (one per pedestrian slot) over the pedestrians present at the step:
/// a scene's parked slots (late starts, re-entries) are out of it.
fn mean_present(s: &crowdnav::StepRecord, values: impl Iterator<Item = f64>) -> f64 {
    let (sum, n) = values
        .enumerate()
        .filter(|(i, _)| s.human_active.get(*i).copied().unwrap_or(true))
        .fold((0.0, 0usize), |(sum, n), (_, v)| (sum + v, n + 1));
    sum / n.max(1) as f64
}

/// One trial's paths: pedestrians coloured by group (dots every second), group hulls every
/// 2 s, the robot's path with its position every second labelled with the time.
fn trajectories(area: &DrawingArea<BitMapBackend<'_>, Shift>, t: &Trial) -> Result<()> {
    let ext = extent(t);
    let title = format!(
        "{} · {} · trial {} · {:?} at {:.1} s{}",
        t.policy,
        t.setting,
        t.trial,
        t.outcome,
        t.duration(),
        if t.attention.is_empty() {
            ""
        } else {
            " · dot size: attention"
        }
    );
    let mut chart = world_chart(area, &title, ext, 22)?;
    crate::draw_walls(&mut chart, &t.walls)?;
    let per_second = (1.0 / t.time_step).round() as usize;
    for (g, members) in t.groups.iter().enumerate() {
        draw_group(&mut chart, t, g, members, ext, per_second)?;
    }
    draw_robot(&mut chart, t, per_second)
}

/// Group g's members: their paths while inside the chart, dots every second (sized by
/// attention when the trial has it), their goals, and the group's hull every 2 s.
fn draw_group(
    chart: &mut WorldChart<'_, '_>,
    t: &Trial,
    g: usize,
    members: &[usize],
    ext: f64,
    per_second: usize,
) -> Result<()> {
    let hull_every = 2 * per_second;
    let colour = group_colour(g);
    for &m in members {
        // Pedestrians of the paper's world walk on out of the crossing: draw each path
        // while it is inside the chart.
        let inside = |s: &&crowdnav::StepRecord| {
            let p = s.human_positions[m];
            p.x.abs().max(p.y.abs()) <= ext
        };
        // In a scripted scene pedestrians appear late and re-enter: one piece of path per
        // stretch of presence, broken where someone jumps back to its start.
        let scripted = t.steps.iter().any(|s| !s.human_active.is_empty());
        let present = |s: &crowdnav::StepRecord| s.human_active.get(m).copied().unwrap_or(true);
        let mut pieces: Vec<Vec<(f64, f64)>> = vec![Vec::new()];
        let mut last: Option<crowdnav::Vec2> = None;
        for s in &t.steps {
            let p = s.human_positions[m];
            let shown = present(s) && p.x.abs().max(p.y.abs()) <= ext;
            let jump = last.is_some_and(|q| (p - q).length() > 2.0);
            if !shown || jump {
                pieces.push(Vec::new());
            }
            if !shown && !scripted {
                break;
            }
            if shown {
                pieces.last_mut().expect("one piece").push((p.x, p.y));
            }
            last = shown.then_some(p);
        }
        for piece in pieces.into_iter().filter(|p| p.len() >= 2) {
            chart
                .draw_series(LineSeries::new(piece, colour.stroke_width(2)))
                .map_err(draw_error)?;
        }
        let inside = |s: &&crowdnav::StepRecord| inside(s) && (scripted || present(s));
        // Dots every second; with attention, their size is the pedestrian's weight.
        let sized = !t.attention.is_empty();
        chart
            .draw_series(
                t.steps
                    .iter()
                    .enumerate()
                    .step_by(per_second)
                    .filter(|(_, s)| inside(s) && present(s))
                    .map(|(k, s)| {
                        let r = if sized {
                            2 + (7.0 * attention_share(t, k, m)).round() as i32
                        } else {
                            3
                        };
                        Circle::new(
                            (s.human_positions[m].x, s.human_positions[m].y),
                            r,
                            colour.filled(),
                        )
                    }),
            )
            .map_err(draw_error)?;
        let goal = t.human_goals[m];
        if goal.x.abs().max(goal.y.abs()) <= ext {
            chart
                .draw_series([Cross::new((goal.x, goal.y), 6, colour.stroke_width(2))])
                .map_err(draw_error)?;
        }
    }
    if members.len() >= 2 {
        let all_inside = |s: &&crowdnav::StepRecord| {
            members.iter().all(|&m| {
                let p = s.human_positions[m];
                p.x.abs().max(p.y.abs()) <= ext && s.human_active.get(m).copied().unwrap_or(true)
            })
        };
        for s in t.steps.iter().step_by(hull_every).filter(all_inside) {
            let ring = hull_ring(members.iter().map(|&m| s.human_positions[m]));
            chart
                .draw_series(LineSeries::new(ring, colour.mix(0.5).stroke_width(1)))
                .map_err(draw_error)?;
        }
    }
    Ok(())
}

/// The robot's path, its position every second labelled with the time, its goal, and
/// the legend.
fn draw_robot<'a, 'b: 'a>(
    chart: &mut WorldChart<'a, 'b>,
    t: &Trial,
    per_second: usize,
) -> Result<()> {
    let robot = BLACK;
    let path: Vec<(f64, f64)> = std::iter::once(t.robot_start)
        .chain(t.steps.iter().map(|s| s.robot_position))
        .map(|p| (p.x, p.y))
        .collect();
    chart
        .draw_series(LineSeries::new(path, robot.stroke_width(3)))
        .map_err(draw_error)?
        .label("robot")
        .legend(move |(x, y)| PathElement::new([(x - 10, y), (x + 10, y)], robot.stroke_width(3)));
    for s in t.steps.iter().skip(per_second - 1).step_by(per_second) {
        let p = s.robot_position;
        chart
            .draw_series([EmptyElement::at((p.x, p.y))
                + Circle::new((0, 0), 4, robot.filled())
                + Text::new(format!("{:.0}s", s.time), (6, -14), ("sans-serif", 13))])
            .map_err(draw_error)?;
    }
    crate::chart::robot_goal_and_legend(chart, t.robot_goal, 14)
}

/// A quantity over time for each trial (the paper's Fig. 4, right).
fn time_series(
    area: &DrawingArea<BitMapBackend<'_>, Shift>,
    trials: &[Trial],
    title: &str,
    y_desc: &str,
    value: impl Fn(&crowdnav::StepRecord) -> f64,
) -> Result<()> {
    let t_max = trials.iter().map(Trial::duration).fold(1.0, f64::max);
    let y_max = trials
        .iter()
        .flat_map(|t| t.steps.iter().map(&value))
        .fold(0.1, f64::max)
        * 1.1;
    let mut chart = ChartBuilder::on(area)
        .caption(title, ("sans-serif", 22))
        .margin(15)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..t_max, 0.0..y_max)
        .map_err(draw_error)?;
    chart
        .configure_mesh()
        .x_desc("time (s)")
        .y_desc(y_desc)
        .light_line_style(WHITE)
        .label_style(("sans-serif", 14))
        .draw()
        .map_err(draw_error)?;
    for (k, t) in trials.iter().enumerate() {
        let colour = [RGBColor(31, 119, 180), RGBColor(214, 39, 40)][k % 2];
        let pts: Vec<(f64, f64)> = t.steps.iter().map(|s| (s.time, value(s))).collect();
        chart
            .draw_series(LineSeries::new(pts, colour.stroke_width(3)))
            .map_err(draw_error)?
            .label(t.policy.clone())
            .legend(move |(x, y)| {
                PathElement::new([(x - 10, y), (x + 10, y)], colour.stroke_width(3))
            });
    }
    chart
        .configure_series_labels()
        .label_font(("sans-serif", 14))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
        .map_err(draw_error)?;
    Ok(())
}

/// An animation: one frame per step (4 per second of simulated time), pedestrians as discs
/// coloured by group, group hulls, goals and the robot; two panels with `--compare`.
fn draw_gif(trials: &[Trial], path: &Path) -> Result<()> {
    let frames = trials.iter().map(|t| t.steps.len()).max().unwrap_or(0);
    let delay_ms = (trials[0].time_step * 1000.0) as u32;
    let width = 600 * trials.len() as u32;
    let root = BitMapBackend::gif(path, (width, 620), delay_ms)
        .map_err(draw_error)?
        .into_drawing_area();
    for k in 0..frames {
        root.fill(&WHITE).map_err(draw_error)?;
        let panels = root.split_evenly((1, trials.len()));
        for (area, t) in panels.iter().zip(trials) {
            crate::draw_frame(area, t, Some(k.min(t.steps.len() - 1)))?;
        }
        root.present().map_err(draw_error)?;
    }
    Ok(())
}
