//! Line and scatter charts with legends, confidence bands, reference lines
//! and optional log axes.

use plotters::chart::{ChartBuilder, ChartContext};
use plotters::coord::ranged1d::{AsRangedCoord, ValueFormatter};
use plotters::coord::{cartesian::Cartesian2d, Shift};
use plotters::element::Polygon;
use plotters::prelude::{DrawingArea, DrawingBackend, IntoLogRange, LineSeries, Ranged};
use plotters::series::DashedLineSeries;
use plotters::style::{Color, RGBColor, ShapeStyle, TRANSPARENT};

use crate::common::{
    best_corner, clip_polygon, clip_polyline, densify, draw_legend_box, draw_marker, draw_point_label, finite_range,
    fixed_or, fmt_log_tick, fmt_tick, legend_box_size, legend_rows, padded, split_title, tick_decimals, tick_samples,
    visible, AxisMap, DResult, LegendEntry, LegendPosition, LineKind, Marker, LINE_WIDTH,
};
use crate::fonts::{
    annotation_style, axis_label_style, panel_title_style, tick_style, title_style, AXIS_LABEL_PX, TICK_PX,
};
use crate::output::{impl_save, DrawError, Figure, DEFAULT_SIZE};
use crate::palette::{categorical, BLACK, NEUTRAL};

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SeriesStyle {
    /// A line with a marker at every point (the default).
    #[default]
    LineMarkers,
    /// A line only.
    Line,
    /// Markers only (scatter).
    Points,
}

/// One named data series of a [`LineChart`].
#[derive(Debug, Clone)]
pub struct Series {
    name: String,
    points: Vec<(f64, f64)>,
    style: SeriesStyle,
    color: Option<RGBColor>,
    marker: Option<Marker>,
    width: u32,
    band: Option<(Vec<f64>, Vec<f64>)>,
    labels: Vec<String>,
}

impl Series {
    /// A line-plus-markers series. Non-finite points break the line.
    pub fn new(name: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Series {
            name: name.into(),
            points,
            style: SeriesStyle::LineMarkers,
            color: None,
            marker: None,
            width: LINE_WIDTH,
            band: None,
            labels: Vec::new(),
        }
    }

    /// A line-only series.
    pub fn line(name: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Series::new(name, points).style(SeriesStyle::Line)
    }

    /// A markers-only (scatter) series.
    pub fn points(name: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Series::new(name, points).style(SeriesStyle::Points)
    }

    /// Set the drawing style.
    pub fn style(mut self, style: SeriesStyle) -> Self {
        self.style = style;
        self
    }

    /// Fix the colour (default: the next Okabe–Ito colour).
    pub fn color(mut self, color: RGBColor) -> Self {
        self.color = Some(color);
        self
    }

    /// Fix the marker shape (default: one per series index).
    pub fn marker(mut self, marker: Marker) -> Self {
        self.marker = Some(marker);
        self
    }

    /// Line width in pixels (default 3).
    pub fn width(mut self, width: u32) -> Self {
        self.width = width.max(1);
        self
    }

    /// A shaded band (e.g. a 95 % interval) from `lower[i]` to `upper[i]` at
    /// each point's x. Both must have one value per point; non-finite
    /// values break the band.
    pub fn band(mut self, lower: Vec<f64>, upper: Vec<f64>) -> Self {
        self.band = Some((lower, upper));
        self
    }

    /// A text label for each point, drawn next to it (e.g. the estimator
    /// name on a cost-vs-benefit scatter). Empty strings draw nothing; the
    /// vector may be shorter than the points.
    pub fn point_labels<S: Into<String>>(mut self, labels: impl IntoIterator<Item = S>) -> Self {
        self.labels = labels.into_iter().map(Into::into).collect();
        self
    }

    /// The series name.
    pub fn name(&self) -> &str {
        &self.name
    }
}

/// Orientation of a [`RefLine`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Orientation {
    /// y = value.
    Horizontal,
    /// x = value.
    Vertical,
}

/// A dashed reference line across the whole plot (e.g. a threshold or the
/// nominal value).
#[derive(Debug, Clone)]
pub struct RefLine {
    orientation: Orientation,
    value: f64,
    label: Option<String>,
    color: RGBColor,
}

