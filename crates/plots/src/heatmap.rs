//! Heat maps of gridded values with a colour bar and optional overlays.

use plotters::coord::Shift;
use plotters::element::Rectangle;
use plotters::prelude::{DrawingArea, DrawingBackend};
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::{Color, FontTransform, RGBColor, ShapeStyle};

use crate::axis::{
    draw_axes, draw_frame_lines, fitting_ticks, linear_values, x_axis_height, y_desc_width, y_ticks_width, AxesStyle,
    Frame, TickRule, Ticks, TICK_LEN,
};
use crate::backend::{active, draw_image, Kind, ScaledImage};
use crate::common::{
    best_corner, clip_polyline, densify, draw_halo_path, draw_legend_box, draw_marker, draw_placed_label, draw_text,
    finite_range, fixed_or, fmt_tick, label_box_size, legend_box_size, padded, split_title, title_height, visible,
    AxisMap, DResult, Dash, LegendEntry, LegendPosition, Marker,
};
use crate::fonts::{annotation_style, axis_label_style, text_size, tick_style, title_style, AXIS_LABEL_PX};
use crate::labels::{place_labels, Bx, LabelReq};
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

/// Cell edges for cells centred at `c` (in order): midpoints between
/// neighbours, and half a neighbour gap beyond the first and last centre
/// (±0.5 for a single cell).
pub(crate) fn edges_from_centers(c: &[f64]) -> Vec<f64> {
    match c.len() {
        0 => Vec::new(),
        1 => vec![c[0] - 0.5, c[0] + 0.5],
        n => {
            let mut e = Vec::with_capacity(n + 1);
            e.push(c[0] - (c[1] - c[0]) / 2.0);
            e.extend(c.windows(2).map(|w| (w[0] + w[1]) / 2.0));
            e.push(c[n - 1] + (c[n - 1] - c[n - 2]) / 2.0);
            e
        }
    }
}

/// Index of the cell whose edges (monotonic, either direction) contain `v`.
fn cell_of(edges: &[f64], v: f64) -> Option<usize> {
    let n = edges.len().checked_sub(1)?;
    let asc = edges[n] >= edges[0];
    // Count edges at or before v along the direction of the edges.
    let k = if asc { edges.partition_point(|&e| e <= v) } else { edges.partition_point(|&e| e >= v) };
    (1..=n).contains(&k).then(|| k - 1)
}

/// A heat map of a rows × cols grid of values (row-major) over x/y extents
/// in data units, with labelled axes and a colour bar on the right.
///
/// Row 0 is at the bottom (`y_min`) unless [`HeatMap::rows_top_down`] is set;
/// column 0 is at the left (`x_min`). With [`HeatMap::x_centers`] /
/// [`HeatMap::y_centers`] the cells sit at their true (possibly
/// non-uniform) values: each cell spans the midpoints to its neighbours and
/// the axis is ticked at the sampled values only. NaN cells are drawn light
/// grey ("no data" swatch under the colour bar). In SVG a dense grid is
/// embedded as one PNG image (pixel-exact cells) instead of a rectangle per
/// cell, so a 128 × 128 map stays well under 1 MB.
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
    x_centers: Option<Vec<f64>>,
    y_centers: Option<Vec<f64>>,
    x_rule: Option<TickRule>,
    y_rule: Option<TickRule>,
    title: String,
    x_label: String,
    y_label: String,
    colorbar_label: String,
    colormap: ColorMap,
    range: Option<(f64, f64)>,
    overlays: Vec<Overlay>,
    points: Vec<LabelledPoint>,
    equal_aspect: bool,
    fit_canvas: bool,
    row0_top: bool,
    size: (u32, u32),
}

/// Where everything of a heat map goes (pixels of the area below the title).
struct Layout {
    title_h: i32,
    frame: Frame,
    xt: Ticks,
    yt: Ticks,
    cb_ticks: Ticks,
    cb_tick_w: i32,
    cb_desc: i32,
    main_w: i32,
}

