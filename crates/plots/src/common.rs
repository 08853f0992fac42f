//! Shared drawing helpers: markers, clipping, legends, labels, tick text.

use plotters::coord::Shift;
use plotters::element::{Circle, PathElement, Polygon, Rectangle, Text};
use plotters::prelude::{DrawingArea, DrawingBackend};
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::{Color, RGBColor, ShapeStyle, TextStyle};

use crate::fonts::{legend_style, LEGEND_PX};
use crate::output::DrawError;
use crate::palette::{contrasting, NEUTRAL, WHITE};

/// Default stroke width of data lines, in pixels.
pub const LINE_WIDTH: u32 = 3;

/// Point marker shape.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Marker {
    /// No marker.
    None,
    /// Filled circle.
    #[default]
    Circle,
    /// Filled square.
    Square,
    /// Filled upward triangle.
    Triangle,
    /// Filled diamond.
    Diamond,
    /// Filled downward triangle.
    TriangleDown,
    /// Diagonal cross (×).
    Cross,
    /// Upright cross (+).
    Plus,
    /// Five-pointed star (good for "truth" markers).
    Star,
}

impl Marker {
    /// The marker used for the `i`-th series when none is chosen (cycles
    /// through the seven filled/stroked shapes, star excluded).
    pub fn nth(i: usize) -> Marker {
        const CYCLE: [Marker; 7] = [
            Marker::Circle,
            Marker::Square,
            Marker::Triangle,
            Marker::Diamond,
            Marker::TriangleDown,
            Marker::Cross,
            Marker::Plus,
        ];
        CYCLE[i % CYCLE.len()]
    }
}

/// Where a legend goes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LegendPosition {
    /// Inside the plot, in the corner that covers the fewest data points.
    #[default]
    Best,
    /// Inside, upper left corner.
    UpperLeft,
    /// Inside, upper right corner.
    UpperRight,
    /// Inside, lower left corner.
    LowerLeft,
    /// Inside, lower right corner.
    LowerRight,
    /// Outside the plot, in a column on its right.
    OutsideRight,
    /// Outside the plot, in rows below it.
    Below,
    /// No legend.
    Hidden,
}

pub(crate) type DResult<T = ()> = Result<T, DrawError>;

/// Linear or log mapping of one axis onto `[0, 1]`, for clipping.
#[derive(Debug, Clone, Copy)]
pub(crate) struct AxisMap {
    lo: f64,
    hi: f64,
    log: bool,
}

impl AxisMap {
    pub(crate) fn new(lo: f64, hi: f64, log: bool) -> Self {
        if log {
            AxisMap { lo: lo.log10(), hi: hi.log10(), log }
        } else {
            AxisMap { lo, hi, log }
        }
    }
    pub(crate) fn fwd(&self, v: f64) -> f64 {
        let v = if self.log {
            if v > 0.0 {
                v.log10()
            } else {
                f64::NAN
            }
        } else {
            v
        };
        (v - self.lo) / (self.hi - self.lo)
    }
    pub(crate) fn inv(&self, t: f64) -> f64 {
        let v = self.lo + t * (self.hi - self.lo);
        if self.log {
            10f64.powf(v)
        } else {
            v
        }
    }
}

/// Clip a polyline to the axes box. Non-finite points (and non-positive
/// values on log axes) break the line. Returns the visible pieces.
pub(crate) fn clip_polyline(pts: &[(f64, f64)], xm: &AxisMap, ym: &AxisMap) -> Vec<Vec<(f64, f64)>> {
    let norm: Vec<Option<(f64, f64)>> = pts
        .iter()
        .map(|&(x, y)| {
            let p = (xm.fwd(x), ym.fwd(y));
            (p.0.is_finite() && p.1.is_finite()).then_some(p)
        })
        .collect();
    let mut out: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut cur: Vec<(f64, f64)> = Vec::new();
    let mut flush = |cur: &mut Vec<(f64, f64)>| {
        if cur.len() >= 2 {
            out.push(cur.iter().map(|&(x, y)| (xm.inv(x), ym.inv(y))).collect());
        }
        cur.clear();
    };
    if norm.len() == 1 {
        return Vec::new();
    }
    for w in norm.windows(2) {
        match (w[0], w[1]) {
            (Some(a), Some(b)) => match clip_segment(a, b) {
                Some((p, q)) => {
                    if cur.last() != Some(&p) {
                        flush(&mut cur);
                        cur.push(p);
                    }
                    cur.push(q);
                    if q != b {
                        flush(&mut cur);
                    }
                }
                None => flush(&mut cur),
            },
            _ => flush(&mut cur),
        }
    }
    flush(&mut cur);
    out
}

