//! PNG figures: line charts (linear or log axes) and particles coloured by a
//! value with a colour bar.
//!
//! The font (DejaVu Sans) is embedded, so figures render the same on a machine
//! without system fonts. Files are written to a temporary name and renamed.

use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;
use std::sync::Once;
use thiserror::Error;

/// A figure that cannot be drawn or written.
#[derive(Debug, Error)]
#[error("cannot draw {path}: {message}")]
pub struct PlotError {
    /// The file.
    pub path: String,
    /// What went wrong.
    pub message: String,
}

/// How a series is drawn.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SeriesStyle {
    /// A line through the points, with small markers.
    Line,
    /// Markers only (measurements).
    Markers,
}

/// One labelled series of a line chart.
#[derive(Clone, Debug)]
pub struct Series {
    /// The legend entry.
    pub label: String,
    /// The points `(x, y)`.
    pub points: Vec<(f64, f64)>,
    /// How it is drawn.
    pub style: SeriesStyle,
}

/// A chart of one or more series.
#[derive(Clone, Debug)]
pub struct LineChart {
    /// The title above the chart.
    pub title: String,
    /// The x-axis label, with its unit.
    pub x_label: String,
    /// The y-axis label, with its unit.
    pub y_label: String,
    /// Logarithmic x axis.
    pub log_x: bool,
    /// Logarithmic y axis.
    pub log_y: bool,
    /// The series.
    pub series: Vec<Series>,
}

/// Particles drawn as dots coloured by a value, with a colour bar.
#[derive(Clone, Debug)]
pub struct ColourPlot {
    /// The title above the plot.
    pub title: String,
    /// The x-axis label, with its unit.
    pub x_label: String,
    /// The y-axis label, with its unit.
    pub y_label: String,
    /// The colour-bar label, with its unit.
    pub colour_label: String,
    /// The points `(x, y, value)`.
    pub points: Vec<(f64, f64, f64)>,
    /// The x range shown.
    pub x_range: (f64, f64),
    /// The y range shown.
    pub y_range: (f64, f64),
    /// The colour range; `None` takes the values' range.
    pub value_range: Option<(f64, f64)>,
    /// Points drawn in grey beneath (walls).
    pub background: Vec<(f64, f64)>,
}

const SIZE: (u32, u32) = (1000, 750);
const FONT: &str = "sans-serif";

/// The layout of a line chart, shared by its drawing and its legend's placement.
const LINE_MARGIN: u32 = 20;
const LINE_CAPTION_FONT: u32 = 28;
const LINE_X_LABEL_AREA: u32 = 60;
const LINE_Y_LABEL_AREA: u32 = 90;
const LINE_LEGEND_FONT: u32 = 18;

fn register_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // The embedded font is valid; a failure here is a packaging bug.
        plotters::style::register_font(FONT, FontStyle::Normal, dejavu::sans::regular())
            .unwrap_or_else(|_| panic!("the embedded DejaVu Sans font does not load"));
    });
}

/// Draws into a temporary PNG next to `path`, then renames it into place.
fn render(
    path: &Path,
    size: (u32, u32),
    draw: impl FnOnce(&DrawingArea<BitMapBackend, Shift>) -> Result<(), String>,
) -> Result<(), PlotError> {
    register_font();
    let error = |message: String| PlotError { path: path.display().to_string(), message };
    let name = path.file_name().ok_or_else(|| error("no file name".into()))?.to_string_lossy().to_string();
    let temporary = path.with_file_name(format!(".{name}.tmp-{}.png", std::process::id()));
    let result = (|| {
        let root = BitMapBackend::new(&temporary, size).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        draw(&root)?;
        root.present().map_err(|e| e.to_string())?;
        drop(root);
        std::fs::File::open(&temporary).and_then(|f| f.sync_all()).map_err(|e| e.to_string())?;
        std::fs::rename(&temporary, path).map_err(|e| e.to_string())?;
        crate::io::atomic::sync_directory(path.parent().unwrap_or(Path::new("."))).map_err(|e| e.to_string())
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&temporary);
    }
    result.map_err(error)
}

