//! Several [`LineChart`]s (or [`HeatMap`]s) as panels of one figure with a
//! shared legend.

use plotters::coord::Shift;
use plotters::prelude::{DrawingArea, DrawingBackend};

use crate::axis::y_desc_width;
use crate::common::{
    finite_range, legend_rows, split_title, title_height, DResult, Dash, LegendEntry, LegendPosition, Marker,
};
use crate::fonts::{panel_title_style, title_style};
use crate::heatmap::HeatMap;
use crate::line_chart::LineChart;
use crate::output::{impl_save, DrawError, Figure};
use crate::palette::{categorical, CONTEXT};
use plotters::style::RGBColor;

/// A grid of [`LineChart`] panels (e.g. one per σ) with one title and one
/// legend below all panels.
///
/// Series with the same name get the same colour and marker in every panel
/// (unless a series fixes its own, e.g. with [`crate::Series::category`]),
/// so the shared legend applies to all. Each panel's own title is drawn as
/// its sub-title; per-panel legends are suppressed. With shared axes the
/// panels get one range and aligned frames, and inner panels leave out the
/// repeated y tick labels and x descriptions.
///
/// ```no_run
/// use driftlock_plots::{LineChart, PanelGrid, Series};
/// let panels = [0.5, 1.0, 2.0].map(|s| {
///     LineChart::new(format!("σ = {s} in"))
///         .x_label("iteration").y_label("error (in)")
///         .series(Series::line("NM", vec![(0.0, s), (10.0, 0.1)]))
/// });
/// PanelGrid::new("Convergence", 3).panels(panels).share_x(true).share_y(true).save("conv.png")?;
/// # Ok::<(), driftlock_plots::PlotError>(())
/// ```
#[derive(Debug, Clone)]
pub struct PanelGrid {
    title: String,
    cols: usize,
    panels: Vec<LineChart>,
    maps: Vec<HeatMap>,
    share_x: bool,
    share_y: bool,
    legend: bool,
    context_label: String,
    size: Option<(u32, u32)>,
}

impl PanelGrid {
    /// An empty grid with `cols` panels per row (rows follow from the number
    /// of panels).
    pub fn new(title: impl Into<String>, cols: usize) -> Self {
        PanelGrid {
            title: title.into(),
            cols: cols.max(1),
            panels: Vec::new(),
            maps: Vec::new(),
            share_x: false,
            share_y: false,
            legend: true,
            context_label: "others".to_string(),
            size: None,
        }
    }

    /// Small multiples of `chart`: one panel per series, titled with the
    /// series name, the series drawn in its colour (with its band, error
    /// bars and markers) over all the others as thin grey context lines;
    /// shared x and y axes; the chart's reference lines in every panel.
    /// For more than about five series, whose bands would merge on one
    /// chart. Name the grey lines in the legend with
    /// [`PanelGrid::context_label`].
    pub fn small_multiples(title: impl Into<String>, chart: &LineChart, cols: usize) -> Self {
        let n = chart.series_list().len();
        PanelGrid::new(title, cols).panels((0..n).map(|i| chart.small_multiple(i))).share_x(true).share_y(true)
    }

    /// Legend name of the grey context lines of small multiples (default
    /// "others"; e.g. "other estimators").
    pub fn context_label(mut self, label: impl Into<String>) -> Self {
        self.context_label = label.into();
        self
    }

    /// Add a panel.
    pub fn panel(mut self, chart: LineChart) -> Self {
        self.panels.push(chart);
        self
    }

    /// Add a heat-map panel (each with its own axes, colour bar and title;
    /// drawn after the line-chart panels, in the order added).
    ///
    /// ```no_run
    /// use driftlock_plots::{HeatMap, PanelGrid};
    /// let maps = [1, 2].map(|k| HeatMap::new(2, 2, vec![0.0, 1.0, 2.0, k as f64]).title(format!("frame {k}")));
    /// PanelGrid::new("Posterior", 2).heat_map(maps[0].clone()).heat_map(maps[1].clone()).save("post.png")?;
    /// # Ok::<(), driftlock_plots::PlotError>(())
    /// ```
    pub fn heat_map(mut self, map: HeatMap) -> Self {
        self.maps.push(map);
        self
    }

    /// Add several panels.
    pub fn panels(mut self, charts: impl IntoIterator<Item = LineChart>) -> Self {
        self.panels.extend(charts);
        self
    }

    /// Use one x range for all panels (the union of their ranges; a panel's
    /// fixed x range counts as its range), frames aligned by column and x
    /// descriptions only on the bottom row.
    pub fn share_x(mut self, on: bool) -> Self {
        self.share_x = on;
        self
    }

    /// Use one y range for all panels (the union of their ranges; a panel's
    /// fixed y range counts as its range), y tick labels and description
    /// only on the first column.
    pub fn share_y(mut self, on: bool) -> Self {
        self.share_y = on;
        self
    }

    /// Draw the shared legend below the panels (default true).
    pub fn legend(mut self, on: bool) -> Self {
        self.legend = on;
        self
    }

    /// Output size in pixels (default: at least 1200 × 800, growing with
    /// the grid: 460 px per column, 380 px per row).
    pub fn size(mut self, width: u32, height: u32) -> Self {
        self.size = Some((width, height));
        self
    }

    fn count(&self) -> usize {
        self.panels.len() + self.maps.len()
    }