/// Liang–Barsky clipping of a segment to the unit square.
fn clip_segment(a: (f64, f64), b: (f64, f64)) -> Option<((f64, f64), (f64, f64))> {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let mut t0 = 0.0f64;
    let mut t1 = 1.0f64;
    for (p, q) in [(-dx, a.0), (dx, 1.0 - a.0), (-dy, a.1), (dy, 1.0 - a.1)] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let r = q / p;
            if p < 0.0 {
                t0 = t0.max(r);
            } else {
                t1 = t1.min(r);
            }
        }
    }
    if t0 > t1 {
        return None;
    }
    let at = |t: f64| {
        if t == 0.0 {
            a
        } else if t == 1.0 {
            b
        } else {
            (a.0 + t * dx, a.1 + t * dy)
        }
    };
    Some((at(t0), at(t1)))
}

/// Sutherland–Hodgman clipping of a polygon to the axes box.
pub(crate) fn clip_polygon(pts: &[(f64, f64)], xm: &AxisMap, ym: &AxisMap) -> Vec<(f64, f64)> {
    let mut poly: Vec<(f64, f64)> = pts.iter().map(|&(x, y)| (xm.fwd(x), ym.fwd(y))).collect();
    if poly.iter().any(|p| !p.0.is_finite() || !p.1.is_finite()) {
        return Vec::new();
    }
    // Each edge: inside test and intersection.
    type Inside = fn((f64, f64)) -> bool;
    let edges: [(Inside, usize, f64); 4] =
        [(|p| p.0 >= 0.0, 0, 0.0), (|p| p.0 <= 1.0, 0, 1.0), (|p| p.1 >= 0.0, 1, 0.0), (|p| p.1 <= 1.0, 1, 1.0)];
    for (inside, axis, bound) in edges {
        if poly.is_empty() {
            break;
        }
        let input = std::mem::take(&mut poly);
        let n = input.len();
        for i in 0..n {
            let cur = input[i];
            let prev = input[(i + n - 1) % n];
            let cross = |a: (f64, f64), b: (f64, f64)| {
                let (av, bv) = if axis == 0 { (a.0, b.0) } else { (a.1, b.1) };
                let t = (bound - av) / (bv - av);
                (a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1))
            };
            match (inside(cur), inside(prev)) {
                (true, true) => poly.push(cur),
                (true, false) => {
                    poly.push(cross(prev, cur));
                    poly.push(cur);
                }
                (false, true) => poly.push(cross(prev, cur)),
                (false, false) => {}
            }
        }
    }
    poly.into_iter().map(|(x, y)| (xm.inv(x), ym.inv(y))).collect()
}

/// Whether a point is inside the axes box (with a tiny tolerance).
pub(crate) fn visible(x: f64, y: f64, xm: &AxisMap, ym: &AxisMap) -> bool {
    let (u, v) = (xm.fwd(x), ym.fwd(y));
    (-1e-9..=1.0 + 1e-9).contains(&u) && (-1e-9..=1.0 + 1e-9).contains(&v)
}

/// Finite range of values (positive only for log axes).
pub(crate) fn finite_range(values: impl IntoIterator<Item = f64>, log: bool) -> Option<(f64, f64)> {
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for v in values {
        if v.is_finite() && (!log || v > 0.0) {
            lo = lo.min(v);
            hi = hi.max(v);
        }
    }
    (lo <= hi).then_some((lo, hi))
}