/// A range that contains every value, padded; on a log axis, positive values only.
fn axis_range(values: impl Iterator<Item = f64>, log: bool) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite() && (!log || *v > 0.0))
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
    if !lo.is_finite() {
        return if log { (0.1, 10.0) } else { (0.0, 1.0) };
    }
    if log {
        let (a, b) = (lo.log10().floor(), hi.log10().ceil());
        let b = if b <= a { a + 1.0 } else { b };
        (10f64.powf(a), 10f64.powf(b))
    } else {
        let pad = if hi > lo { 0.05 * (hi - lo) } else { 0.5 * lo.abs().max(1.0) };
        (lo - pad, hi + pad)
    }
}

/// A tick label for `v` on an axis spanning `span` (log axes: decades).
fn tick_label(v: f64, log: bool, span: f64) -> String {
    if log {
        let e = v.log10();
        if (e - e.round()).abs() < 1e-6 {
            let e = e.round() as i32;
            return if (-3..=3).contains(&e) { format!("{}", 10f64.powi(e)) } else { format!("1e{e}") };
        }
        return format!("{:.2e}", v).replace(".00e", "e").replace("e0", "");
    }
    if v == 0.0 {
        return "0".into();
    }
    let magnitude = v.abs().max(span.abs());
    if !(1e-3..1e5).contains(&magnitude) {
        let digits = ((magnitude / span.abs().max(f64::MIN_POSITIVE)).log10().ceil().max(0.0) as usize + 1).min(15);
        return format!("{v:.digits$e}");
    }
    let decimals = (2.0 - span.abs().max(f64::MIN_POSITIVE).log10().floor()).clamp(0.0, 15.0) as usize;
    format!("{v:.decimals$}")
}

/// The colour of series `k`.
fn series_colour(k: usize) -> RGBColor {
    const PALETTE: [RGBColor; 8] = [
        RGBColor(31, 119, 180),
        RGBColor(214, 39, 40),
        RGBColor(44, 160, 44),
        RGBColor(148, 103, 189),
        RGBColor(255, 127, 14),
        RGBColor(140, 86, 75),
        RGBColor(227, 119, 194),
        RGBColor(23, 190, 207),
    ];
    PALETTE[k % PALETTE.len()]
}