/// A run of equal-coloured cells: pixel corners and colour.
type CellRect = ((i32, i32), (i32, i32), RGBColor);

const CB_GAP: i32 = 24;
const CB_BAR: i32 = 34;
/// Above this many rectangles an SVG heat map is embedded as an image.
const SVG_RECT_LIMIT: usize = 1500;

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
            x_centers: None,
            y_centers: None,
            x_rule: None,
            y_rule: None,
            title: String::new(),
            x_label: String::new(),
            y_label: String::new(),
            colorbar_label: String::new(),
            colormap: ColorMap::Viridis,
            range: None,
            overlays: Vec::new(),
            points: Vec::new(),
            equal_aspect: false,
            fit_canvas: true,
            row0_top: false,
            size: DEFAULT_SIZE,
        }
    }

    /// Title.
    pub fn title(mut self, title: impl Into<String>) -> Self {
        self.title = title.into();
        self
    }

    /// Outer edges of a uniform grid in data units: column 0 starts at
    /// `x_min`, the last column ends at `x_max` (likewise rows and y).
    pub fn extent(mut self, x_min: f64, x_max: f64, y_min: f64, y_max: f64) -> Self {
        self.x_extent = (x_min, x_max);
        self.y_extent = (y_min, y_max);
        self
    }

    /// Extent of a uniform grid given by the centres of the first and last
    /// cells; the edges are half a cell further out. For sampled values
    /// that are not evenly spaced use [`HeatMap::x_centers`] and
    /// [`HeatMap::y_centers`] instead.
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

    /// The x value of each column (one per column, strictly increasing or
    /// decreasing), e.g. the sampled offsets 0, 1, …, 24, 30, 36. Each
    /// cell spans the midpoints to its neighbours, so the axis is true to
    /// the values, and x ticks are put at these values only (labels thinned
    /// where they would touch). Overrides [`HeatMap::extent`] for x.
    pub fn x_centers(mut self, centers: &[f64]) -> Self {
        self.x_centers = Some(centers.to_vec());
        self
    }

    /// The y value of each row, in row order (row 0 first), like
    /// [`HeatMap::x_centers`]; e.g. the sampled INS sigmas. Overrides
    /// [`HeatMap::extent`] and [`HeatMap::rows_top_down`] for y.
    pub fn y_centers(mut self, centers: &[f64]) -> Self {
        self.y_centers = Some(centers.to_vec());
        self
    }

    /// Put x ticks exactly at `values` (default: at the column centres when
    /// [`HeatMap::x_centers`] is given, else about ten nice values).
    pub fn x_ticks_at(mut self, values: &[f64]) -> Self {
        self.x_rule = Some(TickRule::At(values.to_vec()));
        self
    }

    /// Put y ticks exactly at `values`.
    pub fn y_ticks_at(mut self, values: &[f64]) -> Self {
        self.y_rule = Some(TickRule::At(values.to_vec()));
        self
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
    /// The canvas then shrinks to the map instead of leaving blank bands
    /// (see [`HeatMap::fit_canvas`]).
    pub fn equal_aspect(mut self, on: bool) -> Self {
        self.equal_aspect = on;
        self
    }

    /// With [`HeatMap::equal_aspect`], shrink the canvas width or height so
    /// the map fills it (default true); `false` keeps the requested size
    /// and centres the map with blank margins.
    pub fn fit_canvas(mut self, on: bool) -> Self {
        self.fit_canvas = on;
        self
    }

    /// Put row 0 at the top (`y_max`) instead of the bottom.
    pub fn rows_top_down(mut self, on: bool) -> Self {
        self.row0_top = on;
        self
    }

    /// Output size in pixels (default 1200 × 800); with equal aspect the
    /// most the figure may take (see [`HeatMap::fit_canvas`]).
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

    /// Column edges (cols + 1, in column order).
    pub(crate) fn x_edges(&self) -> Vec<f64> {
        match &self.x_centers {
            Some(c) => edges_from_centers(c),
            None => {
                let (a, b) = self.x_extent;
                (0..=self.cols).map(|i| a + (b - a) * i as f64 / self.cols as f64).collect()
            }
        }
    }

    /// Row edges (rows + 1, in row order).
    pub(crate) fn y_edges(&self) -> Vec<f64> {
        match &self.y_centers {
            Some(c) => edges_from_centers(c),
            None => {
                let (a, b) = self.y_extent;
                let n = self.rows as f64;
                (0..=self.rows)
                    .map(|i| if self.row0_top { b - (b - a) * i as f64 / n } else { a + (b - a) * i as f64 / n })
                    .collect()
            }
        }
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
        if (self.x_centers.is_none() && !ok(self.x_extent)) || (self.y_centers.is_none() && !ok(self.y_extent)) {
            return Err(DrawError::InvalidData(format!(
                "extent x {:?}, y {:?} must be finite with min < max",
                self.x_extent, self.y_extent
            )));
        }
        for (axis, c, n) in [("x", &self.x_centers, self.cols), ("y", &self.y_centers, self.rows)] {
            let Some(c) = c else { continue };
            if c.len() != n {
                return Err(DrawError::InvalidData(format!("{} {axis} centres for {n} cells", c.len())));
            }
            let monotonic = c.windows(2).all(|w| w[1] > w[0]) || c.windows(2).all(|w| w[1] < w[0]);
            if c.iter().any(|v| !v.is_finite()) || !monotonic {
                return Err(DrawError::InvalidData(format!(
                    "{axis} centres must be finite and strictly increasing or decreasing: {c:?}"
                )));
            }
        }
        Ok(())
    }

    fn axis_ranges(&self) -> ((f64, f64), (f64, f64)) {
        let r = |e: Vec<f64>| {
            let lo = e.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = e.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            if lo < hi {
                (lo, hi)
            } else {
                (lo - 0.5, lo + 0.5)
            }
        };
        (r(self.x_edges()), r(self.y_edges()))
    }

    fn rules(&self) -> (TickRule, TickRule) {
        let x = self.x_rule.clone().unwrap_or_else(|| match &self.x_centers {
            Some(c) => TickRule::At(c.clone()),
            None => TickRule::Auto(10),
        });
        let y = self.y_rule.clone().unwrap_or_else(|| match &self.y_centers {
            Some(c) => TickRule::At(c.clone()),
            None => TickRule::Auto(8),
        });
        (x, y)
    }

    /// Layout on a canvas; with `fit`, also the canvas shrunk to the map.
    fn layout(&self, canvas: (u32, u32), fit: bool) -> (Layout, (u32, u32)) {
        let (cw, ch) = (canvas.0 as i32, canvas.1 as i32);
        let title_h = title_height(&self.title, canvas.0, &title_style());
        let bh = ch - title_h;
        let ts = tick_style();
        let (vlo, vhi) = self.color_range();
        let (cb_vals, cd) = linear_values(vlo, vhi, 8);
        let cb_ticks = Ticks {
            major: cb_vals.into_iter().map(|v| crate::axis::Tick { v, label: fmt_tick(v, cd) }).collect(),
            minor: Vec::new(),
        };
        let cb_tick_w = cb_ticks.major.iter().map(|t| text_size(&t.label, &ts).0).max().unwrap_or(0) + TICK_LEN + 9;
        let cb_desc = if self.colorbar_label.is_empty() { 0 } else { (AXIS_LABEL_PX * 1.5) as i32 };
        let no_data_w = if self.values.iter().any(|v| v.is_nan()) { text_size("no data", &ts).0 + 8 } else { 0 };
        let cb_w = CB_GAP + CB_BAR + (cb_tick_w + cb_desc).max(no_data_w) + 8;
        let main_w = cw - cb_w;
        let has_xd = !self.x_label.is_empty();
        let has_yd = !self.y_label.is_empty();
        let ((x0, x1), (y0, y1)) = self.axis_ranges();
        let (xr, yr) = self.rules();
        let (mut top, mut bottom) = (8, (bh - 4 - x_axis_height(has_xd)).max(30));
        let label_h = f64::from(text_size("0", &ts).1);
        let yt = fitting_ticks(y0, y1, false, &yr, f64::from(bottom - top), |_| label_h);
        let mut left = 6 + y_desc_width(has_yd) + y_ticks_width(&yt);
        let mut right = (main_w - 16).max(left + 30);
        let mut fitted = canvas;
        if self.equal_aspect {
            let (pw, ph) = (f64::from(right - left), f64::from(bottom - top));
            let want = (x1 - x0) / (y1 - y0);
            if pw / ph > want {
                let extra = (pw - ph * want).max(0.0) as i32;
                if fit {
                    fitted.0 = (cw - extra).max(50) as u32;
                    right -= extra;
                } else {
                    left += extra / 2;
                    right -= extra - extra / 2;
                }
            } else {
                let extra = (ph - pw / want).max(0.0) as i32;
                if fit {
                    fitted.1 = (ch - extra).max(50) as u32;
                    bottom -= extra;
                } else {
                    top += extra / 2;
                    bottom -= extra - extra / 2;
                }
            }
        }
        let xt = fitting_ticks(x0, x1, false, &xr, f64::from(right - left), |s| f64::from(text_size(s, &ts).0));
        let yt = if bottom - top == (bh - 4 - x_axis_height(has_xd)).max(30) - 8 {
            yt
        } else {
            fitting_ticks(y0, y1, false, &yr, f64::from(bottom - top), |_| label_h)
        };
        let frame = Frame { left, top, right, bottom, x: AxisMap::new(x0, x1, false), y: AxisMap::new(y0, y1, false) };
        let main_w = if fit && fitted.0 != canvas.0 { main_w - (canvas.0 - fitted.0) as i32 } else { main_w };
        (Layout { title_h, frame, xt, yt, cb_ticks, cb_tick_w, cb_desc, main_w }, fitted)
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
                o.label.as_ref().map(|l| {
                    let mut e = LegendEntry::line(l.clone(), self.overlay_color(i), Dash::Solid, o.width);
                    e.halo = true;
                    e.marker = o.marker.unwrap_or_else(|| Marker::nth(i));
                    e.marker_r = 5;
                    e
                })
            })
            .collect()
    }

    fn color_of(&self, v: f64, vlo: f64, span: f64) -> RGBColor {
        if v.is_nan() {
            NO_DATA
        } else {
            self.colormap.at((v - vlo) / span)
        }
    }

    fn draw_cells<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>, f: &Frame) -> DResult {
        let (vlo, vhi) = self.color_range();
        let span = vhi - vlo;
        let xe: Vec<f64> = self.x_edges().iter().map(|&x| f.pxf(x, 0.0).0).collect();
        let ye: Vec<f64> = self.y_edges().iter().map(|&y| f.pxf(0.0, y).1).collect();
        // Runs of equal colour along a row become one rectangle.
        let mut rects: Vec<CellRect> = Vec::new();
        for r in 0..self.rows {
            let (ya, yb) = (ye[r].min(ye[r + 1]).round() as i32, ye[r].max(ye[r + 1]).round() as i32);
            let row = &self.values[r * self.cols..(r + 1) * self.cols];
            let mut c = 0;
            while c < self.cols {
                let col = self.color_of(row[c], vlo, span);
                let mut e = c + 1;
                while e < self.cols && self.color_of(row[e], vlo, span) == col {
                    e += 1;
                }
                let (xa, xb) = (xe[c].min(xe[e]).round() as i32, xe[c].max(xe[e]).round() as i32);
                rects.push(((xa, ya), (xb, yb), col));
                c = e;
            }
        }
        if active() == Some(Kind::Svg) && rects.len() > SVG_RECT_LIMIT {
            let (pw, ph) = (f.width().max(1) as usize, f.height().max(1) as usize);
            let iw = if self.x_centers.is_none() { self.cols * (pw / self.cols).max(1) } else { pw };
            let ih = if self.y_centers.is_none() { self.rows * (ph / self.rows).max(1) } else { ph };
            let (xedges, yedges) = (self.x_edges(), self.y_edges());
            let ((x0, x1), (y0, y1)) = self.axis_ranges();
            let cols: Vec<Option<usize>> =
                (0..iw).map(|i| cell_of(&xedges, x0 + (x1 - x0) * (i as f64 + 0.5) / iw as f64)).collect();
            let rows: Vec<Option<usize>> =
                (0..ih).map(|j| cell_of(&yedges, y1 - (y1 - y0) * (j as f64 + 0.5) / ih as f64)).collect();
            let mut rgb = Vec::with_capacity(iw * ih * 3);
            for r in &rows {
                for c in &cols {
                    let col = match (r, c) {
                        (Some(r), Some(c)) => self.color_of(self.values[r * self.cols + c], vlo, span),
                        _ => WHITE,
                    };
                    rgb.extend_from_slice(&[col.0, col.1, col.2]);
                }
            }
            let base = area.get_base_pixel();
            let image = ScaledImage {
                width: iw as u32,
                height: ih as u32,
                rgb,
                at: (base.0 + f.left, base.1 + f.top),
                size: (f.width() as u32, f.height() as u32),
            };
            if draw_image(area, image)? {
                return Ok(());
            }
        }
        for (a, b, col) in rects {
            area.draw(&Rectangle::new([a, b], col.filled()))?;
        }
        Ok(())
    }

    fn draw_colorbar<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>, l: &Layout) -> DResult {
        let f = &l.frame;
        let (vlo, vhi) = self.color_range();
        let span = vhi - vlo;
        let x0 = l.main_w + CB_GAP;
        let x1 = x0 + CB_BAR;
        let (top, bottom) = (f.top, f.bottom);
        let h = (bottom - top).max(1);
        let steps = 256;
        let mut drawn = false;
        if active() == Some(Kind::Svg) {
            let rgb: Vec<u8> = (0..steps)
                .flat_map(|k| {
                    let c = self.colormap.at(1.0 - (f64::from(k) + 0.5) / f64::from(steps));
                    [c.0, c.1, c.2]
                })
                .collect();
            let base = area.get_base_pixel();
            let image = ScaledImage {
                width: 1,
                height: steps as u32,
                rgb,
                at: (base.0 + x0, base.1 + top),
                size: (CB_BAR as u32, h as u32),
            };
            drawn = draw_image(area, image)?;
        }
        if !drawn {
            for k in 0..steps {
                let ya = bottom - (f64::from(h) * f64::from(k + 1) / f64::from(steps)).round() as i32;
                let yb = bottom - (f64::from(h) * f64::from(k) / f64::from(steps)).round() as i32;
                let t = (f64::from(k) + 0.5) / f64::from(steps);
                area.draw(&Rectangle::new([(x0, ya), (x1, yb)], self.colormap.at(t).filled()))?;
            }
        }
        area.draw(&Rectangle::new(
            [(x0, top), (x1, bottom)],
            ShapeStyle { color: BLACK.to_rgba(), filled: false, stroke_width: 1 },
        ))?;
        let ts = tick_style().pos(Pos::new(HPos::Left, VPos::Center));
        for t in &l.cb_ticks.major {
            let y = bottom - ((t.v - vlo) / span * f64::from(h)).round() as i32;
            area.draw(&plotters::element::PathElement::new(vec![(x1, y), (x1 + TICK_LEN, y)], BLACK.stroke_width(1)))?;
            draw_text(area, &t.label, &ts, (x1 + TICK_LEN + 5, y))?;
        }
        if !self.colorbar_label.is_empty() {
            let s = axis_label_style().transform(FontTransform::Rotate270).pos(Pos::new(HPos::Center, VPos::Center));
            let x = x1 + l.cb_tick_w + l.cb_desc / 2;
            draw_text(area, &self.colorbar_label, &s, (x, (top + bottom) / 2))?;
        }
        if self.values.iter().any(|v| v.is_nan()) {
            let y = bottom + (AXIS_LABEL_PX * 0.9) as i32;
            area.draw(&Rectangle::new([(x0, y), (x1, y + 22)], NO_DATA.filled()))?;
            area.draw(&Rectangle::new(
                [(x0, y), (x1, y + 22)],
                ShapeStyle { color: BLACK.to_rgba(), filled: false, stroke_width: 1 },
            ))?;
            let s = tick_style().pos(Pos::new(HPos::Left, VPos::Center));
            draw_text(area, "no data", &s, (x1 + 8, y + 11))?;
        }
        Ok(())
    }

    pub(crate) fn draw_map<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> DResult {
        self.validate()?;
        let (l, _) = self.layout(area.dim_in_pixel(), false);
        let body = split_title(area, &self.title, &title_style())?;
        debug_assert_eq!(body.dim_in_pixel().1 as i32, area.dim_in_pixel().1 as i32 - l.title_h);
        let f = l.frame;
        let style = AxesStyle { x_desc: &self.x_label, y_desc: &self.y_label, grid: false, y_labels: true };
        draw_axes(&body, &f, &l.xt, &l.yt, style)?;
        self.draw_cells(&body, &f)?;

        // Overlays and points in plot-local pixels.
        let (bw, bh) = body.dim_in_pixel();
        let plot = body.margin(f.top, bh as i32 - f.bottom, f.left, bw as i32 - f.right);
        let dim = plot.dim_in_pixel();
        let local = |x: f64, y: f64| {
            let p = f.px(x, y);
            (p.0 - f.left, p.1 - f.top)
        };
        let mut occupied = Vec::new();
        let mut marker_boxes: Vec<Bx> = Vec::new();
        for (i, o) in self.overlays.iter().enumerate() {
            let color = self.overlay_color(i);
            for piece in clip_polyline(&o.points, &f.x, &f.y) {
                let pix: Vec<(i32, i32)> = piece.iter().map(|p| local(p.0, p.1)).collect();
                densify(&pix, &mut occupied);
                draw_halo_path(&plot, pix, color, o.width)?;
            }
            let marker = o.marker.unwrap_or_else(|| Marker::nth(i));
            for p in o.points.iter().filter(|p| visible(p.0, p.1, &f.x, &f.y)) {
                let c = local(p.0, p.1);
                draw_marker(&plot, c, marker, 5, color, Some(contrasting(color)))?;
                if marker != Marker::None {
                    marker_boxes.push(Bx::around((f64::from(c.0), f64::from(c.1)), 7.0));
                }
            }
        }
        let label_style = annotation_style();
        let mut reqs = Vec::new();
        let mut texts = Vec::new();
        for (i, p) in self.points.iter().enumerate() {
            if !visible(p.x, p.y, &f.x, &f.y) {
                continue;
            }
            let color = p.color.unwrap_or_else(|| categorical(i + 1));
            let at = local(p.x, p.y);
            occupied.push(at);
            draw_marker(&plot, at, p.marker, 10, color, Some(contrasting(color)))?;
            marker_boxes.push(Bx::around((f64::from(at.0), f64::from(at.1)), 13.0));
            if !p.label.is_empty() {
                reqs.push(LabelReq {
                    at: (f64::from(at.0), f64::from(at.1)),
                    radius: 12.0,
                    size: label_box_size(&p.label, &label_style),
                });
                texts.push((p.label.clone(), at));
            }
        }
        let soft: Vec<(f64, f64)> = occupied.iter().map(|p| (f64::from(p.0), f64::from(p.1))).collect();
        let placed = place_labels(&reqs, &marker_boxes, &soft, (f64::from(dim.0), f64::from(dim.1)));
        for (p, (text, at)) in placed.iter().zip(&texts) {
            draw_placed_label(&plot, text, p, *at, &label_style)?;
            occupied.push((p.bx.l as i32, p.bx.t as i32));
            occupied.push((p.bx.r as i32, p.bx.b as i32));
            occupied.push((p.bx.l as i32, p.bx.b as i32));
            occupied.push((p.bx.r as i32, p.bx.t as i32));
        }
        let entries = self.legend_entries();
        if !entries.is_empty() {
            let size = legend_box_size(&plot, &entries)?;
            let at = best_corner(LegendPosition::Best, dim, size, &occupied);
            draw_legend_box(&plot, &entries, at)?;
        }
        draw_frame_lines(&body, &f, true)?;
        self.draw_colorbar(&body, &l)?;
        Ok(())
    }
}

