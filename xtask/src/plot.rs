//! Figures with plotters and an embedded font (no system font needed).

use std::path::Path;
use std::sync::Once;

use anyhow::{Context, Result, anyhow};
use crowdnav::{Scene, Vec2};
use plotters::prelude::*;
use plotters::style::FontStyle;

static FONT: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");
static REGISTER: Once = Once::new();

/// Registers the embedded font as "sans-serif" (once per process).
pub(crate) fn register_font() {
    REGISTER.call_once(|| {
        plotters::style::register_font("sans-serif", FontStyle::Normal, FONT)
            .map_err(|_| ())
            .expect("the embedded DejaVu Sans is a valid font");
    });
}

/// A square chart of the world `[−extent, extent]²` in metres, titled, with labelled axes.
pub(crate) fn world_chart<'a, 'b>(
    area: &'a DrawingArea<BitMapBackend<'b>, plotters::coord::Shift>,
    title: &str,
    extent: f64,
    title_size: u32,
) -> Result<
    ChartContext<
        'a,
        BitMapBackend<'b>,
        Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
    >,
> {
    let mut chart = ChartBuilder::on(area)
        .caption(title, ("sans-serif", title_size))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(50)
        .build_cartesian_2d(-extent..extent, -extent..extent)
        .map_err(|e| anyhow!("{e}"))?;
    chart
        .configure_mesh()
        .x_desc("x (m)")
        .y_desc("y (m)")
        .label_style(("sans-serif", 14))
        .light_line_style(WHITE)
        .draw()
        .map_err(|e| anyhow!("{e}"))?;
    Ok(chart)
}

/// The closed outline of the convex hull of `points`, ready for a `LineSeries`.
pub(crate) fn hull_ring(points: impl Iterator<Item = Vec2>) -> Vec<(f64, f64)> {
    let pts: Vec<Vec2> = points.collect();
    let hull = crowd_geom::ConvexHull::from_points(&pts);
    let mut ring: Vec<(f64, f64)> = hull.vertices().iter().map(|p| (p.x, p.y)).collect();
    if let Some(&first) = ring.first() {
        ring.push(first);
    }
    ring
}

/// Distinct colours for groups (Tableau 10), cycled.
pub(crate) fn group_colour(g: usize) -> RGBColor {
    const TAB10: [(u8, u8, u8); 10] = [
        (31, 119, 180),
        (255, 127, 14),
        (44, 160, 44),
        (214, 39, 40),
        (148, 103, 189),
        (140, 86, 75),
        (227, 119, 194),
        (127, 127, 127),
        (188, 189, 34),
        (23, 190, 207),
    ];
    let (r, gr, b) = TAB10[g % TAB10.len()];
    RGBColor(r, gr, b)
}

/// Draws one scene: pedestrians (filled discs at their starts, crosses at their goals,
/// coloured by group), each multi-member group's convex hull at the start, and the robot's
/// start and goal. Writes a PNG (written to a temporary file, then renamed).
pub(crate) fn draw_scene(scene: &Scene, radius: f64, title: &str, path: &Path) -> Result<()> {
    register_font();
    let name = path
        .file_name()
        .and_then(|n| n.to_str())
        .context("output path has no file name")?;
    // A temporary sibling that keeps the `.png` extension (the encoder picks the format
    // from it), renamed into place once complete.
    let tmp = path.with_file_name(format!(".{name}.tmp.png"));
    {
        let root = BitMapBackend::new(&tmp, (900, 900)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| anyhow!("{e}"))?;
        let extent = scene
            .starts
            .iter()
            .chain(&scene.goals)
            .chain([&scene.robot_start, &scene.robot_goal])
            .map(|p| p.x.abs().max(p.y.abs()))
            .fold(1.0, f64::max)
            + 1.0;
        let mut chart = world_chart(&root, title, extent, 26)?;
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
                    .map_err(|e| anyhow!("{e}"))?;
            }
            chart
                .draw_series(members.iter().map(|&m| {
                    let p = scene.starts[m];
                    Circle::new((p.x, p.y), disc, colour.mix(0.7).filled())
                }))
                .map_err(|e| anyhow!("{e}"))?
                .label(label)
                .legend(move |(x, y)| Circle::new((x, y), 6, colour.filled()));
            chart
                .draw_series(members.iter().map(|&m| {
                    let p = scene.goals[m];
                    Cross::new((p.x, p.y), 6, colour.stroke_width(2))
                }))
                .map_err(|e| anyhow!("{e}"))?;
        }
        let robot = BLACK;
        let (s, g) = (scene.robot_start, scene.robot_goal);
        chart
            .draw_series([Circle::new((s.x, s.y), disc, robot.filled())])
            .map_err(|e| anyhow!("{e}"))?
            .label("robot start")
            .legend(move |(x, y)| Circle::new((x, y), 6, robot.filled()));
        chart
            .draw_series([TriangleMarker::new((g.x, g.y), 10, RED.filled())])
            .map_err(|e| anyhow!("{e}"))?
            .label("robot goal")
            .legend(|(x, y)| TriangleMarker::new((x, y), 6, RED.filled()));
        chart
            .configure_series_labels()
            .label_font(("sans-serif", 15))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .position(SeriesLabelPosition::UpperRight)
            .draw()
            .map_err(|e| anyhow!("{e}"))?;
        root.present().map_err(|e| anyhow!("{e}"))?;
    }
    std::fs::rename(&tmp, path).with_context(|| format!("cannot write {}", path.display()))?;
    Ok(())
}