/// The viridis colour map at `t ∈ [0, 1]`.
pub fn viridis(t: f64) -> RGBColor {
    const ANCHORS: [(u8, u8, u8); 9] = [
        (68, 1, 84),
        (71, 44, 122),
        (59, 81, 139),
        (44, 113, 142),
        (33, 144, 141),
        (39, 173, 129),
        (92, 200, 99),
        (170, 220, 50),
        (253, 231, 37),
    ];
    let t = if t.is_finite() { t.clamp(0.0, 1.0) } else { 0.0 };
    let x = t * (ANCHORS.len() - 1) as f64;
    let k = (x.floor() as usize).min(ANCHORS.len() - 2);
    let f = x - k as f64;
    let mix = |a: u8, b: u8| (a as f64 + f * (b as f64 - a as f64)).round() as u8;
    let (a, b) = (ANCHORS[k], ANCHORS[k + 1]);
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

macro_rules! draw_line_chart {
    ($root:expr, $chart:expr, $x:expr, $y:expr, $x_span:expr, $y_span:expr, $corner:expr) => {{
        let c = $chart;
        let mut ctx = ChartBuilder::on($root)
            .caption(&c.title, (FONT, LINE_CAPTION_FONT))
            .margin(LINE_MARGIN)
            .x_label_area_size(LINE_X_LABEL_AREA)
            .y_label_area_size(LINE_Y_LABEL_AREA)
            .build_cartesian_2d($x, $y)
            .map_err(|e| e.to_string())?;
        let (x_span, y_span) = ($x_span, $y_span);
        ctx.configure_mesh()
            .x_desc(c.x_label.as_str())
            .y_desc(c.y_label.as_str())
            .x_label_formatter(&|v| tick_label(*v, c.log_x, x_span))
            .y_label_formatter(&|v| tick_label(*v, c.log_y, y_span))
            .label_style((FONT, 18))
            .axis_desc_style((FONT, 22))
            .draw()
            .map_err(|e| e.to_string())?;
        for (k, s) in c.series.iter().enumerate() {
            let colour = series_colour(k);
            let points: Vec<(f64, f64)> = s
                .points
                .iter()
                .copied()
                .filter(|&(x, y)| x.is_finite() && y.is_finite() && (!c.log_x || x > 0.0) && (!c.log_y || y > 0.0))
                .collect();
            let annotated = match s.style {
                SeriesStyle::Line => {
                    ctx.draw_series(PointSeries::of_element(points.clone(), 3, colour.filled(), &|p, size, st| {
                        EmptyElement::at(p) + Circle::new((0, 0), size, st)
                    }))
                    .map_err(|e| e.to_string())?;
                    ctx.draw_series(LineSeries::new(points, colour.stroke_width(2))).map_err(|e| e.to_string())?
                }
                SeriesStyle::Markers => ctx
                    .draw_series(PointSeries::of_element(points, 6, colour.stroke_width(2), &|p, size, st| {
                        EmptyElement::at(p) + Cross::new((0, 0), size, st)
                    }))
                    .map_err(|e| e.to_string())?,
            };
            annotated
                .label(s.label.as_str())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], colour.stroke_width(3)));
        }
        ctx.configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font((FONT, LINE_LEGEND_FONT))
            .position($corner)
            .draw()
            .map_err(|e| e.to_string())?;
        Ok(())
    }};
}

/// Refuses ranges whose extent is not a finite number (values near the
/// largest floating-point numbers): they cannot be drawn.
fn check_range(path: &Path, what: &str, (lo, hi): (f64, f64)) -> Result<(), PlotError> {
    if (hi - lo).is_finite() && lo.is_finite() && hi.is_finite() {
        Ok(())
    } else {
        Err(PlotError {
            path: path.display().to_string(),
            message: format!("the {what} range [{lo:e}, {hi:e}] cannot be drawn"),
        })
    }
}