/// Pad a data range by `frac` of its span on each side (in log space for log
/// axes); a degenerate range is widened so the axis is never empty.
pub(crate) fn padded(range: Option<(f64, f64)>, log: bool, frac: f64) -> (f64, f64) {
    let Some((lo, hi)) = range else {
        return if log { (1.0, 10.0) } else { (0.0, 1.0) };
    };
    if log {
        let (a, b) = (lo.log10(), hi.log10());
        let (a, b) = if b - a < 1e-12 { (a - 0.5, b + 0.5) } else { (a, b) };
        let pad = (b - a) * frac;
        (10f64.powf(a - pad), 10f64.powf(b + pad))
    } else if hi - lo <= f64::EPSILON * hi.abs().max(lo.abs()).max(1e-300) {
        let half = if lo == 0.0 { 1.0 } else { lo.abs() * 0.1 };
        (lo - half, hi + half)
    } else {
        let pad = (hi - lo) * frac;
        (lo - pad, hi + pad)
    }
}

/// Sanitise a user-given fixed range (order it, widen if degenerate, fall
/// back when non-finite or non-positive on a log axis).
pub(crate) fn fixed_or(range: Option<(f64, f64)>, log: bool, auto: impl FnOnce() -> (f64, f64)) -> (f64, f64) {
    match range {
        Some((a, b)) if a.is_finite() && b.is_finite() && (!log || (a > 0.0 && b > 0.0)) => {
            let (lo, hi) = if a <= b { (a, b) } else { (b, a) };
            if hi > lo {
                (lo, hi)
            } else {
                padded(Some((lo, hi)), log, 0.0)
            }
        }
        _ => auto(),
    }
}

/// Format a linear tick value.
pub(crate) fn fmt_tick(v: f64, decimals: usize) -> String {
    let a = v.abs();
    if a != 0.0 && (a >= 1e7 || (decimals > 5 && a >= 1e-300)) {
        let s = format!("{v:.1e}");
        return s.replace(".0e", "e");
    }
    let s = format!("{v:.decimals$}");
    if s.trim_start_matches('-').chars().all(|c| c == '0' || c == '.') {
        s.trim_start_matches('-').to_string()
    } else {
        s.replace('-', "\u{2212}")
    }
}

/// Dash pattern of a line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Dash {
    /// Continuous.
    Solid,
    /// Medium dashes (12 on, 7 off).
    #[default]
    Dashed,
    /// Dots (3 on, 5 off).
    Dotted,
    /// Dash-dot (12 on, 5 off, 3 on, 5 off).
    DashDot,
    /// Long dashes (24 on, 8 off).
    LongDash,
}

impl Dash {
    /// The `i`-th pattern for successive reference lines: dashed, dotted,
    /// dash-dot, long dashes (then again).
    pub fn nth(i: usize) -> Dash {
        [Dash::Dashed, Dash::Dotted, Dash::DashDot, Dash::LongDash][i % 4]
    }

    /// On/off lengths in pixels (empty for solid).
    pub(crate) fn pattern(self) -> &'static [f64] {
        match self {
            Dash::Solid => &[],
            Dash::Dashed => &[12.0, 7.0],
            Dash::Dotted => &[3.0, 5.0],
            Dash::DashDot => &[12.0, 5.0, 3.0, 5.0],
            Dash::LongDash => &[24.0, 8.0],
        }
    }
}

/// Split a pixel polyline into the "on" pieces of a dash pattern (the
/// pattern runs on across vertices).
pub(crate) fn dash_pieces(pts: &[(f64, f64)], dash: Dash) -> Vec<Vec<(i32, i32)>> {
    let pat = dash.pattern();
    let round = |p: (f64, f64)| (p.0.round() as i32, p.1.round() as i32);
    if pat.is_empty() {
        return vec![pts.iter().map(|&p| round(p)).collect()];
    }
    let mut out = Vec::new();
    let mut k = 0usize;
    let mut left = pat[0];
    let mut cur: Vec<(i32, i32)> = Vec::new();
    for w in pts.windows(2) {
        let (a, b) = (w[0], w[1]);
        let len = ((b.0 - a.0).powi(2) + (b.1 - a.1).powi(2)).sqrt();
        let mut t = 0.0;
        while t < len {
            let step = left.min(len - t);
            let at = |s: f64| (a.0 + (b.0 - a.0) * s / len, a.1 + (b.1 - a.1) * s / len);
            if k.is_multiple_of(2) {
                if cur.is_empty() {
                    cur.push(round(at(t)));
                }
                cur.push(round(at(t + step)));
            }
            t += step;
            left -= step;
            if left <= 1e-9 {
                if k.is_multiple_of(2) && cur.len() >= 2 {
                    out.push(std::mem::take(&mut cur));
                }
                cur.clear();
                k = (k + 1) % pat.len();
                left = pat[k];
            }
        }
    }
    if cur.len() >= 2 {
        out.push(cur);
    }
    out
}

