//! Heat maps of gridded values with a colour bar and optional overlays.

use plotters::chart::ChartBuilder;
use plotters::coord::Shift;
use plotters::element::{PathElement, Rectangle};
use plotters::prelude::{DrawingArea, DrawingBackend};
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::{Color, FontTransform, RGBColor, ShapeStyle, TRANSPARENT};

use crate::common::{
    best_corner, clip_polyline, densify, draw_halo_path, draw_legend_box, draw_marker, draw_point_label, draw_text,
    finite_range, fixed_or, fmt_tick, legend_box_size, padded, split_title, tick_decimals, visible, AxisMap, DResult,
    LegendEntry, LegendPosition, LineKind, Marker,
};
use crate::fonts::{annotation_style, axis_label_style, tick_style, title_style, AXIS_LABEL_PX};
use crate::line_chart::{configure_axes, x_label_area_height, y_label_area_width};
use crate::output::{impl_save, DrawError, Figure, DEFAULT_SIZE};
use crate::palette::{
    categorical, contrasting, ColorMap, BLACK, BLUISH_GREEN, NO_DATA, ORANGE, REDDISH_PURPLE, SKY_BLUE, WHITE,
};

/// A polyline drawn over a [`HeatMap`], e.g. an optimizer's trajectory over
/// its cost landscape. Drawn with a contrasting halo so it stays visible
/// over any colour.
#[derive(Debug, Clone)]
pub struct Overlay {
    points: Vec<(f64, f64)>,
    color: Option<RGBColor>,
    marker: Option<Marker>,
    width: u32,
    label: Option<String>,
}

impl Overlay {
    /// A polyline through `points` (data units). Markers are drawn at every
    /// vertex unless [`Overlay::marker`] is `Marker::None`.
    pub fn new(points: Vec<(f64, f64)>) -> Self {
        Overlay { points, color: None, marker: None, width: 3, label: None }
    }
    /// Line colour (default: white, orange, sky blue, purple for successive
    /// overlays on viridis; black, green, orange, purple on RdBu).
    pub fn color(mut self, color: RGBColor) -> Self {
        self.color = Some(color);
        self
    }
    /// Vertex marker (default: one per overlay index; `Marker::None` for a
    /// plain line).
    pub fn marker(mut self, marker: Marker) -> Self {
        self.marker = Some(marker);
        self
    }
    /// Line width in pixels (default 3).
    pub fn width(mut self, width: u32) -> Self {
        self.width = width.max(1);
        self
    }
    /// Legend name (overlays without a label are not in the legend).
    pub fn label(mut self, label: impl Into<String>) -> Self {
        self.label = Some(label.into());
        self
    }
}

/// A marked, labelled point on a [`HeatMap`] (e.g. "truth", "INS start").
#[derive(Debug, Clone)]
pub struct LabelledPoint {
    x: f64,
    y: f64,
    label: String,
    color: Option<RGBColor>,
    marker: Marker,
}

impl LabelledPoint {
    /// A point at (`x`, `y`) in data units with a text label beside it
    /// (may be empty). Default marker: a star.
    pub fn new(x: f64, y: f64, label: impl Into<String>) -> Self {
        LabelledPoint { x, y, label: label.into(), color: None, marker: Marker::Star }
    }
    /// Marker colour (default: Okabe–Ito, one per point).
    pub fn color(mut self, color: RGBColor) -> Self {
        self.color = Some(color);
        self
    }
    /// Marker shape.
    pub fn marker(mut self, marker: Marker) -> Self {
        self.marker = marker;
        self
    }
}

