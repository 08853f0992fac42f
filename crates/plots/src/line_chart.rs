//! Line and scatter charts with legends, confidence bands, error bars,
//! reference lines and optional log axes.

use plotters::coord::Shift;
use plotters::element::{PathElement, Polygon};
use plotters::prelude::{DrawingArea, DrawingBackend};
use plotters::style::{Color, RGBColor};

use crate::axis::{
    draw_axes, draw_frame_lines, fitting_ticks, x_axis_height, y_desc_width, y_ticks_width, AxesStyle, Frame, TickRule,
    Ticks, TICK_LEN,
};
use crate::common::{
    best_corner_cost, clip_polygon, clip_polyline, densify, draw_dashed, draw_legend_box, draw_marker_alpha,
    draw_placed_label, finite_range, fixed_or, label_box_size, legend_box_size, legend_rows, padded, split_title,
    visible, AxisMap, DResult, Dash, LegendEntry, LegendPosition, Marker, LINE_WIDTH,
};
use crate::fonts::{annotation_style, panel_title_style, text_size, tick_style, title_style};
use crate::labels::{place_labels, Bx, LabelReq};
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
    dash: Dash,
    band: Option<(Vec<f64>, Vec<f64>)>,
    y_err: Option<(Vec<f64>, Vec<f64>)>,
    x_err: Option<(Vec<f64>, Vec<f64>)>,
    labels: Vec<String>,
    marker_size: Option<u32>,
    opacity: f64,
    outline: Option<bool>,
    in_legend: bool,
    /// A grey context line of a small-multiples panel.
    pub(crate) context: bool,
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
            dash: Dash::Solid,
            band: None,
            y_err: None,
            x_err: None,
            labels: Vec::new(),
            marker_size: None,
            opacity: 1.0,
            outline: None,
            in_legend: true,
            context: false,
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

    /// Fix the colour (default: the categorical colour of the series'
    /// position in the chart; prefer [`Series::category`] so a thing keeps
    /// its colour from figure to figure).
    pub fn color(mut self, color: RGBColor) -> Self {
        self.color = Some(color);
        self
    }

    /// Fix the marker shape (default: one per series position).
    pub fn marker(mut self, marker: Marker) -> Self {
        self.marker = Some(marker);
        self
    }

    /// Colour and marker from a stable category id (e.g. an estimator's
    /// position in the registry): [`crate::palette::categorical`]`(id)` and
    /// [`Marker::nth`]`(id)`, the same in every figure whatever else is
    /// plotted. Equivalent to `.color(categorical(id)).marker(Marker::nth(id))`.
    pub fn category(self, id: usize) -> Self {
        self.color(categorical(id)).marker(Marker::nth(id))
    }

    /// Line width in pixels (default 3).
    pub fn width(mut self, width: u32) -> Self {
        self.width = width.max(1);
        self
    }

    /// Dash pattern of the line (default solid).
    pub fn dash(mut self, dash: Dash) -> Self {
        self.dash = dash;
        self
    }

    /// A shaded band (e.g. a 95 % interval) from `lower[i]` to `upper[i]` at
    /// each point's x. Both must have one value per point; non-finite
    /// values break the band.
    pub fn band(mut self, lower: Vec<f64>, upper: Vec<f64>) -> Self {
        self.band = Some((lower, upper));
        self
    }

    /// Vertical error bars (whiskers with caps) from `lower[i]` to
    /// `upper[i]` (absolute y values, e.g. a Wilson interval of a rate),
    /// one per point; non-finite values skip that bar. Shown in the legend.
    pub fn y_errors(mut self, lower: Vec<f64>, upper: Vec<f64>) -> Self {
        self.y_err = Some((lower, upper));
        self
    }

    /// Horizontal error bars from `lower[i]` to `upper[i]` (absolute x
    /// values, e.g. an interquartile range), one per point.
    pub fn x_errors(mut self, lower: Vec<f64>, upper: Vec<f64>) -> Self {
        self.x_err = Some((lower, upper));
        self
    }

    /// A text label for each point, drawn next to it (e.g. the estimator
    /// name on a cost-vs-benefit scatter). Empty strings draw nothing; the
    /// vector may be shorter than the points. Labels are placed where they
    /// hide no marker and no other label.
    pub fn point_labels<S: Into<String>>(mut self, labels: impl IntoIterator<Item = S>) -> Self {
        self.labels = labels.into_iter().map(Into::into).collect();
        self
    }

    /// Marker radius in pixels (default 6 on lines, 8 for scatter points).
    pub fn marker_size(mut self, radius: u32) -> Self {
        self.marker_size = Some(radius.max(1));
        self
    }

    /// Opacity of markers and line, 0..1 (default 1): below 1 for dense
    /// scatters whose points overlap.
    pub fn opacity(mut self, alpha: f64) -> Self {
        self.opacity = if alpha.is_finite() { alpha.clamp(0.05, 1.0) } else { 1.0 };
        self
    }

    /// Draw a dark outline around markers (default: on for scatter points,
    /// off on lines).
    pub fn outline(mut self, on: bool) -> Self {
        self.outline = Some(on);
        self
    }

    /// List the series in the legend (default true).
    pub fn in_legend(mut self, on: bool) -> Self {
        self.in_legend = on;
        self
    }

    /// The series name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The points.
    pub fn data(&self) -> &[(f64, f64)] {
        &self.points
    }

    fn radius(&self) -> i32 {
        self.marker_size.map_or(if self.style == SeriesStyle::Points { 8 } else { 6 }, |r| r as i32)
    }

    fn outlined(&self) -> Option<RGBColor> {
        self.outline.unwrap_or(self.style == SeriesStyle::Points).then_some(BLACK)
    }

    /// A copy reduced to a thin grey context line (small multiples).
    pub(crate) fn as_context(&self) -> Series {
        let mut s = Series::line(self.name.clone(), self.points.clone())
            .color(crate::palette::CONTEXT)
            .width(1)
            .in_legend(false);
        s.context = true;
        s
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

/// A reference line across the whole plot (e.g. a threshold or the nominal
/// value). Successive reference lines of a chart get different dash
/// patterns (dashed, dotted, dash-dot, long dashes) unless one is fixed
/// with [`RefLine::dash`], so their legend entries differ.
#[derive(Debug, Clone)]
pub struct RefLine {
    orientation: Orientation,
    value: f64,
    label: Option<String>,
    color: RGBColor,
    dash: Option<Dash>,
    width: u32,
}

impl RefLine {
    /// Horizontal line at y = `y`.
    pub fn horizontal(y: f64) -> Self {
        RefLine { orientation: Orientation::Horizontal, value: y, label: None, color: NEUTRAL, dash: None, width: 2 }
    }
    /// Vertical line at x = `x`.
    pub fn vertical(x: f64) -> Self {
        RefLine { orientation: Orientation::Vertical, value: x, label: None, color: NEUTRAL, dash: None, width: 2 }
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
    /// Dash pattern (default: [`Dash::nth`] of the line's position among the
    /// chart's reference lines).
    pub fn dash(mut self, dash: Dash) -> Self {
        self.dash = Some(dash);
        self
    }
    /// Line width in pixels (default 2).
    pub fn width(mut self, width: u32) -> Self {
        self.width = width.max(1);
        self
    }
}

/// A chart of named (x, y) series: lines, lines with markers or scatter
/// points, with optional bands, error bars, per-point labels, reference
/// lines and log-scaled axes. Also used as a panel of a [`crate::PanelGrid`].
///
/// ```no_run
/// use driftlock_plots::{LineChart, Series, RefLine};
/// LineChart::new("Lock rate vs drift")
///     .x_label("INS drift σ (in)")
///     .y_label("lock rate")
///     .y_range(0.0, 1.0)
///     .series(Series::new("NM", vec![(1.0, 0.9), (2.0, 0.7)])
///         .band(vec![0.85, 0.6], vec![0.95, 0.8])
///         .category(3))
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
    x_rule: TickRule,
    y_rule: TickRule,
    pad_fixed: bool,
    /// Set by a panel grid: ranges already final (shared, padded).
    exact_x: bool,
    exact_y: bool,
    /// Set by a panel grid for inner panels.
    show_y_tick_labels: bool,
    show_x_desc: bool,
    /// Keep room for the x description even when it is not drawn (so
    /// panels of a row line up).
    reserve_x_desc: bool,
    show_y_desc: bool,
    y_axis_w: Option<i32>,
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
            x_rule: TickRule::Auto(10),
            y_rule: TickRule::Auto(8),
            pad_fixed: true,
            exact_x: false,
            exact_y: false,
            show_y_tick_labels: true,
            show_x_desc: true,
            reserve_x_desc: false,
            show_y_desc: true,
            y_axis_w: None,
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

    /// Fix the x range (default: data range plus a small margin). A fixed
    /// range is widened by 2.5 % on each side so points on its ends are not
    /// drawn on the frame (see [`LineChart::pad_fixed_ranges`]); ticks stay
    /// inside the given range.
    pub fn x_range(mut self, lo: f64, hi: f64) -> Self {
        self.x_range = Some((lo, hi));
        self
    }

    /// Fix the y range, e.g. `0.0, 1.0` for rates (default: data range
    /// plus a small margin). Data outside it is clipped; padded like
    /// [`LineChart::x_range`].
    pub fn y_range(mut self, lo: f64, hi: f64) -> Self {
        self.y_range = Some((lo, hi));
        self
    }

    /// Widen fixed ranges by 2.5 % each side (default true) so markers at
    /// the ends (a rate of 0, an offset of 0) sit inside the plot, not on
    /// its frame. `false` uses fixed ranges exactly.
    pub fn pad_fixed_ranges(mut self, on: bool) -> Self {
        self.pad_fixed = on;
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

    /// Legend placement (default [`LegendPosition::Best`]: the inside corner
    /// covering no data, or outside on the right when every corner would
    /// cover some). The legend lists every series and every labelled
    /// reference line.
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
    /// (default 10 and 8; fewer when labels would touch).
    pub fn ticks(mut self, x: usize, y: usize) -> Self {
        self.x_rule = TickRule::Auto(x.max(2));
        self.y_rule = TickRule::Auto(y.max(2));
        self
    }

    /// Ticks on the x axis exactly at `values` (e.g. the sampled offsets),
    /// a mark at each, labels thinned to a regular stride where they would
    /// touch.
    pub fn x_ticks_at(mut self, values: &[f64]) -> Self {
        self.x_rule = TickRule::At(values.to_vec());
        self
    }

    /// Ticks on the y axis exactly at `values`.
    pub fn y_ticks_at(mut self, values: &[f64]) -> Self {
        self.y_rule = TickRule::At(values.to_vec());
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
        self.exact_y = true;
    }

    pub(crate) fn set_x_range(&mut self, range: (f64, f64)) {
        self.x_range = Some(range);
        self.exact_x = true;
    }

    pub(crate) fn set_inner(&mut self, y_labels: bool, x_desc: bool, reserve_x_desc: bool, y_axis_w: Option<i32>) {
        self.show_y_tick_labels = y_labels;
        self.show_y_desc = y_labels;
        self.show_x_desc = x_desc;
        self.reserve_x_desc = reserve_x_desc;
        self.y_axis_w = y_axis_w;
    }

    pub(crate) fn set_series_colors(&mut self, f: impl Fn(usize, &Series) -> (RGBColor, Marker)) {
        for i in 0..self.series.len() {
            let (c, m) = f(i, &self.series[i]);
            let s = &mut self.series[i];
            s.color.get_or_insert(c);
            s.marker.get_or_insert(m);
        }
    }

    /// The panel of series `i` for small multiples: that series in its
    /// colour over the others as thin grey context lines, titled with its
    /// name (which is therefore left out of the legend).
    pub(crate) fn small_multiple(&self, i: usize) -> LineChart {
        let mut p = self.clone();
        p.title = self.series[i].name.clone();
        let r = self.resolved(i);
        let mut own = self.series[i].clone();
        own.color = Some(r.color);
        own.marker = Some(r.marker);
        own.in_legend = false;
        p.series = self.series.iter().enumerate().filter(|(k, _)| *k != i).map(|(_, s)| s.as_context()).collect();
        p.series.push(own);
        p
    }

    pub(crate) fn y_label_text(&self) -> &str {
        &self.y_label
    }

    pub(crate) fn inner_flags(&self) -> (bool, bool, bool) {
        (self.show_y_tick_labels, self.show_x_desc, self.reserve_x_desc)
    }

    /// Whether any series is a small-multiples context line.
    pub(crate) fn has_context(&self) -> bool {
        self.series.iter().any(|s| s.context)
    }

    fn resolved(&self, i: usize) -> Resolved {
        let s = &self.series[i];
        Resolved {
            color: s.color.unwrap_or_else(|| categorical(i)),
            marker: s.marker.unwrap_or_else(|| Marker::nth(i)),
        }
    }

    fn ref_dash(&self, i: usize) -> Dash {
        self.ref_lines[i].dash.unwrap_or_else(|| Dash::nth(i))
    }

    fn validate(&self) -> DResult {
        for s in &self.series {
            for (what, v) in [("band", &s.band), ("y error", &s.y_err), ("x error", &s.x_err)] {
                if let Some((lo, hi)) = v {
                    if lo.len() != s.points.len() || hi.len() != s.points.len() {
                        return Err(DrawError::InvalidData(format!(
                            "series '{}': {what} has {} lower and {} upper values for {} points",
                            s.name,
                            lo.len(),
                            hi.len(),
                            s.points.len()
                        )));
                    }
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
            .filter(|(_, s)| s.in_legend)
            .map(|(i, s)| {
                let r = self.resolved(i);
                LegendEntry {
                    label: s.name.clone(),
                    color: r.color,
                    line: (s.style != SeriesStyle::Points).then_some(s.dash),
                    width: s.width,
                    marker: if s.style == SeriesStyle::Line { Marker::None } else { r.marker },
                    marker_r: s.radius(),
                    outline: s.outlined(),
                    band: s.band.is_some(),
                    err_bar: s.y_err.is_some(),
                    halo: false,
                }
            })
            .collect();
        v.extend(self.ref_lines.iter().enumerate().filter_map(|(i, r)| {
            r.label.as_ref().map(|l| LegendEntry::line(l.clone(), r.color, self.ref_dash(i), r.width))
        }));
        v
    }

    /// Data range of the x values (error bars and vertical reference lines too).
    pub(crate) fn x_data_range(&self) -> Option<(f64, f64)> {
        let xs = self.series.iter().flat_map(|s| {
            let err = s.x_err.iter().flat_map(|(lo, hi)| lo.iter().chain(hi.iter()).copied());
            s.points.iter().map(|p| p.0).chain(err)
        });
        let refs = self.ref_lines.iter().filter(|r| r.orientation == Orientation::Vertical).map(|r| r.value);
        finite_range(xs.chain(refs), self.log_x)
    }

    /// Data range of the y values (bands, error bars and horizontal reference lines too).
    pub(crate) fn y_data_range(&self) -> Option<(f64, f64)> {
        let ys = self.series.iter().flat_map(|s| {
            let band = s.band.iter().flat_map(|(lo, hi)| lo.iter().chain(hi.iter()).copied());
            let err = s.y_err.iter().flat_map(|(lo, hi)| lo.iter().chain(hi.iter()).copied());
            s.points.iter().map(|p| p.1).chain(band).chain(err)
        });
        let refs = self.ref_lines.iter().filter(|r| r.orientation == Orientation::Horizontal).map(|r| r.value);
        finite_range(ys.chain(refs), self.log_y)
    }

    /// The axis ranges as drawn (fixed ranges padded, data ranges padded).
    pub(crate) fn ranges(&self) -> ((f64, f64), (f64, f64)) {
        let pad = |r: (f64, f64), log: bool, exact: bool| {
            if exact || !self.pad_fixed {
                r
            } else {
                padded(Some(r), log, 0.025)
            }
        };
        let fx = fixed_or(self.x_range, self.log_x, || (f64::NAN, f64::NAN));
        let x = if fx.0.is_nan() {
            padded(self.x_data_range(), self.log_x, 0.03)
        } else {
            pad(fx, self.log_x, self.exact_x)
        };
        let fy = fixed_or(self.y_range, self.log_y, || (f64::NAN, f64::NAN));
        let y = if fy.0.is_nan() {
            padded(self.y_data_range(), self.log_y, 0.06)
        } else {
            pad(fy, self.log_y, self.exact_y)
        };
        (x, y)
    }

    pub(crate) fn y_log(&self) -> bool {
        self.log_y
    }

    pub(crate) fn x_log(&self) -> bool {
        self.log_x
    }

    /// Plot frame and ticks inside an area of `dim` pixels.
    pub(crate) fn frame_for(&self, dim: (u32, u32)) -> (Frame, Ticks, Ticks) {
        let ((x0, x1), (y0, y1)) = self.ranges();
        let (w, h) = (dim.0 as i32, dim.1 as i32);
        let has_xd = (self.show_x_desc || self.reserve_x_desc) && !self.x_label.is_empty();
        let has_yd = self.show_y_desc && !self.y_label.is_empty();
        let top = 10;
        let bottom = (h - 4 - x_axis_height(has_xd)).max(top + 20);
        let ts = tick_style();
        let label_h = f64::from(text_size("0", &ts).1);
        let yt = fitting_ticks(y0, y1, self.log_y, &self.y_rule, f64::from(bottom - top), |_| label_h);
        let ytw = if self.show_y_tick_labels { y_ticks_width(&yt) } else { TICK_LEN + 4 };
        let ytw = self.y_axis_w.map_or(ytw, |w| w.max(ytw));
        let left = 6 + y_desc_width(has_yd) + ytw;
        let right = (w - 28).max(left + 20);
        let xt = fitting_ticks(x0, x1, self.log_x, &self.x_rule, f64::from(right - left), |s| {
            f64::from(text_size(s, &ts).0)
        });
        let frame = Frame {
            left,
            top,
            right,
            bottom,
            x: AxisMap::new(x0, x1, self.log_x),
            y: AxisMap::new(y0, y1, self.log_y),
        };
        (frame, xt, yt)
    }

    /// Width of the y axis (tick labels and description) this chart needs
    /// in an area of `dim` pixels; panel grids align panels with it.
    pub(crate) fn y_axis_width(&self, dim: (u32, u32)) -> i32 {
        let (f, _, _) = self.frame_for(dim);
        f.left
    }

    /// Pixels (plot-local) that a legend should not cover: markers, lines, labels.
    fn occupied(&self, f: &Frame) -> Vec<(i32, i32)> {
        let mut occ = Vec::new();
        for s in &self.series {
            for piece in clip_polyline(&s.points, &f.x, &f.y) {
                let pix: Vec<(i32, i32)> = piece.iter().map(|p| self.local(f, p.0, p.1)).collect();
                densify(&pix, &mut occ);
            }
            for p in s.points.iter().filter(|p| visible(p.0, p.1, &f.x, &f.y)) {
                occ.push(self.local(f, p.0, p.1));
            }
        }
        occ
    }

    fn local(&self, f: &Frame, x: f64, y: f64) -> (i32, i32) {
        let p = f.px(x, y);
        (p.0 - f.left, p.1 - f.top)
    }

    /// Draw as a figure or a panel: `panel` uses the smaller panel title.
    pub(crate) fn draw_chart<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>, panel: bool) -> DResult {
        self.validate()?;
        let title_style = if panel { panel_title_style() } else { title_style() };
        let mut body = split_title(area, &self.title, &title_style)?;
        let entries = self.legend_entries();
        let legend_on = !entries.is_empty() && self.legend != LegendPosition::Hidden;
        let mut position = self.legend;
        if legend_on && position == LegendPosition::Best {
            // Outside on the right when every inside corner covers data.
            let (f, _, _) = self.frame_for(body.dim_in_pixel());
            let size = legend_box_size(&body, &entries)?;
            let occ = self.occupied(&f);
            let (_, cost) = best_corner_cost(position, (f.width() as u32, f.height() as u32), size, &occ);
            if cost > 0 {
                position = LegendPosition::OutsideRight;
            }
        }
        if legend_on && position == LegendPosition::Below {
            let h = legend_rows(&body, &entries, false)?;
            let (_, bh) = body.dim_in_pixel();
            let (top, bottom) = body.split_vertically(bh as i32 - h - 6);
            legend_rows(&bottom, &entries, true)?;
            body = top;
        } else if legend_on && position == LegendPosition::OutsideRight {
            let (w, h) = legend_box_size(&body, &entries)?;
            let (bw, bh) = body.dim_in_pixel();
            let (left, right) = body.split_horizontally(bw as i32 - w - 16);
            let y = ((bh as i32 - h) / 2).max(0);
            draw_legend_box(&right, &entries, (0, y))?;
            body = left;
        }
        let inside_legend = legend_on && !matches!(position, LegendPosition::Below | LegendPosition::OutsideRight);
        self.draw_body(&body, inside_legend, position)
    }

    fn draw_body<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        legend: bool,
        position: LegendPosition,
    ) -> DResult {
        let (f, xt, yt) = self.frame_for(area.dim_in_pixel());
        let style = AxesStyle {
            x_desc: if self.show_x_desc { &self.x_label } else { "" },
            y_desc: if self.show_y_desc { &self.y_label } else { "" },
            grid: true,
            y_labels: self.show_y_tick_labels,
        };
        draw_axes(area, &f, &xt, &yt, style)?;
        let px = |x: f64, y: f64| f.pxf(x, y);
        // Bands first, under everything.
        for (i, s) in self.series.iter().enumerate() {
            let Some((lo, hi)) = &s.band else { continue };
            let r = self.resolved(i);
            for poly in band_polygons(&s.points, lo, hi) {
                let clipped = clip_polygon(&poly, &f.x, &f.y);
                if clipped.len() >= 3 {
                    let pix: Vec<(i32, i32)> = clipped.iter().map(|p| f.px(p.0, p.1)).collect();
                    area.draw(&Polygon::new(pix, r.color.mix(0.2).filled()))?;
                }
            }
        }
        // Reference lines.
        let ((x0, x1), (y0, y1)) = self.ranges();
        for (i, rl) in self.ref_lines.iter().enumerate() {
            let pts = match rl.orientation {
                Orientation::Horizontal => vec![(x0, rl.value), (x1, rl.value)],
                Orientation::Vertical => vec![(rl.value, y0), (rl.value, y1)],
            };
            for piece in clip_polyline(&pts, &f.x, &f.y) {
                let pix: Vec<(f64, f64)> = piece.iter().map(|p| px(p.0, p.1)).collect();
                draw_dashed(area, &pix, self.ref_dash(i), rl.color, rl.width)?;
            }
        }
        // Lines (context lines first, they are at the front of the list).
        for (i, s) in self.series.iter().enumerate() {
            if s.style == SeriesStyle::Points {
                continue;
            }
            let r = self.resolved(i);
            for piece in clip_polyline(&s.points, &f.x, &f.y) {
                let pix: Vec<(f64, f64)> = piece.iter().map(|p| px(p.0, p.1)).collect();
                if s.dash == Dash::Solid {
                    let ipix: Vec<(i32, i32)> = pix.iter().map(|p| (p.0.round() as i32, p.1.round() as i32)).collect();
                    area.draw(&PathElement::new(ipix, r.color.mix(s.opacity).stroke_width(s.width)))?;
                } else {
                    draw_dashed(area, &pix, s.dash, r.color, s.width)?;
                }
            }
        }
        // Error bars (labels keep clear of them as of markers).
        let mut marker_boxes: Vec<Bx> = Vec::new();
        let bar_box = |a: (i32, i32), b: (i32, i32)| Bx {
            l: f64::from(a.0.min(b.0)) - 6.0,
            t: f64::from(a.1.min(b.1)) - 6.0,
            r: f64::from(a.0.max(b.0)) + 6.0,
            b: f64::from(a.1.max(b.1)) + 6.0,
        };
        for (i, s) in self.series.iter().enumerate() {
            let r = self.resolved(i);
            let style = r.color.mix(s.opacity).stroke_width(2);
            let cap = 5;
            if let Some((lo, hi)) = &s.y_err {
                for ((p, &l), &h) in s.points.iter().zip(lo).zip(hi) {
                    for piece in clip_polyline(&[(p.0, l), (p.0, h)], &f.x, &f.y) {
                        let a = f.px(piece[0].0, piece[0].1);
                        let b = f.px(piece[piece.len() - 1].0, piece[piece.len() - 1].1);
                        area.draw(&PathElement::new(vec![a, b], style))?;
                        marker_boxes.push(bar_box(a, b));
                        for (end, v) in [(a, l), (b, h)] {
                            if visible(p.0, v, &f.x, &f.y) {
                                area.draw(&PathElement::new(vec![(end.0 - cap, end.1), (end.0 + cap, end.1)], style))?;
                            }
                        }
                    }
                }
            }
            if let Some((lo, hi)) = &s.x_err {
                for ((p, &l), &h) in s.points.iter().zip(lo).zip(hi) {
                    for piece in clip_polyline(&[(l, p.1), (h, p.1)], &f.x, &f.y) {
                        let a = f.px(piece[0].0, piece[0].1);
                        let b = f.px(piece[piece.len() - 1].0, piece[piece.len() - 1].1);
                        area.draw(&PathElement::new(vec![a, b], style))?;
                        marker_boxes.push(bar_box(a, b));
                        for (end, v) in [(a, l), (b, h)] {
                            if visible(v, p.1, &f.x, &f.y) {
                                area.draw(&PathElement::new(vec![(end.0, end.1 - cap), (end.0, end.1 + cap)], style))?;
                            }
                        }
                    }
                }
            }
        }
        // Markers.
        for (i, s) in self.series.iter().enumerate() {
            let r = self.resolved(i);
            let radius = s.radius();
            for p in s.points.iter().filter(|p| visible(p.0, p.1, &f.x, &f.y)) {
                let c = f.px(p.0, p.1);
                if s.style != SeriesStyle::Line {
                    draw_marker_alpha(area, c, r.marker, radius, r.color, s.outlined(), s.opacity)?;
                    marker_boxes.push(Bx::around((f64::from(c.0), f64::from(c.1)), f64::from(radius) + 2.0));
                }
            }
        }
        draw_frame_lines(area, &f, false)?;
        // Point labels, placed clear of every marker and of each other.
        let label_style = annotation_style();
        let mut reqs = Vec::new();
        let mut texts = Vec::new();
        for s in &self.series {
            for (p, label) in s.points.iter().zip(&s.labels) {
                if !label.is_empty() && visible(p.0, p.1, &f.x, &f.y) {
                    let c = f.pxf(p.0, p.1);
                    let radius = if s.style == SeriesStyle::Line { 3.0 } else { f64::from(s.radius()) };
                    reqs.push(LabelReq { at: c, radius, size: label_box_size(label, &label_style) });
                    texts.push((label.clone(), f.px(p.0, p.1)));
                }
            }
        }
        let mut occupied = self.occupied(&f);
        if !reqs.is_empty() {
            // Work in the area's pixels; the plot box bounds the labels.
            let soft: Vec<(f64, f64)> =
                occupied.iter().map(|p| (f64::from(p.0 + f.left), f64::from(p.1 + f.top))).collect();
            let shifted: Vec<LabelReq> = reqs
                .iter()
                .map(|r| LabelReq { at: (r.at.0 - f64::from(f.left), r.at.1 - f64::from(f.top)), ..*r })
                .collect();
            let mboxes: Vec<Bx> = marker_boxes
                .iter()
                .map(|b| Bx {
                    l: b.l - f64::from(f.left),
                    r: b.r - f64::from(f.left),
                    t: b.t - f64::from(f.top),
                    b: b.b - f64::from(f.top),
                })
                .collect();
            let soft_local: Vec<(f64, f64)> =
                soft.iter().map(|p| (p.0 - f64::from(f.left), p.1 - f64::from(f.top))).collect();
            let placed = place_labels(&shifted, &mboxes, &soft_local, (f64::from(f.width()), f64::from(f.height())));
            for (pl, (text, at)) in placed.iter().zip(&texts) {
                let mut p = *pl;
                p.bx = Bx {
                    l: p.bx.l + f64::from(f.left),
                    r: p.bx.r + f64::from(f.left),
                    t: p.bx.t + f64::from(f.top),
                    b: p.bx.b + f64::from(f.top),
                };
                draw_placed_label(area, text, &p, *at, &label_style)?;
                for k in 0..=4 {
                    for j in 0..=2 {
                        let x = pl.bx.l + (pl.bx.r - pl.bx.l) * f64::from(k) / 4.0;
                        let y = pl.bx.t + (pl.bx.b - pl.bx.t) * f64::from(j) / 2.0;
                        occupied.push((x as i32, y as i32));
                    }
                }
            }
        }
        if legend {
            let entries = self.legend_entries();
            let size = legend_box_size(area, &entries)?;
            let (at, _) = best_corner_cost(position, (f.width() as u32, f.height() as u32), size, &occupied);
            draw_legend_box(area, &entries, (at.0 + f.left, at.1 + f.top))?;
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

impl Figure for LineChart {
    fn size(&self) -> (u32, u32) {
        self.size
    }
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), DrawError> {
        self.draw_chart(area, false)
    }
}

impl_save!(LineChart);
