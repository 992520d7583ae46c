//! `cargo xtask render --policy NAME --setting S --humans N --trial I --out FILE.png|.gif
//! [--compare NAME2]`: draws one evaluated trial (trajectories, or an animation), or two
//! policies on the same scene side by side with the paper's Fig. 4 (right) time series.

use std::path::PathBuf;

use anyhow::{Context, Result, anyhow, bail};
use crowdnav::{EnvConfig, Grouping};
use eval::{Setting, Trial, run_trial};
use plotters::coord::Shift;
use plotters::prelude::*;

use groupnav_viz::{attention_share, extent, group_colour, hull_ring, register_font, world_chart};

#[derive(clap::Args)]
pub(crate) struct Args {
    /// Policy to draw.
    #[arg(long)]
    policy: String,
    /// Second policy, drawn beside the first on the same scene.
    #[arg(long)]
    compare: Option<String>,
    /// `single` or `stochastic`.
    #[arg(long, default_value = "stochastic")]
    setting: String,
    /// Number of pedestrians.
    #[arg(long, default_value_t = 5)]
    humans: usize,
    /// Trial (episode) index.
    #[arg(long, default_value_t = 0)]
    trial: u64,
    /// Master seed (as for `cargo xtask eval`).
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Output: `.png` (trajectories) or `.gif` (animation).
    #[arg(long)]
    out: PathBuf,
    /// Environment config (default: the shipped `configs/crowdnav.toml` values;
    /// `configs/paper.toml` for the paper's world).
    #[arg(long)]
    config: Option<PathBuf>,
}

type DrawResult<T> = Result<T, anyhow::Error>;

fn e<E: std::fmt::Display>(err: E) -> anyhow::Error {
    anyhow!("{err}")
}

pub(crate) fn run(args: &Args) -> Result<()> {
    register_font();
    let grouping = match args.setting.as_str() {
        "single" => Grouping::Single,
        "stochastic" => Grouping::Stochastic,
        other => bail!("--setting {other}: expected single or stochastic"),
    };
    let setting = Setting {
        grouping,
        n_humans: args.humans,
    };
    let base = match &args.config {
        Some(path) => EnvConfig::from_toml_file(path)?,
        None => EnvConfig::default(),
    };
    let cfg = setting.config(&base);
    cfg.validate().context("invalid setting")?;
    let mut trials = Vec::new();
    for name in std::iter::once(&args.policy).chain(args.compare.as_ref()) {
        let choice = eval::agents::Choice::parse(name, &cfg)?;
        let mut agent = choice.make();
        trials.push(run_trial(
            &cfg,
            &setting.name(),
            args.seed,
            args.trial,
            choice.name(),
            &mut agent,
        )?);
    }
    draw_trials(&trials, &args.out)?;
    for t in &trials {
        eprintln!("{}: {:?} after {:.2} s", t.policy, t.outcome, t.duration());
    }
    eprintln!("wrote {}", args.out.display());
    Ok(())
}

/// Draws trials (one, or two side by side with the time series) into `out`: `.png`
/// (trajectories) or `.gif` (animation), written atomically.
pub(crate) fn draw_trials(trials: &[Trial], out: &std::path::Path) -> Result<()> {
    let ext = out.extension().and_then(|x| x.to_str()).unwrap_or("");
    let name = out
        .file_name()
        .and_then(|n| n.to_str())
        .context("--out has no file name")?;
    let tmp = out.with_file_name(format!(".{name}.tmp.{ext}"));
    match ext {
        "png" => draw_png(trials, &tmp)?,
        "gif" => draw_gif(trials, &tmp)?,
        _ => bail!("--out {}: the file must end in .png or .gif", out.display()),
    }
    std::fs::rename(&tmp, out).with_context(|| format!("cannot write {}", out.display()))?;
    Ok(())
}

fn draw_png(trials: &[Trial], path: &std::path::Path) -> DrawResult<()> {
    let (w, h) = if trials.len() == 2 {
        (1600, 1400)
    } else {
        (900, 900)
    };
    let root = BitMapBackend::new(path, (w, h)).into_drawing_area();
    root.fill(&WHITE).map_err(e)?;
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
            |s| s.human_distances.iter().sum::<f64>() / s.human_distances.len().max(1) as f64,
        )?;
        time_series(
            &series[1],
            trials,
            "Mean pedestrian speed",
            "speed (m/s)",
            |s| {
                s.human_velocities.iter().map(|v| v.length()).sum::<f64>()
                    / s.human_velocities.len().max(1) as f64
            },
        )?;
    } else {
        trajectories(&root, &trials[0])?;
    }
    root.present().map_err(e)?;
    Ok(())
}

/// One trial's paths: pedestrians coloured by group (dots every second), group hulls every
/// 2 s, the robot's path with its position every second labelled with the time.
fn trajectories(area: &DrawingArea<BitMapBackend<'_>, Shift>, t: &Trial) -> DrawResult<()> {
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
    let per_second = (1.0 / t.time_step).round() as usize;
    for (g, members) in t.groups.iter().enumerate() {
        draw_group(&mut chart, t, g, members, ext, per_second)?;
    }
    draw_robot(&mut chart, t, per_second)
}

/// The chart of one trial (world coordinates in metres).
type WorldChart<'a, 'b> =
    ChartContext<'a, BitMapBackend<'b>, Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>>;