/// A heat map of a rows × cols grid of values (row-major) over x/y extents
/// in data units, with labelled axes and a colour bar on the right.
///
/// Row 0 is at the bottom (`y_min`) unless [`HeatMap::rows_top_down`] is set;
/// column 0 is at the left (`x_min`). NaN cells are drawn light grey ("no
/// data" swatch under the colour bar). Horizontally adjacent cells of equal
/// colour are merged, but an SVG of a large, smooth grid still holds about
/// one rectangle per cell: prefer PNG beyond roughly 300 × 300 cells.
///
/// ```no_run
/// use driftlock_plots::{ColorMap, HeatMap, LabelledPoint, Overlay};
/// let (rows, cols) = (50, 60);
/// let values: Vec<f64> = (0..rows * cols).map(|i| ((i % cols) as f64).sin()).collect();
/// HeatMap::new(rows, cols, values)
///     .title("Cost landscape")
///     .extent(-3.0, 3.0, -2.5, 2.5)
///     .x_label("x offset (in)").y_label("y offset (in)")
///     .colorbar_label("cost")
///     .colormap(ColorMap::Viridis)
///     .overlay(Overlay::new(vec![(-2.0, 2.0), (-1.0, 0.5), (0.0, 0.0)]).label("Nelder–Mead"))
///     .point(LabelledPoint::new(0.0, 0.0, "truth"))
///     .save("landscape.png")?;
/// # Ok::<(), driftlock_plots::PlotError>(())
/// ```
#[derive(Debug, Clone)]
pub struct HeatMap {
    rows: usize,
    cols: usize,
    values: Vec<f64>,
    x_extent: (f64, f64),
    y_extent: (f64, f64),
    title: String,
    x_label: String,
    y_label: String,
    colorbar_label: String,
    colormap: ColorMap,
    range: Option<(f64, f64)>,
    overlays: Vec<Overlay>,
    points: Vec<LabelledPoint>,
    equal_aspect: bool,
    row0_top: bool,
    size: (u32, u32),
}

impl HeatMap {
    /// A heat map of `values` (row-major, `rows * cols` long). The extent
    /// defaults to `0..cols` by `0..rows` (cell units).
    pub fn new(rows: usize, cols: usize, values: Vec<f64>) -> Self {
        HeatMap {
            rows,
            cols,
            values,
            x_extent: (0.0, cols as f64),
            y_extent: (0.0, rows as f64),
            title: String::new(),
            x_label: String::new(),
            y_label: String::new(),
            colorbar_label: String::new(),
            colormap: ColorMap::Viridis,
            range: None,
            overlays: Vec::new(),
            points: Vec::new(),
            equal_aspect: false,
            row0_top: false,
            size: DEFAULT_SIZE,
        }
    }

    /// Title.
    pub fn title(mut self, title: impl Into<String>) -> Self {
        self.title = title.into();
        self
    }

    /// Outer edges of the grid in data units: column 0 starts at `x_min`,
    /// the last column ends at `x_max` (likewise rows and y).
    pub fn extent(mut self, x_min: f64, x_max: f64, y_min: f64, y_max: f64) -> Self {
        self.x_extent = (x_min, x_max);
        self.y_extent = (y_min, y_max);
        self
    }

