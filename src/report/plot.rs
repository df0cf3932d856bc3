//! Plot primitives on plotters: every figure is drawn once per backend (SVG and PNG) by the
//! same generic function, so the two files always show the same thing.
//!
//! Text is laid out with the bundled DejaVu Sans (plotters' `ab_glyph` font path), so the
//! figures render on a machine without system fonts.

use agv_controllers::geometry::Pose;
use agv_controllers::planning::map::{Cell, InflatedGrid, OccupancyGrid};
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::error::Error;
use std::ops::Range;
use std::sync::Once;

/// What a drawing step returns.
pub type DrawResult = Result<(), Box<dyn Error>>;

/// A 2-D chart with `f64` axes.
pub type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

static FONT: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");

/// Registers the bundled font as `sans-serif` (once per process).
pub fn register_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // The bytes are a valid TrueType file (checked by the figure tests); a failure would
        // only lose text, which those tests would notice.
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
    });
}

/// Font of captions, axis descriptions, tick labels and legends.
pub const FONT_FAMILY: &str = "sans-serif";

/// Draws `$f(&root, args...)` into `$dir/$stem.svg` and `$dir/$stem.png` of `$size` pixels.
macro_rules! render {
    ($dir:expr, $stem:expr, $size:expr, $f:path $(, $arg:expr)* $(,)?) => {{
        $crate::report::plot::register_font();
        // Each file under a temporary name, renamed when complete (never half-written); a
        // character device written through.
        let svg = $crate::cmd::output::Partial::new(&$dir.join(format!("{}.svg", $stem)))?;
        {
            let root = plotters::prelude::SVGBackend::new(svg.path(), $size).into_drawing_area();
            root.fill(&plotters::prelude::WHITE)?;
            $f(&root $(, $arg)*)?;
            root.present()?;
        }
        svg.commit()?;
        let png = $crate::cmd::output::Partial::new(&$dir.join(format!("{}.png", $stem)))?;
        {
            let root = plotters::prelude::BitMapBackend::new(png.path(), $size).into_drawing_area();
            root.fill(&plotters::prelude::WHITE)?;
            $f(&root $(, $arg)*)?;
            root.present()?;
        }
        png.commit()?;
    }};
}
pub(crate) use render;

/// Line colours: black, red, blue, green, orange, purple (distinguishable in print).
pub const PALETTE: [RGBColor; 6] = [
    RGBColor(0, 0, 0),
    RGBColor(214, 39, 40),
    RGBColor(31, 119, 180),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
];

/// A chart in `area` with `caption`, axis ranges and labelled axes (units in the labels).
///
/// # Errors
/// The backend's.
pub fn chart<'a, DB: DrawingBackend + 'a>(
    area: &'a DrawingArea<DB, Shift>,
    caption: &str,
    x: Range<f64>,
    y: Range<f64>,
    x_desc: &str,
    y_desc: &str,
) -> Result<Chart<'a, DB>, Box<dyn Error>>
where
    DB::ErrorType: 'static,
{
    let mut c = ChartBuilder::on(area)
        .caption(caption, (FONT_FAMILY, 18))
        .margin(12)
        .x_label_area_size(42)
        .y_label_area_size(62)
        .build_cartesian_2d(x, y)?;
    c.configure_mesh()
        .x_desc(x_desc)
        .y_desc(y_desc)
        .label_style((FONT_FAMILY, 13))
        .axis_desc_style((FONT_FAMILY, 15))
        .light_line_style(RGBColor(235, 235, 235))
        .bold_line_style(RGBColor(210, 210, 210))
        .draw()?;
    Ok(c)
}

/// Draws the series legend in the upper right (or `pos`).
///
/// # Errors
/// The backend's.
pub fn legend<'a, DB: DrawingBackend + 'a>(
    c: &mut Chart<'a, DB>,
    pos: SeriesLabelPosition,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    c.configure_series_labels()
        .position(pos)
        .background_style(WHITE.mix(0.85))
        .border_style(RGBColor(120, 120, 120))
        .label_font((FONT_FAMILY, 13))
        .draw()?;
    Ok(())
}

/// Adds a solid line series with a legend entry.
///
/// # Errors
/// The backend's.
pub fn line<'a, DB: DrawingBackend + 'a>(
    c: &mut Chart<'a, DB>,
    points: impl IntoIterator<Item = (f64, f64)>,
    color: RGBColor,
    width: u32,
    label: &str,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let style = color.stroke_width(width);
    let s = c.draw_series(LineSeries::new(points, style))?;
    if !label.is_empty() {
        s.label(label)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 22, y)], style));
    }
    Ok(())
}