impl RefLine {
    /// Horizontal line at y = `y`.
    pub fn horizontal(y: f64) -> Self {
        RefLine { orientation: Orientation::Horizontal, value: y, label: None, color: NEUTRAL }
    }
    /// Vertical line at x = `x`.
    pub fn vertical(x: f64) -> Self {
        RefLine { orientation: Orientation::Vertical, value: x, label: None, color: NEUTRAL }
    }
    /// Name shown in the legend.
    pub fn label(mut self, label: impl Into<String>) -> Self {
        self.label = Some(label.into());
        self
    }
    /// Line colour (default dark grey).
    pub fn color(mut self, color: RGBColor) -> Self {
        self.color = color;
        self
    }
}

/// A chart of named (x, y) series: lines, lines with markers or scatter
/// points, with optional bands, per-point labels, reference lines and
/// log-scaled axes. Also used as a panel of a [`crate::PanelGrid`].
///
/// ```no_run
/// use driftlock_plots::{LineChart, Series, RefLine};
/// LineChart::new("Lock rate vs drift")
///     .x_label("INS drift σ (in)")
///     .y_label("lock rate")
///     .y_range(0.0, 1.0)
///     .series(Series::new("NM", vec![(1.0, 0.9), (2.0, 0.7)])
///         .band(vec![0.85, 0.6], vec![0.95, 0.8]))
///     .ref_line(RefLine::horizontal(0.5).label("chance"))
///     .save_png_and_svg("results/lock_rate")?;
/// # Ok::<(), driftlock_plots::PlotError>(())
/// ```
#[derive(Debug, Clone)]
pub struct LineChart {
    title: String,
    x_label: String,
    y_label: String,
    series: Vec<Series>,
    ref_lines: Vec<RefLine>,
    x_range: Option<(f64, f64)>,
    y_range: Option<(f64, f64)>,
    log_x: bool,
    log_y: bool,
    legend: LegendPosition,
    size: (u32, u32),
    x_ticks: usize,
    y_ticks: usize,
}

/// A scatter chart is a [`LineChart`] whose series use
/// [`SeriesStyle::Points`] (see [`Series::points`]), optionally with
/// [`Series::point_labels`] and [`LineChart::log_x`].
pub type ScatterChart = LineChart;

/// Resolved per-series drawing attributes.
struct Resolved {
    color: RGBColor,
    marker: Marker,
}

impl LineChart {
    /// An empty chart with a title (may be empty).
    pub fn new(title: impl Into<String>) -> Self {
        LineChart {
            title: title.into(),
            x_label: String::new(),
            y_label: String::new(),
            series: Vec::new(),
            ref_lines: Vec::new(),
            x_range: None,
            y_range: None,
            log_x: false,
            log_y: false,
            legend: LegendPosition::Best,
            size: DEFAULT_SIZE,
            x_ticks: 10,
            y_ticks: 8,
        }
    }

    /// X axis description.
    pub fn x_label(mut self, label: impl Into<String>) -> Self {
        self.x_label = label.into();
        self
    }

    /// Y axis description.
    pub fn y_label(mut self, label: impl Into<String>) -> Self {
        self.y_label = label.into();
        self
    }

    /// Add a series.
    pub fn series(mut self, series: Series) -> Self {
        self.series.push(series);
        self
    }

    /// Add a reference line.
    pub fn ref_line(mut self, line: RefLine) -> Self {
        self.ref_lines.push(line);
        self
    }

    /// Fix the x range (default: data range plus a small margin).
    pub fn x_range(mut self, lo: f64, hi: f64) -> Self {
        self.x_range = Some((lo, hi));
        self
    }

    /// Fix the y range, e.g. `0.0, 1.0` for rates (default: data range
    /// plus a small margin). Data outside it is clipped.
    pub fn y_range(mut self, lo: f64, hi: f64) -> Self {
        self.y_range = Some((lo, hi));
        self
    }

    /// Log-scaled x axis (non-positive x values are skipped).
    pub fn log_x(mut self, on: bool) -> Self {
        self.log_x = on;
        self
    }

    /// Log-scaled y axis (non-positive y values are skipped).
    pub fn log_y(mut self, on: bool) -> Self {
        self.log_y = on;
        self
    }

    /// Legend placement (default [`LegendPosition::Best`]). The legend lists
    /// every series and every labelled reference line.
    pub fn legend(mut self, position: LegendPosition) -> Self {
        self.legend = position;
        self
    }

    /// Output size in pixels (default 1200 × 800).
    pub fn size(mut self, width: u32, height: u32) -> Self {
        self.size = (width, height);
        self
    }

    /// Approximate number of labelled ticks on the x and y axes
    /// (default 10 and 8).
    pub fn ticks(mut self, x: usize, y: usize) -> Self {
        self.x_ticks = x.max(2);
        self.y_ticks = y.max(2);
        self
    }