/// Draw a polyline given in sub-pixel local coordinates with a dash pattern.
pub(crate) fn draw_dashed<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    pts: &[(f64, f64)],
    dash: Dash,
    color: RGBColor,
    width: u32,
) -> DResult {
    for piece in dash_pieces(pts, dash) {
        area.draw(&PathElement::new(piece, color.stroke_width(width)))?;
    }
    Ok(())
}

/// One legend row.
#[derive(Debug, Clone)]
pub(crate) struct LegendEntry {
    pub label: String,
    pub color: RGBColor,
    /// Line sample and its dash pattern (None: no line).
    pub line: Option<Dash>,
    pub width: u32,
    pub marker: Marker,
    /// Marker radius in the legend.
    pub marker_r: i32,
    /// Marker outline colour (as drawn in the plot).
    pub outline: Option<RGBColor>,
    pub band: bool,
    /// Show a vertical error bar through the marker.
    pub err_bar: bool,
    /// Draw the sample with a contrasting halo (as heat-map overlays are).
    pub halo: bool,
}

impl LegendEntry {
    /// An entry with a plain solid line and nothing else.
    pub(crate) fn line(label: impl Into<String>, color: RGBColor, dash: Dash, width: u32) -> Self {
        LegendEntry {
            label: label.into(),
            color,
            line: Some(dash),
            width,
            marker: Marker::None,
            marker_r: 7,
            outline: None,
            band: false,
            err_bar: false,
            halo: false,
        }
    }
}

const SAMPLE_W: i32 = 46;
const PAD: i32 = 10;

fn row_h() -> i32 {
    (LEGEND_PX * 1.45).round() as i32
}

fn entry_w<DB: DrawingBackend>(_area: &DrawingArea<DB, Shift>, e: &LegendEntry) -> DResult<i32> {
    let (w, _) = crate::fonts::text_size(&e.label, &legend_style());
    Ok(SAMPLE_W + 8 + w + 4)
}

/// Size in pixels of a boxed (vertical) legend.
pub(crate) fn legend_box_size<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[LegendEntry],
) -> DResult<(i32, i32)> {
    let mut w = 0;
    for e in entries {
        w = w.max(entry_w(area, e)?);
    }
    Ok((w + 2 * PAD, entries.len() as i32 * row_h() + PAD))
}

fn draw_sample<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, e: &LegendEntry, x: i32, yc: i32) -> DResult {
    if e.band {
        area.draw(&Rectangle::new([(x, yc - 9), (x + SAMPLE_W, yc + 9)], e.color.mix(0.22).filled()))?;
    }
    if e.err_bar {
        let xc = x + SAMPLE_W / 2;
        let style = e.color.stroke_width(2);
        area.draw(&PathElement::new(vec![(xc, yc - 11), (xc, yc + 11)], style))?;
        area.draw(&PathElement::new(vec![(xc - 5, yc - 11), (xc + 5, yc - 11)], style))?;
        area.draw(&PathElement::new(vec![(xc - 5, yc + 11), (xc + 5, yc + 11)], style))?;
    }
    if let Some(dash) = e.line {
        let pts = [(f64::from(x), f64::from(yc)), (f64::from(x + SAMPLE_W), f64::from(yc))];
        if e.halo {
            area.draw(&PathElement::new(
                vec![(x, yc), (x + SAMPLE_W, yc)],
                contrasting(e.color).mix(0.85).stroke_width(e.width + 3),
            ))?;
        }
        draw_dashed(area, &pts, dash, e.color, e.width)?;
    }
    let outline = if e.halo { Some(contrasting(e.color)) } else { e.outline };
    draw_marker(area, (x + SAMPLE_W / 2, yc), e.marker, e.marker_r.min(9), e.color, outline)?;
    Ok(())
}