/// Group g's members: their paths while inside the chart, dots every second (sized by
/// attention when the trial has it), their goals, and the group's hull every 2 s.
fn draw_group(
    chart: &mut WorldChart<'_, '_>,
    t: &Trial,
    g: usize,
    members: &[usize],
    ext: f64,
    per_second: usize,
) -> DrawResult<()> {
    let hull_every = 2 * per_second;
    let colour = group_colour(g);
    for &m in members {
        // Pedestrians of the paper's world walk on out of the crossing: draw each path
        // while it is inside the chart.
        let inside = |s: &&crowdnav::StepRecord| {
            let p = s.human_positions[m];
            p.x.abs().max(p.y.abs()) <= ext
        };
        let path: Vec<(f64, f64)> = t
            .steps
            .iter()
            .take_while(inside)
            .map(|s| (s.human_positions[m].x, s.human_positions[m].y))
            .collect();
        chart
            .draw_series(LineSeries::new(path, colour.stroke_width(2)))
            .map_err(e)?;
        // Dots every second; with attention, their size is the pedestrian's weight.
        let sized = !t.attention.is_empty();
        chart
            .draw_series(
                t.steps
                    .iter()
                    .take_while(inside)
                    .enumerate()
                    .step_by(per_second)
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
            .map_err(e)?;
        let goal = t.human_goals[m];
        if goal.x.abs().max(goal.y.abs()) <= ext {
            chart
                .draw_series([Cross::new((goal.x, goal.y), 6, colour.stroke_width(2))])
                .map_err(e)?;
        }
    }
    if members.len() >= 2 {
        let all_inside = |s: &&crowdnav::StepRecord| {
            members.iter().all(|&m| {
                let p = s.human_positions[m];
                p.x.abs().max(p.y.abs()) <= ext
            })
        };
        for s in t.steps.iter().step_by(hull_every).filter(all_inside) {
            let ring = hull_ring(members.iter().map(|&m| s.human_positions[m]));
            chart
                .draw_series(LineSeries::new(ring, colour.mix(0.5).stroke_width(1)))
                .map_err(e)?;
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
) -> DrawResult<()> {
    let robot = BLACK;
    let path: Vec<(f64, f64)> = std::iter::once(t.robot_start)
        .chain(t.steps.iter().map(|s| s.robot_position))
        .map(|p| (p.x, p.y))
        .collect();
    chart
        .draw_series(LineSeries::new(path, robot.stroke_width(3)))
        .map_err(e)?
        .label("robot")
        .legend(move |(x, y)| PathElement::new([(x - 10, y), (x + 10, y)], robot.stroke_width(3)));
    for s in t.steps.iter().skip(per_second - 1).step_by(per_second) {
        let p = s.robot_position;
        chart
            .draw_series([EmptyElement::at((p.x, p.y))
                + Circle::new((0, 0), 4, robot.filled())
                + Text::new(format!("{:.0}s", s.time), (6, -14), ("sans-serif", 13))])
            .map_err(e)?;
    }
    let g = t.robot_goal;
    chart
        .draw_series([TriangleMarker::new((g.x, g.y), 10, RED.filled())])
        .map_err(e)?
        .label("robot goal")
        .legend(|(x, y)| TriangleMarker::new((x, y), 6, RED.filled()));
    chart
        .configure_series_labels()
        .label_font(("sans-serif", 14))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .position(SeriesLabelPosition::UpperRight)
        .draw()
        .map_err(e)?;
    Ok(())
}


/// A quantity over time for each trial (the paper's Fig. 4, right).
fn time_series(
    area: &DrawingArea<BitMapBackend<'_>, Shift>,
    trials: &[Trial],
    title: &str,
    y_desc: &str,
    value: impl Fn(&crowdnav::StepRecord) -> f64,
) -> DrawResult<()> {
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
        .map_err(e)?;
    chart
        .configure_mesh()
        .x_desc("time (s)")
        .y_desc(y_desc)
        .light_line_style(WHITE)
        .label_style(("sans-serif", 14))
        .draw()
        .map_err(e)?;
    for (k, t) in trials.iter().enumerate() {
        let colour = [RGBColor(31, 119, 180), RGBColor(214, 39, 40)][k % 2];
        let pts: Vec<(f64, f64)> = t.steps.iter().map(|s| (s.time, value(s))).collect();
        chart
            .draw_series(LineSeries::new(pts, colour.stroke_width(3)))
            .map_err(e)?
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
        .map_err(e)?;
    Ok(())
}

/// An animation: one frame per step (4 per second of simulated time), pedestrians as discs
/// coloured by group, group hulls, goals and the robot; two panels with `--compare`.
fn draw_gif(trials: &[Trial], path: &std::path::Path) -> DrawResult<()> {
    let frames = trials.iter().map(|t| t.steps.len()).max().unwrap_or(0);
    let delay_ms = (trials[0].time_step * 1000.0) as u32;
    let width = 600 * trials.len() as u32;
    let root = BitMapBackend::gif(path, (width, 620), delay_ms)
        .map_err(e)?
        .into_drawing_area();
    for k in 0..frames {
        root.fill(&WHITE).map_err(e)?;
        let panels = root.split_evenly((1, trials.len()));
        for (area, t) in panels.iter().zip(trials) {
            groupnav_viz::draw_frame(area, t, Some(k.min(t.steps.len() - 1)))?;
        }
        root.present().map_err(e)?;
    }
    Ok(())
}
