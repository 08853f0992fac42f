//! Paper-ready figures for driftlock.
//!
//! Every figure renders identically on a machine without system fonts:
//! all text is drawn by this crate from the embedded Noto Sans (see
//! [`ensure_fonts`]) — rasterised with ab_glyph in PNGs, written as glyph
//! outlines in SVGs (no `<text>`, no `font-family`), so an SVG needs no
//! font at all. Colours are colour-blind safe (Okabe–Ito for categories,
//! viridis and a blue–white–red map for continuous values, see
//! [`palette`]); figures are written as PNG or SVG chosen by the file
//! extension, atomically (temporary file + rename), and deterministically
//! (same input, same bytes). Defaults suit pasting into a paper: 1200 × 800
//! px, 28 px titles (later title lines, e.g. a run's subtitle, in regular
//! weight), 22 px axis labels, 18 px tick labels, 3 px lines.
//!
//! Figure types (each has `save(path)` and `save_png_and_svg(base)`):
//!
//! - [`HeatMap`]: gridded values with a colour bar; NaN cells grey; cells
//!   at their true values with [`HeatMap::x_centers`] / `y_centers`
//!   (non-uniform samples, ticks at the samples only); equal-aspect maps
//!   shrink the canvas to fit; dense maps are one embedded PNG in SVG;
//!   optional [`Overlay`] polylines and [`LabelledPoint`]s.
//! - [`LineChart`]: named [`Series`] with legend, optional 95 % bands,
//!   error bars ([`Series::y_errors`], [`Series::x_errors`]), scatter
//!   style, per-point labels placed clear of every marker, [`RefLine`]s
//!   with distinct [`Dash`] patterns, log axes (at least two labelled
//!   ticks, no repeated decade), ticks at given values
//!   ([`LineChart::x_ticks_at`]). [`ScatterChart`] is the same type.
//! - [`PanelGrid`]: several [`LineChart`]s as panels sharing one legend and,
//!   optionally, their x and y axes; [`PanelGrid::small_multiples`] splits a
//!   chart with many series into one panel per series.
//! - [`LineDrawing`]: plain polylines (wire-frame views), axes optional.
//!
//! A thing shown in several figures (an estimator) keeps its colour and
//! marker when its series are given [`Series::category`] with a stable id
//! (its registry position) instead of relying on list position.
//!
//! ```no_run
//! use driftlock_plots::{palette, HeatMap, LineChart, Series, ColorMap, LegendPosition};
//!
//! // A line chart with a 95 % band, written as results/rate.png and .svg.
//! let xs = [0.5, 1.0, 2.0, 4.0];
//! LineChart::new("Lock rate vs INS drift")
//!     .x_label("drift σ (in)")
//!     .y_label("lock rate")
//!     .y_range(0.0, 1.0)
//!     .series(
//!         Series::new("Nelder–Mead", xs.iter().map(|&x| (x, 1.0 / (1.0 + x))).collect())
//!             .category(6)
//!             .band(xs.iter().map(|&x| 0.9 / (1.0 + x)).collect(),
//!                   xs.iter().map(|&x| (1.1 / (1.0 + x)).min(1.0)).collect()),
//!     )
//!     .series(Series::points("grid search", vec![(1.0, 0.8), (3.0, 0.4)]).color(palette::VERMILLION))
//!     .legend(LegendPosition::UpperRight)
//!     .save_png_and_svg("results/rate")?;
//!
//! // A signed-error heat map (diverging colours centred at zero).
//! let errors: Vec<f64> = (0..20 * 30).map(|i| (i as f64 * 0.1).sin()).collect();
//! HeatMap::new(20, 30, errors)
//!     .title("Position error")
//!     .extent(0.0, 30.0, 0.0, 20.0)
//!     .x_label("x (in)").y_label("y (in)")
//!     .colorbar_label("error (in)")
//!     .colormap(ColorMap::RdBu)
//!     .save("results/error_map.svg")?;
//! # Ok::<(), driftlock_plots::PlotError>(())
//! ```
#![warn(missing_docs)]

mod axis;
mod backend;
mod common;
mod error;
pub mod fonts;
mod heatmap;
mod labels;
mod line_chart;
mod line_drawing;
pub mod output;
pub mod palette;
mod panel_grid;
mod text;

pub use common::{Dash, LegendPosition, Marker};
pub use fonts::ensure_fonts;
pub use heatmap::{HeatMap, LabelledPoint, Overlay};
pub use line_chart::{LineChart, Orientation, RefLine, ScatterChart, Series, SeriesStyle};
pub use line_drawing::LineDrawing;
pub use output::{save, save_png_and_svg, DrawError, Figure, Format, PlotError, DEFAULT_SIZE};
pub use palette::ColorMap;
pub use panel_grid::PanelGrid;
pub use plotters::style::RGBColor;

#[cfg(test)]
mod tests;