    /// Extent given by the centres of the first and last cells (e.g. the
    /// first and last offsets at which a cost was evaluated); the edges are
    /// half a cell further out. Call after the grid size is known (it is
    /// fixed by [`HeatMap::new`]).
    pub fn extent_from_centers(self, x_first: f64, x_last: f64, y_first: f64, y_last: f64) -> Self {
        let half = |a: f64, b: f64, n: usize| {
            if n > 1 {
                (b - a) / (n - 1) as f64 / 2.0
            } else {
                0.5
            }
        };
        let hx = half(x_first, x_last, self.cols);
        let hy = half(y_first, y_last, self.rows);
        self.extent(x_first - hx, x_last + hx, y_first - hy, y_last + hy)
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

    /// Colour bar description (the quantity and unit).
    pub fn colorbar_label(mut self, label: impl Into<String>) -> Self {
        self.colorbar_label = label.into();
        self
    }

    /// Colour map (default viridis). [`ColorMap::RdBu`] is diverging: its
    /// automatic range is symmetric about zero.
    pub fn colormap(mut self, map: ColorMap) -> Self {
        self.colormap = map;
        self
    }

    /// Fix the value range mapped onto the colour map (values outside are
    /// clamped to the end colours). Default: the data range (symmetric
    /// about zero for diverging maps).
    pub fn value_range(mut self, lo: f64, hi: f64) -> Self {
        self.range = Some((lo, hi));
        self
    }

    /// Add a polyline overlay.
    pub fn overlay(mut self, overlay: Overlay) -> Self {
        self.overlays.push(overlay);
        self
    }

    /// Add a labelled point.
    pub fn point(mut self, point: LabelledPoint) -> Self {
        self.points.push(point);
        self
    }

    /// Make one x unit as long as one y unit on screen (default false).
    pub fn equal_aspect(mut self, on: bool) -> Self {
        self.equal_aspect = on;
        self
    }

    /// Put row 0 at the top (`y_max`) instead of the bottom.
    pub fn rows_top_down(mut self, on: bool) -> Self {
        self.row0_top = on;
        self
    }

    /// Output size in pixels (default 1200 × 800).
    pub fn size(mut self, width: u32, height: u32) -> Self {
        self.size = (width, height);
        self
    }

    /// The value range the colour map spans (after defaults), lo < hi.
    pub fn color_range(&self) -> (f64, f64) {
        let diverging = self.colormap.is_diverging();
        fixed_or(self.range, false, || {
            let r = finite_range(self.values.iter().copied(), false);
            if diverging {
                let m = r.map(|(lo, hi)| lo.abs().max(hi.abs())).unwrap_or(0.0);
                let m = if m > 0.0 { m } else { 1.0 };
                (-m, m)
            } else {
                padded(r, false, 0.0)
            }
        })
    }

    fn validate(&self) -> DResult {
        if self.rows == 0 || self.cols == 0 {
            return Err(DrawError::InvalidData(format!("empty grid ({} x {})", self.rows, self.cols)));
        }
        if self.values.len() != self.rows * self.cols {
            return Err(DrawError::InvalidData(format!(
                "{} values for a {} x {} grid (expected {})",
                self.values.len(),
                self.rows,
                self.cols,
                self.rows * self.cols
            )));
        }
        let ok = |(a, b): (f64, f64)| a.is_finite() && b.is_finite() && b > a;
        if !ok(self.x_extent) || !ok(self.y_extent) {
            return Err(DrawError::InvalidData(format!(
                "extent x {:?}, y {:?} must be finite with min < max",
                self.x_extent, self.y_extent
            )));
        }
        Ok(())
    }

    fn overlay_color(&self, i: usize) -> RGBColor {
        const ON_VIRIDIS: [RGBColor; 4] = [WHITE, ORANGE, SKY_BLUE, REDDISH_PURPLE];
        const ON_RDBU: [RGBColor; 4] = [BLACK, BLUISH_GREEN, ORANGE, REDDISH_PURPLE];
        let table = if self.colormap.is_diverging() { &ON_RDBU } else { &ON_VIRIDIS };
        self.overlays[i].color.unwrap_or(table[i % table.len()])
    }

    fn legend_entries(&self) -> Vec<LegendEntry> {
        self.overlays
            .iter()
            .enumerate()
            .filter_map(|(i, o)| {
                o.label.as_ref().map(|l| LegendEntry {
                    label: l.clone(),
                    color: self.overlay_color(i),
                    halo: true,
                    line: Some(LineKind::Solid),
                    width: o.width,
                    marker: o.marker.unwrap_or_else(|| Marker::nth(i)),
                    band: false,
                })
            })
            .collect()
    }

    fn draw_map<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> DResult {
        self.validate()?;
        let body = split_title(area, &self.title, &title_style())?;
        let (vlo, vhi) = self.color_range();
        let cd = tick_decimals(vlo, vhi, 8);
        let fc = move |v: &f64| fmt_tick(*v, cd);
        let cb_ticks = y_label_area_width(&body, &fc, (vlo, vhi, false), false)?;
        let cb_desc = if self.colorbar_label.is_empty() { 0 } else { (AXIS_LABEL_PX * 1.5) as u32 };
        let cb_right = cb_ticks + cb_desc;
        let cb_bar = 34;
        let has_nan = self.values.iter().any(|v| v.is_nan());
        let no_data_w = if has_nan { body.estimate_text_size("no data", &tick_style())?.0 as i32 + 8 } else { 0 };
        let cb_w = 24 + cb_bar + (cb_right as i32).max(no_data_w) + 8;
        let (bw, bh) = body.dim_in_pixel();
        let (main, cb) = body.split_horizontally(bw as i32 - cb_w);

        let (x0, x1) = self.x_extent;
        let (y0, y1) = self.y_extent;
        let xd = tick_decimals(x0, x1, 10);
        let yd = tick_decimals(y0, y1, 8);
        let fx = move |v: &f64| fmt_tick(*v, xd);
        let fy = move |v: &f64| fmt_tick(*v, yd);
        let y_area = y_label_area_width(&main, &fy, (y0, y1, false), !self.y_label.is_empty())?;
        let x_area = x_label_area_height(!self.x_label.is_empty());
        let (mut mt, mut mb, mut ml, mut mr) = (8i32, 4i32, 6i32, 16i32);
        if self.equal_aspect {
            let (mw, _) = main.dim_in_pixel();
            let pw = f64::from(mw) - f64::from(y_area) - f64::from(ml + mr);
            let ph = f64::from(bh) - f64::from(x_area) - f64::from(mt + mb);
            let want = (x1 - x0) / (y1 - y0);
            if pw > 10.0 && ph > 10.0 {
                if pw / ph > want {
                    let extra = (pw - ph * want).max(0.0) as i32;
                    ml += extra / 2;
                    mr += extra - extra / 2;
                } else {
                    let extra = (ph - pw / want).max(0.0) as i32;
                    mt += extra / 2;
                    mb += extra - extra / 2;
                }
            }
        }
        let mut chart = ChartBuilder::on(&main)
            .margin_top(mt)
            .margin_bottom(mb)
            .margin_left(ml)
            .margin_right(mr)
            .x_label_area_size(x_area)
            .y_label_area_size(y_area)
            .build_cartesian_2d(x0..x1, y0..y1)?;
        configure_axes(&mut chart, &self.x_label, &self.y_label, 10, 8, &fx, &fy)?;

        // Cells: runs of equal colour along a row become one rectangle.
        let dx = (x1 - x0) / self.cols as f64;
        let dy = (y1 - y0) / self.rows as f64;
        let span = vhi - vlo;
        let color_of = |v: f64| {
            if v.is_nan() {
                NO_DATA
            } else {
                self.colormap.at((v - vlo) / span)
            }
        };
        let mut rects = Vec::new();
        for r in 0..self.rows {
            let yr = if self.row0_top { self.rows - 1 - r } else { r };
            let (ya, yb) = (y0 + yr as f64 * dy, y0 + (yr + 1) as f64 * dy);
            let row = &self.values[r * self.cols..(r + 1) * self.cols];
            let mut c = 0;
            while c < self.cols {
                let col = color_of(row[c]);
                let mut e = c + 1;
                while e < self.cols && color_of(row[e]) == col {
                    e += 1;
                }
                let (xa, xb) = (x0 + c as f64 * dx, x0 + e as f64 * dx);
                rects.push(Rectangle::new([(xa, ya), (xb, yb)], col.filled()));
                c = e;
            }
        }
        chart.draw_series(rects)?;

        // Overlays and points in pixel space.
        let xm = AxisMap::new(x0, x1, false);
        let ym = AxisMap::new(y0, y1, false);
        let plot = chart.plotting_area().strip_coord_spec();
        let base = plot.get_base_pixel();
        let dim = plot.dim_in_pixel();
        let local = |x: f64, y: f64| {
            let p = chart.backend_coord(&(x, y));
            (p.0 - base.0, p.1 - base.1)
        };
        let mut occupied = Vec::new();
        for (i, o) in self.overlays.iter().enumerate() {
            let color = self.overlay_color(i);
            for piece in clip_polyline(&o.points, &xm, &ym) {
                let pix: Vec<(i32, i32)> = piece.iter().map(|p| local(p.0, p.1)).collect();
                densify(&pix, &mut occupied);
                draw_halo_path(&plot, pix, color, o.width)?;
            }
            let marker = o.marker.unwrap_or_else(|| Marker::nth(i));
            for p in o.points.iter().filter(|p| visible(p.0, p.1, &xm, &ym)) {
                draw_marker(&plot, local(p.0, p.1), marker, 5, color, Some(contrasting(color)))?;
            }
        }
        let label_style = annotation_style();
        for (i, p) in self.points.iter().enumerate() {
            if !visible(p.x, p.y, &xm, &ym) {
                continue;
            }
            let color = p.color.unwrap_or_else(|| categorical(i + 1));
            let at = local(p.x, p.y);
            occupied.push(at);
            draw_marker(&plot, at, p.marker, 10, color, Some(contrasting(color)))?;
            draw_point_label(&plot, &p.label, (at.0 + 4, at.1), dim, &label_style)?;
        }
        let entries = self.legend_entries();
        if !entries.is_empty() {
            let size = legend_box_size(&plot, &entries)?;
            let at = best_corner(LegendPosition::Best, dim, size, &occupied);
            draw_legend_box(&plot, &entries, at)?;
        }
        // Frame.
        plot.draw(&Rectangle::new(
            [(0, 0), (dim.0 as i32 - 1, dim.1 as i32 - 1)],
            ShapeStyle { color: BLACK.to_rgba(), filled: false, stroke_width: 2 },
        ))?;

        // Colour bar aligned with the plotting area.
        let cb_base = cb.get_base_pixel();
        let (_, cbh) = cb.dim_in_pixel();
        let top = (base.1 - cb_base.1).max(0);
        let bottom = (cb_base.1 + cbh as i32 - (base.1 + dim.1 as i32)).max(0);
        let mut bar = ChartBuilder::on(&cb)
            .margin_top(top)
            .margin_left(24)
            .margin_right(8)
            .x_label_area_size(bottom)
            .right_y_label_area_size(cb_right)
            .build_cartesian_2d(0.0..1.0, vlo..vhi)?;
        bar.configure_mesh()
            .disable_x_mesh()
            .disable_y_mesh()
            .disable_x_axis()
            .y_labels(8)
            .y_label_formatter(&fc)
            .label_style(tick_style())
            .axis_style(BLACK.stroke_width(1))
            .bold_line_style(TRANSPARENT)
            .light_line_style(TRANSPARENT)
            .set_all_tick_mark_size(6)
            .draw()?;
        let steps = 256;
        bar.draw_series((0..steps).map(|k| {
            let a = vlo + span * f64::from(k) / f64::from(steps);
            let b = vlo + span * f64::from(k + 1) / f64::from(steps);
            let t = (f64::from(k) + 0.5) / f64::from(steps);
            Rectangle::new([(0.0, a), (1.0, b)], self.colormap.at(t).filled())
        }))?;
        bar.draw_series(std::iter::once(PathElement::new(
            vec![(0.0, vlo), (0.0, vhi), (1.0, vhi), (1.0, vlo), (0.0, vlo)],
            BLACK.stroke_width(1),
        )))?;
        // Colour-bar label, reading bottom to top like the y axis label.
        if !self.colorbar_label.is_empty() {
            let s = axis_label_style().transform(FontTransform::Rotate270).pos(Pos::new(HPos::Center, VPos::Center));
            let x = 24 + cb_bar + cb_ticks as i32 + cb_desc as i32 / 2;
            let y = base.1 - cb_base.1 + dim.1 as i32 / 2;
            draw_text(&cb, &self.colorbar_label, &s, (x, y))?;
        }
        if has_nan {
            let y = base.1 - cb_base.1 + dim.1 as i32 + (AXIS_LABEL_PX * 0.9) as i32;
            cb.draw(&Rectangle::new([(24, y), (24 + cb_bar, y + 22)], NO_DATA.filled()))?;
            cb.draw(&Rectangle::new(
                [(24, y), (24 + cb_bar, y + 22)],
                ShapeStyle { color: BLACK.to_rgba(), filled: false, stroke_width: 1 },
            ))?;
            let s = tick_style().pos(Pos::new(HPos::Left, VPos::Center));
            draw_text(&cb, "no data", &s, (24 + cb_bar + 8, y + 11))?;
        }
        Ok(())
    }
}

impl Figure for HeatMap {
    fn size(&self) -> (u32, u32) {
        self.size
    }
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), DrawError> {
        self.draw_map(area)
    }
}

impl_save!(HeatMap);