    /// The title.
    pub fn title(&self) -> &str {
        &self.title
    }

    /// The series, in drawing order.
    pub fn series_list(&self) -> &[Series] {
        &self.series
    }

    pub(crate) fn set_legend(&mut self, position: LegendPosition) {
        self.legend = position;
    }

    pub(crate) fn set_y_range(&mut self, range: (f64, f64)) {
        self.y_range = Some(range);
    }

    pub(crate) fn set_series_colors(&mut self, f: impl Fn(usize, &Series) -> (RGBColor, Marker)) {
        for i in 0..self.series.len() {
            let (c, m) = f(i, &self.series[i]);
            let s = &mut self.series[i];
            s.color.get_or_insert(c);
            s.marker.get_or_insert(m);
        }
    }

    fn resolved(&self, i: usize) -> Resolved {
        let s = &self.series[i];
        Resolved {
            color: s.color.unwrap_or_else(|| categorical(i)),
            marker: s.marker.unwrap_or_else(|| Marker::nth(i)),
        }
    }

    fn validate(&self) -> DResult {
        for s in &self.series {
            if let Some((lo, hi)) = &s.band {
                if lo.len() != s.points.len() || hi.len() != s.points.len() {
                    return Err(DrawError::InvalidData(format!(
                        "series '{}': band has {} lower and {} upper values for {} points",
                        s.name,
                        lo.len(),
                        hi.len(),
                        s.points.len()
                    )));
                }
            }
        }
        Ok(())
    }

    /// Legend entries for this chart (series, then labelled ref lines).
    pub(crate) fn legend_entries(&self) -> Vec<LegendEntry> {
        let mut v: Vec<LegendEntry> = self
            .series
            .iter()
            .enumerate()
            .map(|(i, s)| {
                let r = self.resolved(i);
                LegendEntry {
                    label: s.name.clone(),
                    color: r.color,
                    line: (s.style != SeriesStyle::Points).then_some(LineKind::Solid),
                    width: s.width,
                    marker: if s.style == SeriesStyle::Line { Marker::None } else { r.marker },
                    band: s.band.is_some(),
                    halo: false,
                }
            })
            .collect();
        v.extend(self.ref_lines.iter().filter_map(|r| {
            r.label.as_ref().map(|l| LegendEntry {
                label: l.clone(),
                color: r.color,
                line: Some(LineKind::Dashed),
                width: 2,
                marker: Marker::None,
                band: false,
                halo: false,
            })
        }));
        v
    }

    /// Data range of the x values (and vertical reference lines).
    pub(crate) fn x_data_range(&self) -> Option<(f64, f64)> {
        let xs = self.series.iter().flat_map(|s| s.points.iter().map(|p| p.0));
        let refs = self.ref_lines.iter().filter(|r| r.orientation == Orientation::Vertical).map(|r| r.value);
        finite_range(xs.chain(refs), self.log_x)
    }

    /// Data range of the y values (bands and horizontal reference lines too).
    pub(crate) fn y_data_range(&self) -> Option<(f64, f64)> {
        let ys = self.series.iter().flat_map(|s| {
            let band = s.band.iter().flat_map(|(lo, hi)| lo.iter().chain(hi.iter()).copied());
            s.points.iter().map(|p| p.1).chain(band)
        });
        let refs = self.ref_lines.iter().filter(|r| r.orientation == Orientation::Horizontal).map(|r| r.value);
        finite_range(ys.chain(refs), self.log_y)
    }

    pub(crate) fn ranges(&self) -> ((f64, f64), (f64, f64)) {
        let x = fixed_or(self.x_range, self.log_x, || padded(self.x_data_range(), self.log_x, 0.03));
        let y = fixed_or(self.y_range, self.log_y, || padded(self.y_data_range(), self.log_y, 0.06));
        (x, y)
    }

    pub(crate) fn y_log(&self) -> bool {
        self.log_y
    }