/// Where the legend of `chart`, drawn over `ranges` in an area of `pixels`,
/// goes, and the y range to draw it over: the first of upper right, upper
/// left, lower right and lower left where the legend's box (estimated from
/// its labels' length) covers none of the series' points, lines sampled
/// between their points; where every corner covers some, the top of the y
/// range is raised until the box fits above the data in the upper corner
/// whose column holds the lower data (the upper right on a tie).
fn legend_place(
    chart: &LineChart,
    ranges: ((f64, f64), (f64, f64)),
    pixels: (u32, u32),
) -> (SeriesLabelPosition, (f64, f64)) {
    // The plot inside the margins, label areas and caption (its text and
    // gap, about 1.4 times its font) of `draw_line_chart!`.
    let (margin, font) = (LINE_MARGIN as f64, LINE_LEGEND_FONT as f64);
    let plot = (
        (pixels.0 as f64 - 2.0 * margin - LINE_Y_LABEL_AREA as f64).max(1.0),
        (pixels.1 as f64 - 2.0 * margin - LINE_X_LABEL_AREA as f64 - 1.43 * LINE_CAPTION_FONT as f64).max(1.0),
    );
    // The legend's box: a sample line and gaps (2.5 fonts) before labels of
    // about 0.44 of a font a character, rows 1.33 fonts high.
    let longest = chart.series.iter().map(|s| s.label.chars().count()).max().unwrap_or(0) as f64;
    let rows = chart.series.len() as f64;
    let size = ((2.5 + 0.44 * longest) * font / plot.0, (10.0 + 1.33 * font * rows) / plot.1);
    let fraction = |v: f64, (lo, hi): (f64, f64), log: bool| {
        if log { (v.log10() - lo.log10()) / (hi.log10() - lo.log10()) } else { (v - lo) / (hi - lo) }
    };
    let mut points = Vec::new();
    for s in &chart.series {
        let at: Vec<(f64, f64)> = s
            .points
            .iter()
            .map(|&(x, y)| (fraction(x, ranges.0, chart.log_x), fraction(y, ranges.1, chart.log_y)))
            .filter(|(x, y)| x.is_finite() && y.is_finite())
            .collect();
        points.extend(&at);
        if s.style == SeriesStyle::Line {
            for pair in at.windows(2) {
                let ((a, b), (c, d)) = (pair[0], pair[1]);
                points.extend((1..8).map(|k| k as f64 / 8.0).map(|f| (a + f * (c - a), b + f * (d - b))));
            }
        }
    }
    let corners = [
        (SeriesLabelPosition::UpperRight, (1.0 - size.0, 1.0 - size.1)),
        (SeriesLabelPosition::UpperLeft, (0.0, 1.0 - size.1)),
        (SeriesLabelPosition::LowerRight, (1.0 - size.0, 0.0)),
        (SeriesLabelPosition::LowerLeft, (0.0, 0.0)),
    ];
    let covers = |(x0, y0): (f64, f64)| {
        points.iter().any(|&(x, y)| (x0..=x0 + size.0).contains(&x) && (y0..=y0 + size.1).contains(&y))
    };
    if let Some((corner, _)) = corners.into_iter().find(|&(_, origin)| !covers(origin)) {
        return (corner, ranges.1);
    }
    // Raise the top over the upper corner whose column holds the lower data,
    // until its highest point lies below the legend's box and a gap.
    let highest =
        |x0: f64| points.iter().filter(|&&(x, _)| (x0..=x0 + size.0).contains(&x)).map(|&(_, y)| y).fold(0.0, f64::max);
    let (right, left) = (highest(1.0 - size.0), highest(0.0));
    let (corner, highest) =
        if right <= left { (SeriesLabelPosition::UpperRight, right) } else { (SeriesLabelPosition::UpperLeft, left) };
    let stretch = highest.max(1.0 - size.1) / (1.0 - size.1 - 0.02).max(0.25);
    let (lo, hi) = ranges.1;
    let top = if chart.log_y {
        10f64.powf(lo.log10() + (hi.log10() - lo.log10()) * stretch)
    } else {
        lo + (hi - lo) * stretch
    };
    (corner, (lo, top))
}

/// Draws a line chart to the PNG `path`. Points that are not finite (or not
/// positive on a log axis) are left out.
pub fn line_chart(path: &Path, chart: &LineChart) -> Result<(), PlotError> {
    line_charts(path, std::slice::from_ref(chart), 1)
}

/// Draws charts side by side, `columns` to a row, into one PNG `path`.
pub fn line_charts(path: &Path, charts: &[LineChart], columns: usize) -> Result<(), PlotError> {
    let columns = columns.clamp(1, charts.len().max(1));
    let rows = charts.len().div_ceil(columns).max(1);
    let mut ranges = Vec::with_capacity(charts.len());
    for chart in charts {
        let xs = chart.series.iter().flat_map(|s| s.points.iter().map(|p| p.0));
        let ys = chart.series.iter().flat_map(|s| s.points.iter().map(|p| p.1));
        let (x, y) = (axis_range(xs, chart.log_x), axis_range(ys, chart.log_y));
        check_range(path, "x", x)?;
        check_range(path, "y", y)?;
        ranges.push((x, y));
    }
    let size = if charts.len() == 1 { SIZE } else { (700 * columns as u32, 500 * rows as u32) };
    render(path, size, |root| {
        for ((area, chart), &((x0, x1), (y0, y1))) in root.split_evenly((rows, columns)).iter().zip(charts).zip(&ranges)
        {
            let (corner, (y0, y1)) = legend_place(chart, ((x0, x1), (y0, y1)), area.dim_in_pixel());
            let (xs, ys) = (x1 - x0, y1 - y0);
            let draw = || -> Result<(), String> {
                match (chart.log_x, chart.log_y) {
                    (true, true) => {
                        draw_line_chart!(area, chart, (x0..x1).log_scale(), (y0..y1).log_scale(), xs, ys, corner)
                    }
                    (true, false) => draw_line_chart!(area, chart, (x0..x1).log_scale(), y0..y1, xs, ys, corner),
                    (false, true) => draw_line_chart!(area, chart, x0..x1, (y0..y1).log_scale(), xs, ys, corner),
                    (false, false) => draw_line_chart!(area, chart, x0..x1, y0..y1, xs, ys, corner),
                }
            };
            draw()?;
        }
        Ok(())
    })
}

