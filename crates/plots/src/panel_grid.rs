//! Several [`LineChart`]s as panels of one figure with a shared legend.

use plotters::coord::Shift;
use plotters::prelude::{DrawingArea, DrawingBackend};

use crate::common::{finite_range, legend_rows, padded, split_title, DResult, LegendEntry, LegendPosition, Marker};
use crate::fonts::title_style;
use crate::line_chart::LineChart;
use crate::output::{impl_save, DrawError, Figure};
use crate::palette::categorical;
use plotters::style::RGBColor;

/// A grid of [`LineChart`] panels (e.g. one per σ) with one title and one
/// legend below all panels.
///
/// Series with the same name get the same colour and marker in every panel
/// (unless a series fixes its own), so the shared legend applies to all.
/// Each panel's own title is drawn as its sub-title; per-panel legends are
/// suppressed.
///
/// ```no_run
/// use driftlock_plots::{LineChart, PanelGrid, Series};
/// let panels = [0.5, 1.0, 2.0].map(|s| {
///     LineChart::new(format!("σ = {s} in"))
///         .x_label("iteration").y_label("error (in)")
///         .series(Series::line("NM", vec![(0.0, s), (10.0, 0.1)]))
/// });
/// PanelGrid::new("Convergence", 3).panels(panels).share_y(true).save("conv.png")?;
/// # Ok::<(), driftlock_plots::PlotError>(())
/// ```
#[derive(Debug, Clone)]
pub struct PanelGrid {
    title: String,
    cols: usize,
    panels: Vec<LineChart>,
    share_y: bool,
    legend: bool,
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
            share_y: false,
            legend: true,
            size: None,
        }
    }

    /// Add a panel.
    pub fn panel(mut self, chart: LineChart) -> Self {
        self.panels.push(chart);
        self
    }

    /// Add several panels.
    pub fn panels(mut self, charts: impl IntoIterator<Item = LineChart>) -> Self {
        self.panels.extend(charts);
        self
    }

    /// Use one y range for all panels (the union of their ranges; a panel's
    /// fixed y range counts as its range).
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
    /// the grid: 560 px per column, 470 px per row).
    pub fn size(mut self, width: u32, height: u32) -> Self {
        self.size = Some((width, height));
        self
    }

    fn rows(&self) -> usize {
        self.panels.len().div_ceil(self.cols).max(1)
    }

    /// Panels with consistent colours per series name and shared y range.
    fn prepared(&self) -> (Vec<LineChart>, Vec<LegendEntry>) {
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
        let shared_y = self.share_y.then(|| {
            let log = self.panels.iter().any(LineChart::y_log);
            let ranges: Vec<(f64, f64)> = self.panels.iter().map(|p| p.ranges().1).collect();
            let lo = ranges.iter().map(|r| r.0);
            let hi = ranges.iter().map(|r| r.1);
            let r = finite_range(lo.chain(hi), log);
            padded(r, log, 0.0)
        });
        let mut legend: Vec<LegendEntry> = Vec::new();
        let panels = self
            .panels
            .iter()
            .map(|p| {
                let mut p = p.clone();
                p.set_series_colors(|_, s| style_for(s.name()));
                p.set_legend(LegendPosition::Hidden);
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
        (panels, legend)
    }
}

impl Figure for PanelGrid {
    fn size(&self) -> (u32, u32) {
        self.size.unwrap_or_else(|| {
            let cols = self.cols.min(self.panels.len().max(1)) as u32;
            let rows = self.rows() as u32;
            ((560 * cols).max(1200), (470 * rows + 130).max(800))
        })
    }

    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), DrawError> {
        draw_grid(self, area)
    }
}

fn draw_grid<DB: DrawingBackend>(grid: &PanelGrid, area: &DrawingArea<DB, Shift>) -> DResult {
    let (panels, legend) = grid.prepared();
    let mut body = split_title(area, &grid.title, &title_style())?;
    if grid.legend && !legend.is_empty() {
        let h = legend_rows(&body, &legend, false)?;
        let (_, bh) = body.dim_in_pixel();
        let (top, bottom) = body.split_vertically(bh as i32 - h - 8);
        legend_rows(&bottom, &legend, true)?;
        body = top;
    }
    let cols = grid.cols.min(panels.len().max(1));
    let cells = body.split_evenly((grid.rows(), cols));
    for (panel, cell) in panels.iter().zip(cells.iter()) {
        panel.draw_chart(&cell.margin(0, 6, 4, 4), true)?;
    }
    Ok(())
}

impl_save!(PanelGrid);