/// Draw a boxed vertical legend with its top-left corner at `at`.
pub(crate) fn draw_legend_box<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[LegendEntry],
    at: (i32, i32),
) -> DResult {
    let (w, h) = legend_box_size(area, entries)?;
    area.draw(&Rectangle::new([at, (at.0 + w, at.1 + h)], WHITE.mix(0.88).filled()))?;
    area.draw(&Rectangle::new(
        [at, (at.0 + w, at.1 + h)],
        ShapeStyle { color: NEUTRAL.mix(0.6), filled: false, stroke_width: 1 },
    ))?;
    let style = legend_style().pos(Pos::new(HPos::Left, VPos::Center));
    for (i, e) in entries.iter().enumerate() {
        let yc = at.1 + PAD / 2 + i as i32 * row_h() + row_h() / 2;
        let x = at.0 + PAD;
        draw_sample(area, e, x, yc)?;
        draw_text(area, &e.label, &style, (x + SAMPLE_W + 8, yc))?;
    }
    Ok(())
}

/// Lay entries out in centred rows across `area`; returns the height used.
/// With `draw == false` only measures.
pub(crate) fn legend_rows<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[LegendEntry],
    draw: bool,
) -> DResult<i32> {
    let (aw, _) = area.dim_in_pixel();
    let gap = 28;
    let mut rows: Vec<(Vec<usize>, i32)> = vec![(Vec::new(), 0)];
    for (i, e) in entries.iter().enumerate() {
        let w = entry_w(area, e)?;
        let last = rows.last_mut().expect("non-empty");
        if !last.0.is_empty() && last.1 + gap + w > aw as i32 - 2 * PAD {
            rows.push((vec![i], w));
        } else {
            if !last.0.is_empty() {
                last.1 += gap;
            }
            last.0.push(i);
            last.1 += w;
        }
    }
    let height = rows.len() as i32 * row_h() + PAD;
    if draw {
        let style = legend_style().pos(Pos::new(HPos::Left, VPos::Center));
        for (r, (idx, total)) in rows.iter().enumerate() {
            let mut x = (aw as i32 - total) / 2;
            let yc = PAD / 2 + r as i32 * row_h() + row_h() / 2;
            for &i in idx {
                let e = &entries[i];
                draw_sample(area, e, x, yc)?;
                draw_text(area, &e.label, &style, (x + SAMPLE_W + 8, yc))?;
                x += entry_w(area, e)? + gap;
            }
        }
    }
    Ok(height)
}

/// Choose the inside corner for a legend of size `size` in a plot of size
/// `dim`, minimising the number of `points` (local pixels) it would cover.
pub(crate) fn best_corner(pos: LegendPosition, dim: (u32, u32), size: (i32, i32), points: &[(i32, i32)]) -> (i32, i32) {
    let m = 12;
    let (w, h) = (dim.0 as i32, dim.1 as i32);
    let ur = (w - size.0 - m, m);
    let ul = (m, m);
    let lr = (w - size.0 - m, h - size.1 - m);
    let ll = (m, h - size.1 - m);
    match pos {
        LegendPosition::UpperLeft => ul,
        LegendPosition::UpperRight => ur,
        LegendPosition::LowerLeft => ll,
        LegendPosition::LowerRight => lr,
        _ => {
            let cost = |c: (i32, i32)| {
                points
                    .iter()
                    .filter(|p| p.0 >= c.0 - 6 && p.0 <= c.0 + size.0 + 6 && p.1 >= c.1 - 6 && p.1 <= c.1 + size.1 + 6)
                    .count()
            };
            let mut best = ur;
            let mut best_cost = cost(ur);
            for c in [ul, lr, ll] {
                let k = cost(c);
                if k < best_cost {
                    best = c;
                    best_cost = k;
                }
            }
            best
        }
    }
}

/// Densify a pixel polyline so that legend placement sees its segments.
pub(crate) fn densify(pts: &[(i32, i32)], out: &mut Vec<(i32, i32)>) {
    out.extend_from_slice(pts);
    for w in pts.windows(2) {
        let (a, b) = (w[0], w[1]);
        let len = (((b.0 - a.0).pow(2) + (b.1 - a.1).pow(2)) as f64).sqrt();
        let n = (len / 15.0) as i32;
        for k in 1..n {
            let t = f64::from(k) / f64::from(n);
            out.push((a.0 + (t * f64::from(b.0 - a.0)) as i32, a.1 + (t * f64::from(b.1 - a.1)) as i32));
        }
    }
}