impl Figure for HeatMap {
    fn size(&self) -> (u32, u32) {
        if self.equal_aspect && self.fit_canvas && self.validate().is_ok() {
            self.layout(self.size, true).1
        } else {
            self.size
        }
    }
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), DrawError> {
        self.draw_map(area)
    }
}

impl_save!(HeatMap);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cell_edges_sit_at_midpoints_of_non_uniform_centres() {
        let offsets: Vec<f64> = (0..=24).chain([30, 36]).map(f64::from).collect();
        let e = edges_from_centers(&offsets);
        assert_eq!(e.len(), offsets.len() + 1);
        assert_eq!(e[0], -0.5);
        assert_eq!(e[1], 0.5);
        assert_eq!(e[25], 27.0, "between 24 and 30");
        assert_eq!(e[26], 33.0, "between 30 and 36");
        assert_eq!(e[27], 39.0);
        let map = HeatMap::new(3, offsets.len(), vec![0.5; 3 * offsets.len()])
            .x_centers(&offsets)
            .y_centers(&[3.0, 6.0, 12.0]);
        assert_eq!(map.y_edges(), vec![1.5, 4.5, 9.0, 15.0]);
        assert_eq!(map.axis_ranges(), ((-0.5, 39.0), (1.5, 15.0)));
        // Ticks only at the sampled values.
        let (l, _) = map.layout((1200, 800), false);
        let ys: Vec<f64> = l.yt.major.iter().map(|t| t.v).collect();
        assert_eq!(ys, vec![3.0, 6.0, 12.0]);
        assert!(l.xt.major.iter().all(|t| offsets.contains(&t.v)));
        assert_eq!(l.xt.major.len(), offsets.len());
        // The 30 cell is drawn over 27..33 at its true place.
        assert_eq!(cell_of(&e, 29.0), Some(25));
        assert_eq!(cell_of(&e, 35.9), Some(26));
        assert_eq!(cell_of(&e, 39.5), None);
        assert_eq!(cell_of(&[3.0, 2.0, 1.0], 1.5), Some(1));
    }

    #[test]
    fn equal_aspect_maps_shrink_the_canvas_not_the_map() {
        // A wide strip, as the walker's observed cells are.
        let map = HeatMap::new(10, 60, vec![1.0; 600]).extent(0.0, 360.0, 0.0, 60.0).equal_aspect(true).size(1100, 900);
        let (w, h) = Figure::size(&map);
        assert_eq!(w, 1100);
        assert!(h < 500, "canvas height {h}");
        let (l, _) = map.layout((w, h), false);
        let f = l.frame;
        let ratio = f64::from(f.width()) / f64::from(f.height());
        assert!((ratio - 6.0).abs() < 0.2, "aspect {ratio}");
        // Nothing to fit without equal aspect or with fit_canvas(false).
        assert_eq!(Figure::size(&map.clone().fit_canvas(false)), (1100, 900));
    }
}