    /// Draw as a figure or a panel: `panel` uses the smaller panel title.
    pub(crate) fn draw_chart<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>, panel: bool) -> DResult {
        self.validate()?;
        let title_style = if panel { panel_title_style() } else { title_style() };
        let mut body = split_title(area, &self.title, &title_style)?;
        let entries = self.legend_entries();
        let legend_on = !entries.is_empty() && self.legend != LegendPosition::Hidden;
        if legend_on && self.legend == LegendPosition::Below {
            let h = legend_rows(&body, &entries, false)?;
            let (_, bh) = body.dim_in_pixel();
            let (top, bottom) = body.split_vertically(bh as i32 - h - 6);
            legend_rows(&bottom, &entries, true)?;
            body = top;
        } else if legend_on && self.legend == LegendPosition::OutsideRight {
            let (w, h) = legend_box_size(&body, &entries)?;
            let (bw, bh) = body.dim_in_pixel();
            let (left, right) = body.split_horizontally(bw as i32 - w - 24);
            let y = ((bh as i32 - h) / 2).max(0);
            draw_legend_box(&right, &entries, (8, y))?;
            body = left;
        }
        let ((x0, x1), (y0, y1)) = self.ranges();
        let inside_legend = legend_on && !matches!(self.legend, LegendPosition::Below | LegendPosition::OutsideRight);
        match (self.log_x, self.log_y) {
            (false, false) => self.draw_in(&body, x0..x1, y0..y1, inside_legend),
            (true, false) => self.draw_in(&body, (x0..x1).log_scale(), y0..y1, inside_legend),
            (false, true) => self.draw_in(&body, x0..x1, (y0..y1).log_scale(), inside_legend),
            (true, true) => self.draw_in(&body, (x0..x1).log_scale(), (y0..y1).log_scale(), inside_legend),
        }
    }

    fn draw_in<DB, XR, YR>(&self, area: &DrawingArea<DB, Shift>, xr: XR, yr: YR, legend: bool) -> DResult
    where
        DB: DrawingBackend,
        XR: AsRangedCoord<Value = f64>,
        YR: AsRangedCoord<Value = f64>,
        XR::CoordDescType: ValueFormatter<f64>,
        YR::CoordDescType: ValueFormatter<f64>,
    {
        let ((x0, x1), (y0, y1)) = self.ranges();
        let xm = AxisMap::new(x0, x1, self.log_x);
        let ym = AxisMap::new(y0, y1, self.log_y);
        let xd = tick_decimals(x0, x1, self.x_ticks);
        let yd = tick_decimals(y0, y1, self.y_ticks);
        let (log_x, log_y) = (self.log_x, self.log_y);
        let fx = move |v: &f64| {
            if log_x {
                fmt_log_tick(*v, x0, x1)
            } else {
                fmt_tick(*v, xd)
            }
        };
        let fy = move |v: &f64| {
            if log_y {
                fmt_log_tick(*v, y0, y1)
            } else {
                fmt_tick(*v, yd)
            }
        };
        let y_area = y_label_area_width(area, &fy, (y0, y1, self.log_y), !self.y_label.is_empty())?;
        let x_area = x_label_area_height(!self.x_label.is_empty());

        let mut chart = ChartBuilder::on(area)
            .margin_top(8)
            .margin_right(28)
            .margin_left(6)
            .margin_bottom(4)
            .x_label_area_size(x_area)
            .y_label_area_size(y_area)
            .build_cartesian_2d(xr, yr)?;
        configure_axes(&mut chart, &self.x_label, &self.y_label, self.x_ticks, self.y_ticks, &fx, &fy)?;

        // Bands first, under everything.
        for (i, s) in self.series.iter().enumerate() {
            let Some((lo, hi)) = &s.band else { continue };
            let r = self.resolved(i);
            for poly in band_polygons(&s.points, lo, hi) {
                let clipped = clip_polygon(&poly, &xm, &ym);
                if clipped.len() >= 3 {
                    chart.draw_series(std::iter::once(Polygon::new(clipped, r.color.mix(0.2).filled())))?;
                }
            }
        }
        // Reference lines.
        for rl in &self.ref_lines {
            let pts = match rl.orientation {
                Orientation::Horizontal => vec![(x0, rl.value), (x1, rl.value)],
                Orientation::Vertical => vec![(rl.value, y0), (rl.value, y1)],
            };
            for piece in clip_polyline(&pts, &xm, &ym) {
                chart.draw_series(DashedLineSeries::new(piece, 12, 8, rl.color.stroke_width(2)))?;
            }
        }
        // Lines.
        for (i, s) in self.series.iter().enumerate() {
            if s.style == SeriesStyle::Points {
                continue;
            }
            let r = self.resolved(i);
            for piece in clip_polyline(&s.points, &xm, &ym) {
                chart.draw_series(LineSeries::new(piece, r.color.stroke_width(s.width)))?;
            }
        }
        // Markers and labels in pixel space on the plotting area.
        let plot = chart.plotting_area().strip_coord_spec();
        let base = plot.get_base_pixel();
        let dim = plot.dim_in_pixel();
        let local = |x: f64, y: f64| {
            let p = chart.backend_coord(&(x, y));
            (p.0 - base.0, p.1 - base.1)
        };
        let mut occupied: Vec<(i32, i32)> = Vec::new();
        for (i, s) in self.series.iter().enumerate() {
            let r = self.resolved(i);
            let pix: Vec<(i32, i32)> =
                s.points.iter().filter(|p| visible(p.0, p.1, &xm, &ym)).map(|p| local(p.0, p.1)).collect();
            densify(&pix, &mut occupied);
            if s.style != SeriesStyle::Line {
                let outline = (s.style == SeriesStyle::Points).then_some(BLACK);
                let radius = if s.style == SeriesStyle::Points { 8 } else { 6 };
                for &p in &pix {
                    draw_marker(&plot, p, r.marker, radius, r.color, outline)?;
                }
            }
        }
        let label_style = annotation_style();
        for s in &self.series {
            for (p, label) in s.points.iter().zip(&s.labels) {
                if visible(p.0, p.1, &xm, &ym) {
                    draw_point_label(&plot, label, local(p.0, p.1), dim, &label_style)?;
                }
            }
        }
        if legend {
            let entries = self.legend_entries();
            let size = legend_box_size(&plot, &entries)?;
            let at = best_corner(self.legend, dim, size, &occupied);
            draw_legend_box(&plot, &entries, at)?;
        }
        Ok(())
    }
}