/// Draw text; `pos` is interpreted with the style's anchor.
pub(crate) fn draw_text<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    text: &str,
    style: &TextStyle,
    pos: (i32, i32),
) -> DResult {
    if text.is_empty() {
        return Ok(());
    }
    area.draw(&Text::new(text.to_string(), pos, style.clone()))?;
    Ok(())
}

/// Draw a marker centred at local pixel `c` with radius `r`.
pub(crate) fn draw_marker<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    c: (i32, i32),
    marker: Marker,
    r: i32,
    color: RGBColor,
    outline: Option<RGBColor>,
) -> DResult {
    draw_marker_alpha(area, c, marker, r, color, outline, 1.0)
}

/// [`draw_marker`] with an opacity for fill and outline (dense scatters).
pub(crate) fn draw_marker_alpha<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    c: (i32, i32),
    marker: Marker,
    r: i32,
    color: RGBColor,
    outline: Option<RGBColor>,
    alpha: f64,
) -> DResult {
    let (x, y) = c;
    let rf = f64::from(r);
    let poly = |pts: &[(f64, f64)]| -> Vec<(i32, i32)> {
        pts.iter().map(|(dx, dy)| (x + (dx * rf).round() as i32, y + (dy * rf).round() as i32)).collect()
    };
    let fill = color.mix(alpha).filled();
    let outline_style = outline.map(|o| ShapeStyle { color: o.mix(alpha), filled: false, stroke_width: 2 });
    let closed = |v: &Vec<(i32, i32)>| {
        let mut v = v.clone();
        v.push(v[0]);
        v
    };
    let draw_poly = |pts: Vec<(i32, i32)>| -> DResult {
        area.draw(&Polygon::new(pts.clone(), fill))?;
        if let Some(o) = outline_style {
            area.draw(&PathElement::new(closed(&pts), o))?;
        }
        Ok(())
    };
    match marker {
        Marker::None => {}
        Marker::Circle => {
            area.draw(&Circle::new((x, y), r, fill))?;
            if let Some(o) = outline_style {
                area.draw(&Circle::new((x, y), r, o))?;
            }
        }
        Marker::Square => {
            let s = 0.9;
            draw_poly(poly(&[(-s, -s), (s, -s), (s, s), (-s, s)]))?;
        }
        Marker::Triangle => draw_poly(poly(&[(0.0, -1.25), (1.1, 0.75), (-1.1, 0.75)]))?,
        Marker::TriangleDown => draw_poly(poly(&[(0.0, 1.25), (1.1, -0.75), (-1.1, -0.75)]))?,
        Marker::Diamond => draw_poly(poly(&[(0.0, -1.3), (1.0, 0.0), (0.0, 1.3), (-1.0, 0.0)]))?,
        Marker::Star => {
            let mut pts = Vec::with_capacity(10);
            for k in 0u8..10 {
                let ang = std::f64::consts::PI * (f64::from(k) / 5.0 - 0.5);
                let rad = if k.is_multiple_of(2) { 1.5 } else { 0.62 };
                pts.push((rad * ang.cos(), rad * ang.sin()));
            }
            draw_poly(poly(&pts))?;
        }
        Marker::Cross | Marker::Plus => {
            let (a, b) = if marker == Marker::Cross {
                (poly(&[(-1.0, -1.0), (1.0, 1.0)]), poly(&[(-1.0, 1.0), (1.0, -1.0)]))
            } else {
                (poly(&[(-1.2, 0.0), (1.2, 0.0)]), poly(&[(0.0, -1.2), (0.0, 1.2)]))
            };
            if let Some(o) = outline {
                area.draw(&PathElement::new(a.clone(), o.mix(alpha).stroke_width(6)))?;
                area.draw(&PathElement::new(b.clone(), o.mix(alpha).stroke_width(6)))?;
            }
            area.draw(&PathElement::new(a, color.mix(alpha).stroke_width(3)))?;
            area.draw(&PathElement::new(b, color.mix(alpha).stroke_width(3)))?;
        }
    }
    Ok(())
}