/// Adds a dashed line series with a legend entry.
///
/// # Errors
/// The backend's.
pub fn dashed<'a, DB: DrawingBackend + 'a>(
    c: &mut Chart<'a, DB>,
    points: impl IntoIterator<Item = (f64, f64)>,
    color: RGBColor,
    width: u32,
    label: &str,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let style = color.stroke_width(width);
    let points: Vec<(f64, f64)> = points.into_iter().collect();
    let s = c.draw_series(DashedLineSeries::new(points, 7, 5, style))?;
    if !label.is_empty() {
        s.label(label).legend(move |(x, y)| {
            EmptyElement::at((x, y))
                + PathElement::new(vec![(0, 0), (8, 0)], style)
                + PathElement::new(vec![(13, 0), (22, 0)], style)
        });
    }
    Ok(())
}

/// The padded range of `values` (a unit range around a constant).
pub fn range_of(values: impl IntoIterator<Item = f64>, pad: f64) -> Range<f64> {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values {
        if v.is_finite() {
            lo = lo.min(v);
            hi = hi.max(v);
        }
    }
    if !(lo <= hi) {
        return 0.0..1.0;
    }
    let span = hi - lo;
    if span < 1e-9 {
        return lo - 0.5..hi + 0.5;
    }
    lo - pad * span..hi + pad * span
}

/// The corner of the window `(x, y)` whose legend-sized box (40 % x 22 %) holds the fewest of
/// `points`: where a legend hides the least.
pub fn quiet_corner(
    x: &Range<f64>,
    y: &Range<f64>,
    points: impl IntoIterator<Item = [f64; 2]> + Clone,
) -> SeriesLabelPosition {
    let (w, h) = (0.4 * (x.end - x.start), 0.22 * (y.end - y.start));
    let corners = [
        (
            SeriesLabelPosition::UpperRight,
            x.end - w..x.end,
            y.end - h..y.end,
        ),
        (
            SeriesLabelPosition::UpperLeft,
            x.start..x.start + w,
            y.end - h..y.end,
        ),
        (
            SeriesLabelPosition::LowerRight,
            x.end - w..x.end,
            y.start..y.start + h,
        ),
        (
            SeriesLabelPosition::LowerLeft,
            x.start..x.start + w,
            y.start..y.start + h,
        ),
    ];
    let mut best = (usize::MAX, SeriesLabelPosition::UpperRight);
    for (pos, bx, by) in corners {
        let n = points
            .clone()
            .into_iter()
            .filter(|p| bx.contains(&p[0]) && by.contains(&p[1]))
            .count();
        if n < best.0 {
            best = (n, pos);
        }
    }
    best.1
}

/// `r` with 30 % more room at the top, where the legend goes.
pub fn headroom(r: Range<f64>) -> Range<f64> {
    let span = r.end - r.start;
    r.start..r.end + 0.3 * span
}

