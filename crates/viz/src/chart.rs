//! The pieces every figure shares: the embedded font, the square world chart, group
//! colours and the outline of a group's convex hull.

use std::sync::Once;

use crowdnav::Vec2;
use plotters::prelude::*;
use plotters::style::FontStyle;

use crate::{Result, draw_error};

static FONT: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");
static REGISTER: Once = Once::new();

/// Registers the embedded font as "sans-serif" (once per process).
pub fn register_font() {
    REGISTER.call_once(|| {
        plotters::style::register_font("sans-serif", FontStyle::Normal, FONT)
            .map_err(|_| ())
            .expect("the embedded DejaVu Sans is a valid font");
    });
}

/// A square chart of the world `[−extent, extent]²` in metres, titled, with labelled axes.
pub fn world_chart<'a, 'b>(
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
        .map_err(draw_error)?;
    chart
        .configure_mesh()
        .x_desc("x (m)")
        .y_desc("y (m)")
        .label_style(("sans-serif", 14))
        .light_line_style(WHITE)
        .draw()
        .map_err(draw_error)?;
    Ok(chart)
}

/// The closed outline of the convex hull of `points`, ready for a `LineSeries`.
pub fn hull_ring(points: impl Iterator<Item = Vec2>) -> Vec<(f64, f64)> {
    let pts: Vec<Vec2> = points.collect();
    let hull = crowd_geom::ConvexHull::from_points(&pts);
    let mut ring: Vec<(f64, f64)> = hull.vertices().iter().map(|p| (p.x, p.y)).collect();
    if let Some(&first) = ring.first() {
        ring.push(first);
    }
    ring
}

/// Distinct colours for groups (Tableau 10), cycled.
pub fn group_colour(g: usize) -> RGBColor {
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

/// The chart of a world figure (world coordinates in metres), as [`world_chart`] makes it.
pub type WorldChart<'a, 'b> = ChartContext<
    'a,
    BitMapBackend<'b>,
    Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
>;

/// The robot's goal (a red triangle, labelled), then the legend of every labelled series in
/// the upper right corner, its text `font_size` pixels high.
pub fn robot_goal_and_legend<'a, 'b: 'a>(
    chart: &mut WorldChart<'a, 'b>,
    goal: Vec2,
    font_size: u32,
) -> Result<()> {
    chart
        .draw_series([TriangleMarker::new((goal.x, goal.y), 10, RED.filled())])
        .map_err(draw_error)?
        .label("robot goal")
        .legend(|(x, y)| TriangleMarker::new((x, y), 6, RED.filled()));
    chart
        .configure_series_labels()
        .label_font(("sans-serif", font_size))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .position(SeriesLabelPosition::UpperRight)
        .draw()
        .map_err(draw_error)
}

/// The walls: dark grey polylines (closed ones joined back), 3 px.
pub fn draw_walls(chart: &mut WorldChart<'_, '_>, walls: &[crowdnav::WallConfig]) -> Result<()> {
    let grey = RGBColor(70, 70, 70);
    for wall in walls {
        let mut line: Vec<(f64, f64)> = wall.points.iter().map(|p| (p[0], p[1])).collect();
        if wall.closed
            && let Some(&first) = line.first()
        {
            line.push(first);
        }
        chart
            .draw_series(LineSeries::new(line, grey.stroke_width(3)))
            .map_err(draw_error)?;
    }
    Ok(())
}

/// Largest |coordinate| of any wall point (0 without walls).
pub fn walls_extent(walls: &[crowdnav::WallConfig]) -> f64 {
    walls
        .iter()
        .flat_map(|w| &w.points)
        .map(|p| p[0].abs().max(p[1].abs()))
        .fold(0.0, f64::max)
}