/// Padding around point-label text inside its box.
pub(crate) const LABEL_PAD: i32 = 3;

/// Size of a point label's box.
pub(crate) fn label_box_size(text: &str, style: &TextStyle) -> (f64, f64) {
    let (w, h) = crate::fonts::text_size(text, style);
    (f64::from(w + 2 * LABEL_PAD), f64::from(h + 2 * LABEL_PAD))
}

/// Draw a placed point label: translucent white box, text, and a thin
/// leader line from the marker `p` when the label had to move away.
pub(crate) fn draw_placed_label<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    text: &str,
    placed: &crate::labels::Placed,
    p: (i32, i32),
    style: &TextStyle,
) -> DResult {
    let b = placed.bx;
    let (l, t, r, bt) = (b.l.round() as i32, b.t.round() as i32, b.r.round() as i32, b.b.round() as i32);
    if placed.leader {
        // From the marker towards the nearest point of the box.
        let q = (p.0.clamp(l, r), p.1.clamp(t, bt));
        area.draw(&PathElement::new(vec![p, q], NEUTRAL.mix(0.8).stroke_width(1)))?;
    }
    area.draw(&Rectangle::new([(l, t), (r, bt)], WHITE.mix(0.8).filled()))?;
    let s = style.pos(Pos::new(HPos::Left, VPos::Center));
    draw_text(area, text, &s, (l + LABEL_PAD, (t + bt) / 2))
}

/// Choose the inside corner for a legend (as [`best_corner`]) and report how
/// many `points` it covers there.
pub(crate) fn best_corner_cost(
    pos: LegendPosition,
    dim: (u32, u32),
    size: (i32, i32),
    points: &[(i32, i32)],
) -> ((i32, i32), usize) {
    let c = best_corner(pos, dim, size, points);
    let n = points
        .iter()
        .filter(|p| p.0 >= c.0 - 6 && p.0 <= c.0 + size.0 + 6 && p.1 >= c.1 - 6 && p.1 <= c.1 + size.1 + 6)
        .count();
    (c, n)
}

/// Draw a polyline (local pixels) with a contrasting halo underneath.
pub(crate) fn draw_halo_path<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    pts: Vec<(i32, i32)>,
    color: RGBColor,
    width: u32,
) -> DResult {
    let halo = contrasting(color);
    area.draw(&PathElement::new(pts.clone(), halo.mix(0.85).stroke_width(width + 3)))?;
    area.draw(&PathElement::new(pts, color.stroke_width(width)))?;
    Ok(())
}

/// Title lines with their styles: the first paragraph in `style`, later
/// paragraphs (after `\n`, e.g. a subtitle naming the run) in the regular
/// weight at the panel-title size when `style` is bold; each wrapped at
/// words to `max_w` pixels.
fn title_lines(title: &str, max_w: u32, style: &TextStyle<'static>) -> Vec<(String, TextStyle<'static>)> {
    let bold = matches!(style.font.get_style(), plotters::style::FontStyle::Bold);
    let mut out = Vec::new();
    for (k, para) in title.split('\n').enumerate() {
        let st = if k > 0 && bold { crate::fonts::subtitle_style() } else { style.clone() };
        for line in wrap_title(para, max_w, |t| crate::fonts::text_size(t, &st).0.max(0) as u32) {
            out.push((line, st.clone()));
        }
    }
    out
}

fn line_height(style: &TextStyle) -> i32 {
    (style.font.get_size() / crate::text::PLOTTERS_SIZE_PER_EM * 1.32).round() as i32
}

/// Height of the title strip [`split_title`] takes for `title` over a
/// width of `w` pixels.
pub(crate) fn title_height(title: &str, w: u32, style: &TextStyle<'static>) -> i32 {
    if title.is_empty() {
        return 12;
    }
    let lines = title_lines(title, w.saturating_sub(24), style);
    let em = style.font.get_size() / crate::text::PLOTTERS_SIZE_PER_EM;
    lines.iter().map(|(_, st)| line_height(st)).sum::<i32>() + (em * 0.8).round() as i32
}