/// The world window of a map figure: the box around `points` grown by `margin_m`, within the
/// map, widened so that neither side is shorter than a third of the other.
pub fn map_window(
    grid: &OccupancyGrid,
    points: impl IntoIterator<Item = [f64; 2]>,
    margin_m: f64,
) -> (Range<f64>, Range<f64>) {
    let o = grid.origin();
    let [w, h] = grid.size_m();
    let (mut x0, mut x1, mut y0, mut y1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for [x, y] in points {
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    if !(x0 <= x1 && y0 <= y1) {
        return (o.x..o.x + w, o.y..o.y + h);
    }
    let (mx0, mx1, my0, my1) = (o.x, o.x + w, o.y, o.y + h);
    // A small map is shown whole.
    if w <= 40.0 && h <= 40.0 {
        return (mx0..mx1, my0..my1);
    }
    let mut xs = ((x0 - margin_m).max(mx0), (x1 + margin_m).min(mx1));
    let mut ys = ((y0 - margin_m).max(my0), (y1 + margin_m).min(my1));
    let (dx, dy) = (xs.1 - xs.0, ys.1 - ys.0);
    if dy < dx / 3.0 {
        let c = 0.5 * (ys.0 + ys.1);
        ys = ((c - dx / 6.0).max(my0), (c + dx / 6.0).min(my1));
    } else if dx < dy / 3.0 {
        let c = 0.5 * (xs.0 + xs.1);
        xs = ((c - dy / 6.0).max(mx0), (c + dy / 6.0).min(mx1));
    }
    (xs.0..xs.1, ys.0..ys.1)
}

/// Pixel size of a map figure of width `width_px` whose plotting area keeps the window's
/// aspect ratio (`extra_w` pixels beside it, e.g. for a colour bar).
pub fn map_size(window: &(Range<f64>, Range<f64>), width_px: u32, extra_w: u32) -> (u32, u32) {
    let dx = window.0.end - window.0.start;
    let dy = window.1.end - window.1.start;
    let plot_w = (width_px - extra_w - 90) as f64;
    let h = (plot_w * dy / dx + 100.0).clamp(300.0, 1400.0);
    (width_px, h as u32)
}

/// Draws the map: occupied and unknown cells dark, the inflation band light grey; cells as
/// horizontal runs (one rectangle per run), only inside the chart's window.
///
/// # Errors
/// The backend's.
pub fn draw_map<'a, DB: DrawingBackend + 'a>(
    c: &mut Chart<'a, DB>,
    grid: &InflatedGrid,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let g = grid.grid();
    let r = g.resolution_m();
    let (xr, yr) = (c.x_range(), c.y_range());
    let occupied = RGBColor(70, 70, 70).filled();
    let band = RGBColor(215, 215, 215).filled();
    let mut rects = Vec::new();
    for row in 0..g.height() {
        let yc = g.cell_center(Cell::new(0, row))[1];
        if yc + r < yr.start || yc - r > yr.end {
            continue;
        }
        let mut col = 0;
        while col < g.width() {
            let cell = Cell::new(col, row);
            let kind = if !g.is_traversable(cell) {
                2
            } else if grid.is_blocked(cell) {
                1
            } else {
                0
            };
            let start = col;
            while col < g.width() {
                let c2 = Cell::new(col, row);
                let k2 = if !g.is_traversable(c2) {
                    2
                } else if grid.is_blocked(c2) {
                    1
                } else {
                    0
                };
                if k2 != kind {
                    break;
                }
                col += 1;
            }
            if kind == 0 {
                continue;
            }
            let a = g.cell_center(Cell::new(start, row));
            let b = g.cell_center(Cell::new(col - 1, row));
            let (xa, xb) = (a[0] - 0.5 * r, b[0] + 0.5 * r);
            if xb < xr.start || xa > xr.end {
                continue;
            }
            let style = if kind == 2 { occupied } else { band };
            rects.push(Rectangle::new(
                [
                    (xa.max(xr.start), (yc - 0.5 * r).max(yr.start)),
                    (xb.min(xr.end), (yc + 0.5 * r).min(yr.end)),
                ],
                style,
            ));
        }
    }
    c.draw_series(rects)?;
    // Legend entries for the two kinds of cell.
    c.draw_series(std::iter::empty::<Rectangle<(f64, f64)>>())?
        .label("obstacle / unknown")
        .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 22, y + 5)], occupied));
    c.draw_series(std::iter::empty::<Rectangle<(f64, f64)>>())?
        .label(format!("inflation {:.2} m", grid.radius_m()))
        .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 22, y + 5)], band));
    Ok(())
}

/// Draws pose arrows with labels (A, B, C, ...).
///
/// # Errors
/// The backend's.
pub fn draw_poses<'a, DB: DrawingBackend + 'a>(
    c: &mut Chart<'a, DB>,
    poses: &[Pose],
    length_m: f64,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let red = RGBColor(220, 20, 20);
    for (k, p) in poses.iter().enumerate() {
        let (cs, sn) = (p.theta.cos(), p.theta.sin());
        let tip = (p.x + length_m * cs, p.y + length_m * sn);
        let h = 0.35 * length_m;
        let left = (tip.0 - h * cs - 0.5 * h * sn, tip.1 - h * sn + 0.5 * h * cs);
        let right = (tip.0 - h * cs + 0.5 * h * sn, tip.1 - h * sn - 0.5 * h * cs);
        c.draw_series(std::iter::once(PathElement::new(
            vec![(p.x, p.y), tip],
            red.stroke_width(3),
        )))?;
        c.draw_series(std::iter::once(Polygon::new(
            vec![tip, left, right],
            red.filled(),
        )))?;
        c.draw_series(std::iter::once(Circle::new((p.x, p.y), 4, red.filled())))?;
        let name = pose_name(k);
        c.draw_series(std::iter::once(Text::new(
            name,
            (p.x - 0.25 * length_m, p.y - 0.3 * length_m),
            (FONT_FAMILY, 18).into_font().color(&red),
        )))?;
    }
    Ok(())
}

/// `A`, `B`, ... `Z`, then `P27`, ...
pub fn pose_name(k: usize) -> String {
    if k < 26 {
        char::from(b'A' + k as u8).to_string()
    } else {
        format!("P{}", k + 1)
    }
}