/// Band polygons: one per run of points with finite x, lower and upper.
fn band_polygons(points: &[(f64, f64)], lo: &[f64], hi: &[f64]) -> Vec<Vec<(f64, f64)>> {
    let mut out = Vec::new();
    let mut run: Vec<(f64, f64, f64)> = Vec::new();
    let mut flush = |run: &mut Vec<(f64, f64, f64)>| {
        if run.len() >= 2 {
            let mut poly: Vec<(f64, f64)> = run.iter().map(|&(x, _, h)| (x, h)).collect();
            poly.extend(run.iter().rev().map(|&(x, l, _)| (x, l)));
            out.push(poly);
        }
        run.clear();
    };
    for ((p, &l), &h) in points.iter().zip(lo).zip(hi) {
        if p.0.is_finite() && l.is_finite() && h.is_finite() {
            run.push((p.0, l, h));
        } else {
            flush(&mut run);
        }
    }
    flush(&mut run);
    out
}

/// Width of the y label area: widest tick label plus the rotated axis label.
pub(crate) fn y_label_area_width<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    fmt: &dyn Fn(&f64) -> String,
    (lo, hi, log): (f64, f64, bool),
    has_label: bool,
) -> DResult<u32> {
    let mut w = 0;
    for v in tick_samples(lo, hi, log) {
        let (tw, _) = area.estimate_text_size(&fmt(&v), &tick_style())?;
        w = w.max(tw);
    }
    let desc = if has_label { (AXIS_LABEL_PX * 1.5) as u32 } else { 0 };
    Ok(w + desc + 22)
}

/// Height of the x label area: tick labels plus the axis label.
pub(crate) fn x_label_area_height(has_label: bool) -> u32 {
    let desc = if has_label { (AXIS_LABEL_PX * 1.5) as u32 } else { 0 };
    (TICK_PX * 1.6) as u32 + desc + 14
}

/// Shared mesh styling: light grid, tick and axis label fonts, formatters.
pub(crate) fn configure_axes<DB, X, Y>(
    chart: &mut ChartContext<'_, DB, Cartesian2d<X, Y>>,
    x_label: &str,
    y_label: &str,
    x_ticks: usize,
    y_ticks: usize,
    fx: &dyn Fn(&f64) -> String,
    fy: &dyn Fn(&f64) -> String,
) -> DResult
where
    DB: DrawingBackend,
    X: Ranged<ValueType = f64> + ValueFormatter<f64>,
    Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    let grid = ShapeStyle { color: BLACK.mix(0.12), filled: false, stroke_width: 1 };
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc(y_label)
        .axis_desc_style(axis_label_style())
        .label_style(tick_style())
        .x_labels(x_ticks)
        .y_labels(y_ticks)
        .x_label_formatter(fx)
        .y_label_formatter(fy)
        .bold_line_style(grid)
        .light_line_style(TRANSPARENT)
        .axis_style(BLACK.stroke_width(2))
        .set_all_tick_mark_size(6)
        .draw()?;
    Ok(())
}

impl Figure for LineChart {
    fn size(&self) -> (u32, u32) {
        self.size
    }
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), DrawError> {
        self.draw_chart(area, false)
    }
}

impl_save!(LineChart);