/// Split a title strip off the top of `area` and draw `title` centred in
/// it (no-op for an empty title).
pub(crate) fn split_title<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    title: &str,
    style: &TextStyle<'static>,
) -> DResult<DrawingArea<DB, Shift>> {
    if title.is_empty() {
        return Ok(area.margin(12, 0, 0, 0));
    }
    let (w, _) = area.dim_in_pixel();
    let h = title_height(title, w, style);
    let (top, rest) = area.split_vertically(h);
    let em = style.font.get_size() / crate::text::PLOTTERS_SIZE_PER_EM;
    let mut y = (em * 0.5).round() as i32;
    for (line, st) in title_lines(title, w.saturating_sub(24), style) {
        let lh = line_height(&st);
        let s = st.pos(Pos::new(HPos::Center, VPos::Center));
        draw_text(&top, &line, &s, (w as i32 / 2, y + lh / 2))?;
        y += lh;
    }
    Ok(rest)
}

/// Splits a title into lines at `\n` and, where a line is wider than
/// `max_w` pixels (as `width` measures it), at word boundaries.
pub(crate) fn wrap_title(title: &str, max_w: u32, width: impl Fn(&str) -> u32) -> Vec<String> {
    let mut out = Vec::new();
    for para in title.split('\n') {
        let mut line = String::new();
        for word in para.split(' ') {
            let candidate = if line.is_empty() { word.to_string() } else { format!("{line} {word}") };
            if !line.is_empty() && width(&candidate) > max_w {
                out.push(std::mem::take(&mut line));
                line = word.to_string();
            } else {
                line = candidate;
            }
        }
        out.push(line);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn long_titles_wrap_at_words_and_newlines() {
        let w = |t: &str| t.len() as u32 * 10;
        assert_eq!(wrap_title("short", 100, w), vec!["short"]);
        assert_eq!(wrap_title("aaaa bbbb cccc", 95, w), vec!["aaaa bbbb", "cccc"]);
        assert_eq!(wrap_title("one\ntwo", 1000, w), vec!["one", "two"]);
        assert_eq!(wrap_title("unbreakablewordthatistoolong", 50, w), vec!["unbreakablewordthatistoolong"]);
    }

    #[test]
    fn clipping_keeps_inside_and_cuts_outside() {
        let xm = AxisMap::new(0.0, 10.0, false);
        let ym = AxisMap::new(0.0, 10.0, false);
        let pieces =
            clip_polyline(&[(1.0, 1.0), (5.0, 5.0), (15.0, 5.0), (f64::NAN, 1.0), (2.0, 2.0), (3.0, 3.0)], &xm, &ym);
        assert_eq!(pieces.len(), 2);
        assert_eq!(pieces[0], vec![(1.0, 1.0), (5.0, 5.0), (10.0, 5.0)]);
        assert_eq!(pieces[1], vec![(2.0, 2.0), (3.0, 3.0)]);
        let poly = clip_polygon(&[(-5.0, -5.0), (5.0, -5.0), (5.0, 5.0), (-5.0, 5.0)], &xm, &ym);
        assert!(poly.iter().all(|p| p.0 >= -1e-9 && p.1 >= -1e-9));
        assert!(!poly.is_empty());
    }

    #[test]
    fn tick_text() {
        assert_eq!(fmt_tick(-0.0, 1), "0.0");
        assert_eq!(fmt_tick(-1.5, 1), "\u{2212}1.5");
        assert_eq!(padded(Some((3.0, 3.0)), false, 0.05), (2.7, 3.3));
        assert_eq!(padded(Some((0.0, 0.0)), false, 0.05), (-1.0, 1.0));
    }

    #[test]
    fn dashes_alternate_on_and_off() {
        let pieces = dash_pieces(&[(0.0, 0.0), (100.0, 0.0)], Dash::Dashed);
        assert_eq!(pieces.len(), 6, "{pieces:?}");
        assert_eq!(pieces[0], vec![(0, 0), (12, 0)]);
        assert_eq!(pieces[1], vec![(19, 0), (31, 0)]);
        assert_ne!(Dash::nth(0).pattern(), Dash::nth(1).pattern());
        assert_eq!(dash_pieces(&[(0.0, 0.0), (10.0, 0.0)], Dash::Solid), vec![vec![(0, 0), (10, 0)]]);
    }
}