    pub(crate) fn rows(&self) -> usize {
        self.count().div_ceil(self.cols).max(1)
    }

    pub(crate) fn grid_cols(&self) -> usize {
        self.cols.min(self.count().max(1))
    }

    /// Panels with consistent colours per series name, shared ranges and
    /// inner-panel settings; and the shared legend.
    fn prepared(&self, cell: (u32, u32)) -> (Vec<LineChart>, Vec<LegendEntry>) {
        let mut names: Vec<String> = Vec::new();
        for p in &self.panels {
            for s in p.series_list() {
                if !names.iter().any(|n| n == s.name()) {
                    names.push(s.name().to_string());
                }
            }
        }
        let style_for = |name: &str| -> (RGBColor, Marker) {
            let i = names.iter().position(|n| n == name).unwrap_or(0);
            (categorical(i), Marker::nth(i))
        };
        let union = |log: bool, r: &dyn Fn(&LineChart) -> (f64, f64)| {
            let ranges: Vec<(f64, f64)> = self.panels.iter().map(r).collect();
            finite_range(ranges.iter().flat_map(|r| [r.0, r.1]), log)
        };
        let shared_x =
            if self.share_x { union(self.panels.iter().any(LineChart::x_log), &|p| p.ranges().0) } else { None };
        let shared_y =
            if self.share_y { union(self.panels.iter().any(LineChart::y_log), &|p| p.ranges().1) } else { None };
        let cols = self.grid_cols();
        let n = self.panels.len();
        let mut legend: Vec<LegendEntry> = Vec::new();
        let mut panels: Vec<LineChart> = self
            .panels
            .iter()
            .map(|p| {
                let mut p = p.clone();
                p.set_series_colors(|_, s| style_for(s.name()));
                p.set_legend(LegendPosition::Hidden);
                if let Some(r) = shared_x {
                    p.set_x_range(r);
                }
                if let Some(r) = shared_y {
                    p.set_y_range(r);
                }
                for e in p.legend_entries() {
                    if !legend.iter().any(|l| l.label == e.label) {
                        legend.push(e);
                    }
                }
                p
            })
            .collect();
        if panels.iter().any(LineChart::has_context) {
            legend.insert(0, LegendEntry::line(self.context_label.clone(), CONTEXT, Dash::Solid, 2));
        }
        // Inner panels and aligned frames.
        for (k, p) in panels.iter_mut().enumerate() {
            let (r, c) = (k / cols, k % cols);
            let y_labels = !(self.share_y && c > 0);
            let has_below = k + cols < n;
            let x_desc = !(self.share_x && has_below);
            // A row keeps room for the description if any of its panels draws it.
            let row_draws = (r * cols..((r + 1) * cols).min(n)).any(|j| j + cols >= n);
            p.set_inner(y_labels, x_desc, self.share_x && row_draws, None);
        }
        if self.share_x || self.share_y {
            // One left edge per column: the widest y axis of that column.
            let ts = panel_title_style();
            for c in 0..cols {
                let idx: Vec<usize> = (c..n).step_by(cols).collect();
                let widest = idx
                    .iter()
                    .map(|&k| {
                        let th = title_height(panels[k].title(), cell.0, &ts);
                        let has_yd = !panels[k].y_label_text().is_empty() && (c == 0 || !self.share_y);
                        panels[k].y_axis_width((cell.0, cell.1.saturating_sub(th as u32))) - 6 - y_desc_width(has_yd)
                    })
                    .max()
                    .unwrap_or(0);
                for &k in &idx {
                    let (y_labels, x_desc, reserve) = panels[k].inner_flags();
                    panels[k].set_inner(y_labels, x_desc, reserve, Some(widest));
                }
            }
        }
        (panels, legend)
    }
}

impl Figure for PanelGrid {
    fn size(&self) -> (u32, u32) {
        self.size.unwrap_or_else(|| {
            let cols = self.grid_cols() as u32;
            let rows = self.rows() as u32;
            ((460 * cols).max(1200), (380 * rows + 150).max(800))
        })
    }

    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), DrawError> {
        draw_grid(self, area)
    }
}

fn draw_grid<DB: DrawingBackend>(grid: &PanelGrid, area: &DrawingArea<DB, Shift>) -> DResult {
    let mut body = split_title(area, &grid.title, &title_style())?;
    let cols = grid.grid_cols();
    let (_, legend) = grid.prepared((1, 1));
    if grid.legend && !legend.is_empty() {
        let h = legend_rows(&body, &legend, false)?;
        let (_, bh) = body.dim_in_pixel();
        let (top, bottom) = body.split_vertically(bh as i32 - h - 8);
        legend_rows(&bottom, &legend, true)?;
        body = top;
    }
    let cells = body.split_evenly((grid.rows(), cols));
    let cell_dim = cells.first().map_or((1, 1), |c| {
        let (w, h) = c.dim_in_pixel();
        (w.saturating_sub(10), h.saturating_sub(6))
    });
    let (panels, _) = grid.prepared(cell_dim);
    for (panel, cell) in panels.iter().zip(cells.iter()) {
        panel.draw_chart(&cell.margin(0, 6, 4, 6), true)?;
    }
    for (map, cell) in grid.maps.iter().zip(cells.iter().skip(panels.len())) {
        map.draw_map(&cell.margin(0, 6, 4, 6))?;
    }
    Ok(())
}

impl_save!(PanelGrid);
