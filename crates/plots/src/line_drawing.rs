//! Plain 2-D line drawings (e.g. an oblique wire-frame view of terrain).

use plotters::coord::Shift;
use plotters::element::PathElement;
use plotters::prelude::{DrawingArea, DrawingBackend};
use plotters::style::{Color, RGBColor};

use crate::axis::{
    draw_axes, draw_frame_lines, fitting_ticks, x_axis_height, y_desc_width, y_ticks_width, AxesStyle, Frame, TickRule,
    Ticks,
};
use crate::common::{clip_polyline, finite_range, padded, split_title, title_height, AxisMap, DResult};
use crate::fonts::{text_size, tick_style, title_style};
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
    fit_canvas: bool,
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
            fit_canvas: true,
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

    /// With equal aspect, shrink the canvas so the drawing fills it
    /// (default true); `false` keeps the size and centres the drawing.
    pub fn fit_canvas(mut self, on: bool) -> Self {
        self.fit_canvas = on;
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

    fn data_ranges(&self) -> ((f64, f64), (f64, f64)) {
        let xs = self.polylines.iter().flatten().map(|p| p.0);
        let ys = self.polylines.iter().flatten().map(|p| p.1);
        let frac = if self.axes { 0.03 } else { 0.01 };
        (padded(finite_range(xs, false), false, frac), padded(finite_range(ys, false), false, frac))
    }

    /// Frame and ticks on a canvas (below the title), and with `fit` the
    /// canvas shrunk to the drawing's aspect.
    fn layout(&self, canvas: (u32, u32), fit: bool) -> (Frame, Ticks, Ticks, (u32, u32)) {
        let ((x0, x1), (y0, y1)) = self.data_ranges();
        let title_h = title_height(&self.title, canvas.0, &title_style());
        let (w, h) = (canvas.0 as i32, canvas.1 as i32 - title_h);
        let ts = tick_style();
        let label_h = f64::from(text_size("0", &ts).1);
        let has_xd = self.axes && !self.x_label.is_empty();
        let has_yd = self.axes && !self.y_label.is_empty();
        let (mut top, mut bottom) = (10, h - 10 - if self.axes { x_axis_height(has_xd) } else { 0 });
        let yt = if self.axes {
            fitting_ticks(y0, y1, false, &TickRule::Auto(8), f64::from(bottom - top), |_| label_h)
        } else {
            Ticks::default()
        };
        let mut left = 16 + if self.axes { y_desc_width(has_yd) + y_ticks_width(&yt) } else { 0 };
        let mut right = w - 24;
        let mut fitted = canvas;
        if self.equal_aspect && right - left > 10 && bottom - top > 10 {
            let (pw, ph) = (f64::from(right - left), f64::from(bottom - top));
            let want = (x1 - x0) / (y1 - y0);
            if pw / ph > want {
                let extra = (pw - ph * want).max(0.0) as i32;
                if fit {
                    fitted.0 = (w - extra).max(50) as u32;
                    right -= extra;
                } else {
                    left += extra / 2;
                    right -= extra - extra / 2;
                }
            } else {
                let extra = (ph - pw / want).max(0.0) as i32;
                if fit {
                    fitted.1 = (canvas.1 as i32 - extra).max(50) as u32;
                    bottom -= extra;
                } else {
                    top += extra / 2;
                    bottom -= extra - extra / 2;
                }
            }
        }
        let xt = if self.axes {
            fitting_ticks(x0, x1, false, &TickRule::Auto(10), f64::from(right - left), |s| {
                f64::from(text_size(s, &ts).0)
            })
        } else {
            Ticks::default()
        };
        let yt = if self.axes {
            fitting_ticks(y0, y1, false, &TickRule::Auto(8), f64::from(bottom - top), |_| label_h)
        } else {
            yt
        };
        let frame = Frame { left, top, right, bottom, x: AxisMap::new(x0, x1, false), y: AxisMap::new(y0, y1, false) };
        (frame, xt, yt, fitted)
    }

    fn draw_lines<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> DResult {
        let (f, xt, yt, _) = self.layout(area.dim_in_pixel(), false);
        let body = split_title(area, &self.title, &title_style())?;
        if self.axes {
            let style = AxesStyle { x_desc: &self.x_label, y_desc: &self.y_label, grid: false, y_labels: true };
            draw_axes(&body, &f, &xt, &yt, style)?;
        }
        let style = self.color.stroke_width(self.width);
        for line in &self.polylines {
            for piece in clip_polyline(line, &f.x, &f.y) {
                let pix: Vec<(i32, i32)> = piece.iter().map(|p| f.px(p.0, p.1)).collect();
                body.draw(&PathElement::new(pix, style))?;
            }
        }
        if self.axes {
            draw_frame_lines(&body, &f, false)?;
        }
        Ok(())
    }
}

impl Figure for LineDrawing {
    fn size(&self) -> (u32, u32) {
        if self.equal_aspect && self.fit_canvas {
            self.layout(self.size, true).3
        } else {
            self.size
        }
    }
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), DrawError> {
        self.draw_lines(area)
    }
}

impl_save!(LineDrawing);
