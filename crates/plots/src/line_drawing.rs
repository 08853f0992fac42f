//! Plain 2-D line drawings (e.g. an oblique wire-frame view of terrain).

use plotters::chart::ChartBuilder;
use plotters::coord::Shift;
use plotters::prelude::{DrawingArea, DrawingBackend};
use plotters::series::LineSeries;
use plotters::style::{Color, RGBColor};

use crate::common::{clip_polyline, finite_range, fmt_tick, padded, split_title, tick_decimals, AxisMap, DResult};
use crate::fonts::title_style;
use crate::line_chart::{configure_axes, x_label_area_height, y_label_area_width};
use crate::output::{impl_save, DrawError, Figure, DEFAULT_SIZE};
use crate::palette::BLACK;

/// A set of 2-D polylines in one colour, with a title and optionally axes.
///
/// Without axes (the default) the drawing is scaled to fit with equal x
/// and y scale, which suits projected 3-D wire frames.
///
/// ```no_run
/// use driftlock_plots::LineDrawing;
/// let lines: Vec<Vec<(f64, f64)>> = (0..20)
///     .map(|i| (0..50).map(|j| (j as f64 + 0.5 * i as f64, i as f64 * 0.4 + (j as f64 * 0.3).sin())).collect())
///     .collect();
/// LineDrawing::new("Terrain (oblique view)").polylines(lines).save("terrain.svg")?;
/// # Ok::<(), driftlock_plots::PlotError>(())
/// ```
#[derive(Debug, Clone)]
pub struct LineDrawing {
    title: String,
    polylines: Vec<Vec<(f64, f64)>>,
    color: RGBColor,
    width: u32,
    axes: bool,
    equal_aspect: bool,
    x_label: String,
    y_label: String,
    size: (u32, u32),
}

impl LineDrawing {
    /// An empty drawing with a title (may be empty).
    pub fn new(title: impl Into<String>) -> Self {
        LineDrawing {
            title: title.into(),
            polylines: Vec::new(),
            color: BLACK,
            width: 2,
            axes: false,
            equal_aspect: true,
            x_label: String::new(),
            y_label: String::new(),
            size: DEFAULT_SIZE,
        }
    }

    /// Add one polyline. Non-finite points break it.
    pub fn polyline(mut self, points: Vec<(f64, f64)>) -> Self {
        self.polylines.push(points);
        self
    }

    /// Add several polylines.
    pub fn polylines(mut self, lines: impl IntoIterator<Item = Vec<(f64, f64)>>) -> Self {
        self.polylines.extend(lines);
        self
    }

    /// Line colour (default black).
    pub fn color(mut self, color: RGBColor) -> Self {
        self.color = color;
        self
    }

    /// Line width in pixels (default 2: wire frames have many lines).
    pub fn width(mut self, width: u32) -> Self {
        self.width = width.max(1);
        self
    }

    /// Draw axes with ticks (default false).
    pub fn axes(mut self, on: bool) -> Self {
        self.axes = on;
        self
    }

    /// Keep one x unit as long as one y unit (default true).
    pub fn equal_aspect(mut self, on: bool) -> Self {
        self.equal_aspect = on;
        self
    }

    /// X axis description (shown with axes).
    pub fn x_label(mut self, label: impl Into<String>) -> Self {
        self.x_label = label.into();
        self
    }

    /// Y axis description (shown with axes).
    pub fn y_label(mut self, label: impl Into<String>) -> Self {
        self.y_label = label.into();
        self
    }

    /// Output size in pixels (default 1200 × 800).
    pub fn size(mut self, width: u32, height: u32) -> Self {
        self.size = (width, height);
        self
    }

    fn draw_lines<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> DResult {
        let body = split_title(area, &self.title, &title_style())?;
        let xs = self.polylines.iter().flatten().map(|p| p.0);
        let ys = self.polylines.iter().flatten().map(|p| p.1);
        let frac = if self.axes { 0.03 } else { 0.01 };
        let (x0, x1) = padded(finite_range(xs, false), false, frac);
        let (y0, y1) = padded(finite_range(ys, false), false, frac);
        let xd = tick_decimals(x0, x1, 10);
        let yd = tick_decimals(y0, y1, 8);
        let fx = move |v: &f64| fmt_tick(*v, xd);
        let fy = move |v: &f64| fmt_tick(*v, yd);
        let (y_area, x_area) = if self.axes {
            (
                y_label_area_width(&body, &fy, (y0, y1, false), !self.y_label.is_empty())?,
                x_label_area_height(!self.x_label.is_empty()),
            )
        } else {
            (0, 0)
        };
        let (mut mt, mut mb, mut ml, mut mr) = (10i32, 10i32, 16i32, 24i32);
        if self.equal_aspect {
            let (w, h) = body.dim_in_pixel();
            let pw = f64::from(w) - f64::from(y_area) - f64::from(ml + mr);
            let ph = f64::from(h) - f64::from(x_area) - f64::from(mt + mb);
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
        let mut chart = ChartBuilder::on(&body)
            .margin_top(mt)
            .margin_bottom(mb)
            .margin_left(ml)
            .margin_right(mr)
            .x_label_area_size(x_area)
            .y_label_area_size(y_area)
            .build_cartesian_2d(x0..x1, y0..y1)?;
        if self.axes {
            configure_axes(&mut chart, &self.x_label, &self.y_label, 10, 8, &fx, &fy)?;
        }
        let xm = AxisMap::new(x0, x1, false);
        let ym = AxisMap::new(y0, y1, false);
        let style = self.color.stroke_width(self.width);
        for line in &self.polylines {
            for piece in clip_polyline(line, &xm, &ym) {
                chart.draw_series(LineSeries::new(piece, style))?;
            }
        }
        Ok(())
    }
}

impl Figure for LineDrawing {
    fn size(&self) -> (u32, u32) {
        self.size
    }
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), DrawError> {
        self.draw_lines(area)
    }
}

impl_save!(LineDrawing);
