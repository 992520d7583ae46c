//! The training-curve figure from a run's `log.csv`: for PPO and SARL mean return, success
//! rate and group intersections per trial over environment steps or episodes (training
//! episodes as a running mean, periodic greedy evaluations as points); for SocialNCE the
//! loss, success and collision rates over epochs.

use std::path::Path;

use plotters::prelude::*;

use crate::{Error, Result, draw_error, register_font};

/// A log's column names and its rows' values (NaN where a cell is empty).
fn read(path: &Path) -> Result<(Vec<String>, Vec<Vec<f64>>)> {
    let bad = |why: String| Error(format!("{}: {why}", path.display()));
    let mut reader = csv::Reader::from_path(path).map_err(|e| bad(format!("cannot read ({e})")))?;
    let header = reader
        .headers()
        .map_err(|e| bad(format!("no header ({e})")))?
        .iter()
        .map(str::to_owned)
        .collect();
    let rows = reader
        .records()
        .map(|r| {
            let r = r.map_err(|e| bad(format!("a bad row ({e})")))?;
            Ok(r.iter()
                .map(|x| x.parse::<f64>().unwrap_or(f64::NAN))
                .collect())
        })
        .collect::<Result<_>>()?;
    Ok((header, rows))
}

/// Running mean over the last `window` finite values.
fn smooth(xs: &[f64], window: usize) -> Vec<f64> {
    (0..xs.len())
        .map(|i| {
            let lo = i.saturating_sub(window - 1);
            let v: Vec<f64> = xs[lo..=i]
                .iter()
                .copied()
                .filter(|x| x.is_finite())
                .collect();
            if v.is_empty() {
                f64::NAN
            } else {
                v.iter().sum::<f64>() / v.len() as f64
            }
        })
        .collect()
}

/// Draws a PPO run's `log` into `png`.
pub fn draw(log: &Path, png: &Path, name: &str) -> Result<()> {
    draw_with(
        log,
        png,
        name,
        ("env_steps", 1e-6, "environment steps (millions)"),
        None,
        [
            ("mean return (training episodes)", Some("mean_return"), None),
            (
                "success rate",
                Some("success_rate"),
                Some("eval_success_rate"),
            ),
            (
                "group intersections per trial (greedy evaluation)",
                None,
                Some("eval_group_intersections_per_trial"),
            ),
        ],
    )
}

/// Draws a SARL run's `log` (its reinforcement episodes) into `png`.
pub fn draw_sarl(log: &Path, png: &Path, name: &str) -> Result<()> {
    draw_with(
        log,
        png,
        name,
        ("counter", 1.0, "reinforcement episodes"),
        Some("epsilon"),
        [
            ("return (training episodes)", Some("return"), None),
            ("success rate", Some("success"), Some("eval_success_rate")),
            (
                "group intersections per trial (greedy evaluation)",
                None,
                Some("eval_group_intersections_per_trial"),
            ),
        ],
    )
}

/// Draws a SocialNCE run's `log` (its epochs) into `png`.
pub fn draw_snce(log: &Path, png: &Path, name: &str) -> Result<()> {
    draw_with(
        log,
        png,
        name,
        ("counter", 1.0, "behaviour-cloning epochs"),
        Some("learning_rate"),
        [
            (
                "loss (training; validation MSE as points)",
                Some("loss"),
                Some("validation_loss"),
            ),
            (
                "success rate (greedy evaluation)",
                None,
                Some("eval_success_rate"),
            ),
            (
                "collision rate (greedy evaluation)",
                None,
                Some("eval_collision_rate"),
            ),
        ],
    )
}

/// Three panels over column `x` (scaled), each a running mean of a column and/or points of
/// another; only rows where `only` (if given) is a number.
type Panel<'a> = (&'a str, Option<&'a str>, Option<&'a str>);
fn draw_with(
    log: &Path,
    png: &Path,
    name: &str,
    (x_col, x_scale, x_desc): (&str, f64, &str),
    only: Option<&str>,
    spec: [Panel<'_>; 3],
) -> Result<()> {
    register_font();
    let (header, mut rows) = read(log)?;
    let index = |name: &str| -> Result<usize> {
        header
            .iter()
            .position(|h| h == name)
            .ok_or_else(|| Error(format!("{}: no column {name}", log.display())))
    };
    if let Some(only) = only {
        let k = index(only)?;
        rows.retain(|r| r.get(k).is_some_and(|v| v.is_finite()));
    }
    if rows.is_empty() {
        return Ok(());
    }
    let col = |name: &str| -> Result<Vec<f64>> {
        let k = index(name)?;
        Ok(rows
            .iter()
            .map(|r| r.get(k).copied().unwrap_or(f64::NAN))
            .collect())
    };
    let steps: Vec<f64> = col(x_col)?.iter().map(|s| s * x_scale).collect();
    let window = (rows.len() / 50).clamp(1, 100);
    let mut panels = Vec::new();
    for (title, line, points) in spec {
        let line = match line {
            Some(c) => smooth(&col(c)?, window),
            None => vec![],
        };
        let points = match points {
            Some(c) => col(c)?,
            None => vec![],
        };
        panels.push((title, line, points));
    }
    let root = BitMapBackend::new(png, (1500, 450)).into_drawing_area();
    root.fill(&WHITE).map_err(draw_error)?;
    let areas = root.split_evenly((1, 3));
    let x_max = steps.last().copied().unwrap_or(1.0).max(1e-3);
    for (area, (title, line, points)) in areas.iter().zip(panels) {
        draw_panel(
            area,
            &format!("{name}: {title}"),
            x_desc,
            x_max,
            &steps,
            &line,
            &points,
        )?;
    }
    root.present().map_err(draw_error)?;
    Ok(())
}

/// One panel: the running mean `line` (blue) and the `points` (red) over `steps`.
fn draw_panel(
    area: &DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>,
    caption: &str,
    x_desc: &str,
    x_max: f64,
    steps: &[f64],
    line: &[f64],
    points: &[f64],
) -> Result<()> {
    let finite = line.iter().chain(points).copied().filter(|v| v.is_finite());
    let (lo, hi) = finite.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
        (a.min(v), b.max(v))
    });
    let (lo, hi) = if lo.is_finite() {
        (lo.min(0.0), hi.max(lo + 1e-3) * 1.05)
    } else {
        (0.0, 1.0)
    };
    let mut chart = ChartBuilder::on(area)
        .caption(caption, ("sans-serif", 16))
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(50)
        .build_cartesian_2d(0.0..x_max, lo..hi)
        .map_err(draw_error)?;
    chart
        .configure_mesh()
        .x_desc(x_desc)
        .label_style(("sans-serif", 13))
        .draw()
        .map_err(draw_error)?;
    let pts = |ys: &[f64]| -> Vec<(f64, f64)> {
        steps
            .iter()
            .copied()
            .zip(ys.iter().copied())
            .filter(|(_, y)| y.is_finite())
            .collect()
    };
    if !line.is_empty() {
        chart
            .draw_series(LineSeries::new(pts(line), BLUE.stroke_width(2)))
            .map_err(draw_error)?
            .label("training")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLUE));
    }
    if !points.is_empty() {
        chart
            .draw_series(LineSeries::new(pts(points), RED.stroke_width(1)).point_size(3))
            .map_err(draw_error)?
            .label("evaluation")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], RED));
    }
    chart
        .configure_series_labels()
        .label_font(("sans-serif", 13))
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()
        .map_err(draw_error)?;

    Ok(())
}