/// Draws particles coloured by value, with a colour bar, to the PNG `path`.
/// Non-finite positions or values are refused with the first of them.
pub fn colour_plot(path: &Path, plot: &ColourPlot) -> Result<(), PlotError> {
    let error = |message: String| PlotError { path: path.display().to_string(), message };
    if let Some((k, p)) =
        plot.points.iter().enumerate().find(|(_, p)| !(p.0.is_finite() && p.1.is_finite() && p.2.is_finite()))
    {
        return Err(error(format!("point {k} is not finite: ({}, {}) with value {}", p.0, p.1, p.2)));
    }
    check_range(path, "x", plot.x_range)?;
    check_range(path, "y", plot.y_range)?;
    if let Some(range) = plot.value_range {
        check_range(path, "colour", range)?;
    }
    let (v0, v1) = plot.value_range.unwrap_or_else(|| {
        plot.points
            .iter()
            .map(|p| p.2)
            .filter(|v| v.is_finite())
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)))
    });
    // A range narrower than round-off would paint rounding noise as structure:
    // widen it to at least 1e-9 of the values' magnitude.
    let min_width = 1e-9 * v0.abs().max(v1.abs()).max(f64::MIN_POSITIVE);
    let (v0, v1) = if !v0.is_finite() {
        (0.0, 1.0)
    } else if v1 - v0 >= min_width {
        (v0, v1)
    } else {
        let mid = 0.5 * (v0 + v1);
        (mid - 0.5 * min_width, mid + 0.5 * min_width)
    };
    check_range(path, "colour", (v0, v1))?;
    let v_span = v1 - v0;
    let (x_span, y_span) = (plot.x_range.1 - plot.x_range.0, plot.y_range.1 - plot.y_range.0);
    // Keep the plot's aspect ratio close to the data's.
    let aspect = ((plot.y_range.1 - plot.y_range.0) / (plot.x_range.1 - plot.x_range.0)).clamp(0.25, 2.0);
    let width = 1060u32;
    let height = ((width as f64 - 260.0) * aspect + 140.0).round().clamp(400.0, 1600.0) as u32;
    let n = (plot.points.len() + plot.background.len()).max(1) as f64;
    let radius = ((width as f64 - 200.0) / n.sqrt() / 2.0).clamp(1.0, 8.0).round() as i32;
    // The colour bar's label area grows with its longest tick label.
    let label_chars = [v0, v1].iter().map(|&v| tick_label(v, false, v_span).len()).max().unwrap_or(1);
    let bar_labels = 9 * label_chars as u32 + 55;
    let bar_width = 10 + 35 + bar_labels + 5;
    render(path, (width, height), |root| {
        let (main, bar) = root.split_horizontally(width - bar_width);
        let mut ctx = ChartBuilder::on(&main)
            .caption(&plot.title, (FONT, 26))
            .margin(20)
            .x_label_area_size(55)
            .y_label_area_size(75)
            .build_cartesian_2d(plot.x_range.0..plot.x_range.1, plot.y_range.0..plot.y_range.1)
            .map_err(|e| e.to_string())?;
        ctx.configure_mesh()
            .disable_mesh()
            .x_desc(plot.x_label.as_str())
            .y_desc(plot.y_label.as_str())
            .x_label_formatter(&|v| tick_label(*v, false, x_span))
            .y_label_formatter(&|v| tick_label(*v, false, y_span))
            .label_style((FONT, 18))
            .axis_desc_style((FONT, 22))
            .draw()
            .map_err(|e| e.to_string())?;
        let grey = RGBColor(170, 170, 170);
        // Only what lies in the view: a particle outside it would be drawn over the axes.
        let (xr, yr) = (plot.x_range, plot.y_range);
        let seen = |x: f64, y: f64| x >= xr.0 && x <= xr.1 && y >= yr.0 && y <= yr.1;
        ctx.draw_series(
            plot.background.iter().filter(|p| seen(p.0, p.1)).map(|&(x, y)| Circle::new((x, y), radius, grey.filled())),
        )
        .map_err(|e| e.to_string())?;
        ctx.draw_series(
            plot.points
                .iter()
                .filter(|p| seen(p.0, p.1))
                .map(|&(x, y, v)| Circle::new((x, y), radius, viridis((v - v0) / (v1 - v0)).filled())),
        )
        .map_err(|e| e.to_string())?;
        let mut bar_ctx = ChartBuilder::on(&bar)
            .margin_top(60)
            .margin_bottom(75)
            .margin_left(10)
            .margin_right(5)
            .right_y_label_area_size(bar_labels)
            .build_cartesian_2d(0.0..1.0, v0..v1)
            .map_err(|e| e.to_string())?;
        bar_ctx
            .configure_mesh()
            .disable_mesh()
            .disable_x_axis()
            .y_desc(plot.colour_label.as_str())
            .y_label_formatter(&|v| tick_label(*v, false, v_span))
            // The labels sit beside the bar: a tick mark between them read as a stray dot.
            .set_tick_mark_size(plotters::chart::LabelAreaPosition::Right, 0)
            .label_style((FONT, 16))
            .axis_desc_style((FONT, 20))
            .draw()
            .map_err(|e| e.to_string())?;
        let steps = 200;
        bar_ctx
            .draw_series((0..steps).map(|k| {
                let a = v0 + (v1 - v0) * k as f64 / steps as f64;
                let b = v0 + (v1 - v0) * (k + 1) as f64 / steps as f64;
                Rectangle::new([(0.0, a), (1.0, b)], viridis((k as f64 + 0.5) / steps as f64).filled())
            }))
            .map_err(|e| e.to_string())?;
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_legend_goes_to_a_free_corner_or_above_the_data() {
        let chart = |points: Vec<(f64, f64)>| LineChart {
            title: "legend".into(),
            x_label: "x".into(),
            y_label: "y".into(),
            log_x: false,
            log_y: false,
            series: vec![Series { label: "a series".into(), points, style: SeriesStyle::Line }],
        };
        let ranges = ((0.0, 1.0), (0.0, 1.0));
        let corner = |points| {
            let (corner, y_range) = legend_place(&chart(points), ranges, SIZE);
            assert_eq!(y_range, ranges.1, "a free corner keeps the range");
            corner
        };
        assert!(matches!(corner(vec![(0.0, 1.0), (1.0, 0.0)]), SeriesLabelPosition::UpperRight));
        assert!(matches!(corner(vec![(0.0, 0.0), (1.0, 1.0)]), SeriesLabelPosition::UpperLeft));
        assert!(matches!(corner(vec![(0.0, 0.97), (1.0, 0.97)]), SeriesLabelPosition::LowerRight));
        // A line drawn through the lower right between two points far apart:
        // its samples, not its points, cover that corner.
        let hook = vec![(0.0, 0.97), (0.9, 0.97), (0.5, 0.03), (1.02, 0.03)];
        assert!(matches!(corner(hook), SeriesLabelPosition::LowerLeft));
        // Data in every corner: the top is raised until the upper right is
        // free, so placing the legend again over the raised range keeps it.
        for log_y in [false, true] {
            let mut full = chart((0..=20).map(|k| (k as f64 / 20.0, if k % 2 == 0 { 1.0 } else { 0.1 })).collect());
            full.log_y = log_y;
            let ranges = ((0.0, 1.0), (0.1, 1.0));
            let (first, raised) = legend_place(&full, ranges, SIZE);
            assert!(matches!(first, SeriesLabelPosition::UpperRight));
            assert!(raised.0 == 0.1 && raised.1 > 1.0, "{raised:?}");
            let (again, kept) = legend_place(&full, (ranges.0, raised), SIZE);
            assert!(matches!(again, SeriesLabelPosition::UpperRight));
            assert_eq!(kept, raised);
        }
        // The top is raised over the lower of the two upper columns, and less
        // than over the higher one.
        let zigzag = |right_top: f64| {
            chart(
                (0..=20)
                    .map(|k| {
                        (
                            k as f64 / 20.0,
                            if k % 2 == 1 {
                                0.0
                            } else if k > 10 {
                                right_top
                            } else {
                                1.0
                            },
                        )
                    })
                    .collect(),
            )
        };
        let (both, full_raise) = legend_place(&zigzag(1.0), ranges, SIZE);
        let (right, right_raise) = legend_place(&zigzag(0.97), ranges, SIZE);
        assert!(matches!(both, SeriesLabelPosition::UpperRight) && matches!(right, SeriesLabelPosition::UpperRight));
        assert!(1.0 < right_raise.1 && right_raise.1 < full_raise.1, "{right_raise:?} {full_raise:?}");
        let mirrored = chart(zigzag(0.97).series[0].points.iter().map(|&(x, y)| (1.0 - x, y)).collect());
        let (left, left_raise) = legend_place(&mirrored, ranges, SIZE);
        assert!(matches!(left, SeriesLabelPosition::UpperLeft));
        assert_eq!(left_raise, right_raise);
    }

    #[test]
    fn figures_are_written_as_png() {
        let dir = tempfile::tempdir().unwrap();
        let chart = LineChart {
            title: "test".into(),
            x_label: "x [m]".into(),
            y_label: "y [m]".into(),
            log_x: true,
            log_y: true,
            series: vec![
                Series {
                    label: "a".into(),
                    points: vec![(1.0, 1.0), (10.0, 0.1), (100.0, 0.0)],
                    style: SeriesStyle::Line,
                },
                Series { label: "b".into(), points: vec![(2.0, 0.5)], style: SeriesStyle::Markers },
            ],
        };
        let path = dir.path().join("chart.png");
        line_chart(&path, &chart).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        assert_eq!(&bytes[1..4], b"PNG");
        let plot = ColourPlot {
            title: "t".into(),
            x_label: "x".into(),
            y_label: "y".into(),
            colour_label: "v".into(),
            points: vec![(0.1, 0.1, 1.0), (0.5, 0.5, 2.0)],
            x_range: (0.0, 1.0),
            y_range: (0.0, 1.0),
            value_range: None,
            background: vec![(0.9, 0.9)],
        };
        colour_plot(&dir.path().join("map.png"), &plot).unwrap();
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 2, "no temporaries left");
        // The background (walls) is drawn: without it the image differs.
        let bare = ColourPlot { background: Vec::new(), ..plot };
        colour_plot(&dir.path().join("bare.png"), &bare).unwrap();
        let read = |name: &str| std::fs::read(dir.path().join(name)).unwrap();
        assert_ne!(read("map.png"), read("bare.png"), "the background points are not drawn");
        assert!(line_chart(&dir.path().join("missing/x.png"), &chart).is_err());
    }

    #[test]
    fn viridis_runs_from_purple_to_yellow() {
        assert_eq!(viridis(0.0), RGBColor(68, 1, 84));
        assert_eq!(viridis(1.0), RGBColor(253, 231, 37));
        assert_eq!(viridis(f64::NAN), viridis(0.0));
        assert_eq!(axis_range([1.5, 30.0].into_iter(), true), (1.0, 100.0));
    }
}
