//! Axes drawn by this crate: tick positions (linear, log, or given values),
//! tick labels that never overlap, the plot frame and the axis
//! descriptions. plotters' mesh is not used: its log axes repeat each
//! decade (`10 * (1 + 9) == 100` is pushed twice) and it cannot put ticks
//! only at sampled values.

use plotters::coord::Shift;
use plotters::element::{PathElement, Rectangle};
use plotters::prelude::{DrawingArea, DrawingBackend};
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::{Color, FontTransform, ShapeStyle, TextStyle};

use crate::common::{draw_text, fmt_tick, AxisMap, DResult};
use crate::fonts::{axis_label_style, text_size, tick_style, AXIS_LABEL_PX, TICK_PX};
use crate::palette::BLACK;

/// Length of major tick marks in pixels (outward).
pub(crate) const TICK_LEN: i32 = 6;
const MINOR_LEN: i32 = 3;
/// Gap between a tick mark and its label.
const LABEL_GAP: i32 = 5;

/// One labelled (major) tick.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Tick {
    pub v: f64,
    pub label: String,
}

/// Where the ticks of one axis go.
#[derive(Debug, Clone, PartialEq, Default)]
pub(crate) struct Ticks {
    /// Major ticks (grid lines, tick marks, labels; a label may be empty).
    pub major: Vec<Tick>,
    /// Minor ticks (short marks only).
    pub minor: Vec<f64>,
}

/// How to choose the ticks of an axis.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum TickRule {
    /// About `n` nice ticks (1-2-5 steps; decades on log axes).
    Auto(usize),
    /// Exactly these values (those inside the range); labels thinned so
    /// they never overlap, marks kept at every value.
    At(Vec<f64>),
}

/// Values within `[lo, hi]` (with a relative tolerance), deduplicated.
fn inside(values: impl IntoIterator<Item = f64>, lo: f64, hi: f64) -> Vec<f64> {
    let tol = (hi - lo).abs() * 1e-9;
    let mut v: Vec<f64> = values.into_iter().filter(|v| v.is_finite() && *v >= lo - tol && *v <= hi + tol).collect();
    v.sort_by(f64::total_cmp);
    v.dedup_by(|a, b| (*a - *b).abs() <= tol.max(1e-12 * a.abs().max(b.abs())));
    v
}

/// Nice linear step for about `n` intervals over `span`, with its decimals.
fn nice_step(span: f64, n: usize) -> (f64, usize) {
    let raw = span / n.max(1) as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let (m, step) = [1.0, 2.0, 2.5, 5.0, 10.0]
        .iter()
        .map(|m| (*m, m * mag))
        .find(|(_, s)| *s >= raw * 0.999)
        .unwrap_or((10.0, 10.0 * mag));
    let extra = if m == 2.5 { 1.0 } else { 0.0 };
    let decimals = (-(step.log10() + 1e-9).floor() + extra).max(0.0) as usize;
    (step, decimals.min(10))
}

/// Linear ticks at multiples of a nice step (at least two when the span allows).
pub(crate) fn linear_values(lo: f64, hi: f64, n: usize) -> (Vec<f64>, usize) {
    let span = hi - lo;
    if span.is_nan() || span <= 0.0 || !span.is_finite() {
        return (vec![lo], 2);
    }
    let mut n = n.max(1);
    loop {
        let (step, d) = nice_step(span, n);
        let k0 = (lo / step - 1e-9).ceil() as i64;
        let k1 = (hi / step + 1e-9).floor() as i64;
        let vals: Vec<f64> = (k0..=k1.min(k0 + 1000))
            .map(|k| {
                let v = k as f64 * step;
                // Clean representation (0.30000000000000004 -> 0.3).
                format!("{v:.*}", d + 2).parse().unwrap_or(v)
            })
            .collect();
        if vals.len() >= 2 || n > 64 {
            return (vals, d);
        }
        n *= 2;
    }
}

/// `m × 10^e` exactly as the decimal literal would parse.
fn m_e(m: u32, e: i32) -> f64 {
    format!("{m}e{e}").parse().unwrap_or(f64::NAN)
}

fn log_candidates(lo: f64, hi: f64, mantissas: &[u32]) -> Vec<f64> {
    let e0 = lo.log10().floor() as i32 - 1;
    let e1 = hi.log10().ceil() as i32 + 1;
    inside((e0..=e1).flat_map(|e| mantissas.iter().map(move |&m| m_e(m, e))), lo, hi)
}

/// Format a log-axis label: plain numbers within 10⁻³..10⁵, else powers of
/// ten (decades) or `2e5`-style.
fn log_labels(values: &[f64]) -> Vec<String> {
    let plain = values.iter().all(|v| (1e-3..=1e4).contains(&v.abs()));
    // Noto Sans has no superscript minus: powers of ten only for v >= 1.
    let decades = values.iter().all(|v| (v.log10() - v.log10().round()).abs() < 1e-9 && *v >= 1.0);
    values
        .iter()
        .map(|&v| {
            if plain {
                shortest(v)
            } else if decades {
                let e = v.log10().round() as i32;
                format!("10{}", superscript(e))
            } else {
                let e = v.log10().floor() as i32;
                let m = (v / 10f64.powi(e) * 1000.0).round() / 1000.0;
                format!("{}e{}", shortest(m), e).replace('-', "\u{2212}")
            }
        })
        .collect()
}

fn superscript(n: i32) -> String {
    n.to_string()
        .chars()
        .map(|c| match c {
            '1' => '\u{00B9}',
            '2' => '\u{00B2}',
            '3' => '\u{00B3}',
            d => char::from_u32(0x2070 + d.to_digit(10).unwrap_or(0)).unwrap_or(d),
        })
        .collect()
}

/// Shortest decimal text of a value, with a proper minus sign.
pub(crate) fn shortest(v: f64) -> String {
    let v = if v == 0.0 { 0.0 } else { v };
    let s = format!("{}", (v * 1e12).round() / 1e12);
    s.replace('-', "\u{2212}")
}

/// Ticks of a log axis over `[lo, hi]` with at most about `n` labels:
/// decades (minor ticks at 2..9) when two or more decades fall inside,
/// else 1-2-5 mantissas, else every mantissa, else linear steps; always at
/// least two labelled ticks, never the same value twice.
pub(crate) fn log_ticks(lo: f64, hi: f64, n: usize) -> Ticks {
    let n = n.max(2);
    let all = log_candidates(lo, hi, &[1, 2, 3, 4, 5, 6, 7, 8, 9]);
    let decades = log_candidates(lo, hi, &[1]);
    let major: Vec<f64> = if decades.len() >= 2 {
        let one_two_five = log_candidates(lo, hi, &[1, 2, 5]);
        if decades.len() <= 2 && one_two_five.len() <= n {
            one_two_five
        } else {
            let k = decades.len().div_ceil(n).max(1);
            // Keep every k-th decade, anchored so 10^0 (or the first) stays.
            decades.iter().copied().enumerate().filter(|(i, _)| i % k == 0).map(|(_, v)| v).collect()
        }
    } else {
        let one_two_five = log_candidates(lo, hi, &[1, 2, 5]);
        if one_two_five.len() >= 2 && one_two_five.len() <= n {
            one_two_five
        } else if all.len() >= 2 && all.len() <= n {
            all.clone()
        } else if all.len() > n {
            // Many mantissas inside but few decades: thin the 1..9 set.
            let k = all.len().div_ceil(n);
            all.iter().copied().enumerate().filter(|(i, _)| i % k == 0).map(|(_, v)| v).collect()
        } else {
            // Less than a mantissa step wide: linear ticks inside.
            linear_values(lo, hi, n.min(5)).0
        }
    };
    let labels = if major.iter().all(|v| all.iter().any(|a| (a - v).abs() <= 1e-9 * v.abs())) {
        log_labels(&major)
    } else {
        let (_, d) = linear_values(lo, hi, n.min(5));
        major.iter().map(|&v| fmt_tick(v, d)).collect()
    };
    let minor = all.iter().copied().filter(|v| !major.iter().any(|m| (m - v).abs() <= 1e-9 * v.abs())).collect();
    Ticks { major: major.into_iter().zip(labels).map(|(v, label)| Tick { v, label }).collect(), minor }
}

/// Ticks of an axis from a rule.
pub(crate) fn ticks(lo: f64, hi: f64, log: bool, rule: &TickRule) -> Ticks {
    match rule {
        TickRule::Auto(n) if log => log_ticks(lo, hi, *n),
        TickRule::Auto(n) => {
            let (vals, d) = linear_values(lo, hi, *n);
            Ticks { major: vals.into_iter().map(|v| Tick { v, label: fmt_tick(v, d) }).collect(), minor: Vec::new() }
        }
        TickRule::At(values) => {
            let vals = inside(values.iter().copied(), lo.min(hi), lo.max(hi));
            Ticks { major: vals.into_iter().map(|v| Tick { v, label: shortest(v) }).collect(), minor: Vec::new() }
        }
    }
}

/// Auto ticks whose labels fit: fewer ticks until neighbouring labels are
/// at least `gap` pixels apart along an axis `len` pixels long. `extent`
/// gives a label's extent along the axis.
pub(crate) fn fitting_ticks(
    lo: f64,
    hi: f64,
    log: bool,
    rule: &TickRule,
    len: f64,
    extent: impl Fn(&str) -> f64,
) -> Ticks {
    let map = AxisMap::new(lo, hi, log);
    let fits = |t: &Ticks| {
        let mut last: Option<(f64, f64)> = None;
        for tk in t.major.iter().filter(|t| !t.label.is_empty()) {
            let p = map.fwd(tk.v) * len;
            let e = extent(&tk.label);
            if let Some((lp, le)) = last {
                if (p - lp).abs() < (e + le) / 2.0 + 10.0 {
                    return false;
                }
            }
            last = Some((p, e));
        }
        true
    };
    match rule {
        TickRule::Auto(n) => {
            let mut n = (*n).max(2);
            loop {
                let t = ticks(lo, hi, log, &TickRule::Auto(n));
                if n <= 2 || fits(&t) {
                    return t;
                }
                n -= 1;
            }
        }
        TickRule::At(_) => {
            let mut t = ticks(lo, hi, log, rule);
            thin_labels(&mut t, |v| map.fwd(v) * len, &extent);
            t
        }
    }
}

/// Blank labels that would overlap a neighbour: keep the first, then each
/// next label clear of the last kept; the last value is kept in place of its
/// predecessor when they collide.
pub(crate) fn thin_labels(t: &mut Ticks, pos: impl Fn(f64) -> f64, extent: &impl Fn(&str) -> f64) {
    let n = t.major.len();
    if n < 2 {
        return;
    }
    let clear = |a: &Tick, b: &Tick| (pos(a.v) - pos(b.v)).abs() >= (extent(&a.label) + extent(&b.label)) / 2.0 + 10.0;
    // A regular stride reads better than greedy gaps: the smallest k such
    // that every k-th label is clear of the next kept one.
    for k in 1..=n {
        let kept: Vec<usize> = (0..n).filter(|i| i % k == 0).collect();
        if kept.windows(2).all(|w| clear(&t.major[w[0]], &t.major[w[1]])) {
            // Labels off the stride come back where they touch neither
            // labelled neighbour (e.g. 30 between 24 and 36 when the
            // samples thin out).
            let mut shown: Vec<bool> = (0..n).map(|i| i % k == 0).collect();
            for i in 0..n {
                if shown[i] {
                    continue;
                }
                let prev = (0..i).rev().find(|&j| shown[j]);
                let next = (i + 1..n).find(|&j| shown[j]);
                let ok = prev.is_none_or(|j| clear(&t.major[j], &t.major[i]))
                    && next.is_none_or(|j| clear(&t.major[i], &t.major[j]));
                shown[i] = ok;
            }
            for (tk, show) in t.major.iter_mut().zip(shown) {
                if !show {
                    tk.label.clear();
                }
            }
            return;
        }
    }
}

/// The plot rectangle and data-to-pixel mapping, in the local pixels of the
/// area the axes are drawn on.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Frame {
    pub left: i32,
    pub top: i32,
    pub right: i32,
    pub bottom: i32,
    pub x: AxisMap,
    pub y: AxisMap,
}

impl Frame {
    /// Pixel of a data point (local to the area the frame belongs to).
    pub fn px(&self, x: f64, y: f64) -> (i32, i32) {
        let (a, b) = self.pxf(x, y);
        (a.round() as i32, b.round() as i32)
    }
    /// Sub-pixel position of a data point.
    pub fn pxf(&self, x: f64, y: f64) -> (f64, f64) {
        (
            f64::from(self.left) + self.x.fwd(x) * f64::from(self.right - self.left),
            f64::from(self.bottom) - self.y.fwd(y) * f64::from(self.bottom - self.top),
        )
    }
    pub fn width(&self) -> i32 {
        self.right - self.left
    }
    pub fn height(&self) -> i32 {
        self.bottom - self.top
    }
}

/// Width of the tick-label column of a y axis (labels, mark, gap).
pub(crate) fn y_ticks_width(t: &Ticks) -> i32 {
    let s = tick_style();
    t.major.iter().map(|tk| text_size(&tk.label, &s).0).max().unwrap_or(0) + TICK_LEN + LABEL_GAP + 4
}

/// Width taken by a rotated y axis description.
pub(crate) fn y_desc_width(has: bool) -> i32 {
    if has {
        (AXIS_LABEL_PX * 1.55) as i32
    } else {
        0
    }
}

/// Height of the x axis tick labels plus description.
pub(crate) fn x_axis_height(has_desc: bool) -> i32 {
    let desc = if has_desc { (AXIS_LABEL_PX * 1.6) as i32 } else { 0 };
    (TICK_PX * 1.35) as i32 + TICK_LEN + LABEL_GAP + desc + 6
}

/// What [`draw_axes`] draws besides ticks.
#[derive(Debug, Clone, Copy)]
pub(crate) struct AxesStyle<'a> {
    pub x_desc: &'a str,
    pub y_desc: &'a str,
    /// Light grid lines at major ticks.
    pub grid: bool,
    /// Draw tick labels on the y axis.
    pub y_labels: bool,
}

/// Draw grid, axis lines, tick marks, tick labels and axis descriptions.
/// The grid goes under whatever is drawn later; call [`draw_frame_lines`]
/// after the data to put the axis lines on top.
pub(crate) fn draw_axes<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    f: &Frame,
    xt: &Ticks,
    yt: &Ticks,
    style: AxesStyle,
) -> DResult {
    let (aw, ah) = area.dim_in_pixel();
    let grid = ShapeStyle { color: BLACK.mix(0.12), filled: false, stroke_width: 1 };
    let mark = BLACK.stroke_width(1);
    let ts = tick_style();
    let xs: Vec<(i32, &Tick)> = xt.major.iter().map(|t| (f.px(t.v, 0.0).0, t)).collect();
    let ys: Vec<(i32, &Tick)> = yt.major.iter().map(|t| (f.px(0.0, t.v).1, t)).collect();
    if style.grid {
        for &(x, _) in &xs {
            if x > f.left && x < f.right {
                area.draw(&PathElement::new(vec![(x, f.top), (x, f.bottom)], grid))?;
            }
        }
        for &(y, _) in &ys {
            if y > f.top && y < f.bottom {
                area.draw(&PathElement::new(vec![(f.left, y), (f.right, y)], grid))?;
            }
        }
    }
    for &(x, t) in &xs {
        area.draw(&PathElement::new(vec![(x, f.bottom), (x, f.bottom + TICK_LEN)], mark))?;
        let s = ts.pos(Pos::new(HPos::Center, VPos::Top));
        draw_text(area, &t.label, &s, (x, f.bottom + TICK_LEN + LABEL_GAP - 2))?;
    }
    for &v in &xt.minor {
        let x = f.px(v, 0.0).0;
        area.draw(&PathElement::new(vec![(x, f.bottom), (x, f.bottom + MINOR_LEN)], mark))?;
    }
    for &(y, t) in &ys {
        area.draw(&PathElement::new(vec![(f.left - TICK_LEN, y), (f.left, y)], mark))?;
        if style.y_labels {
            let s = ts.pos(Pos::new(HPos::Right, VPos::Center));
            draw_text(area, &t.label, &s, (f.left - TICK_LEN - LABEL_GAP, y))?;
        }
    }
    for &v in &yt.minor {
        let y = f.px(0.0, v).1;
        area.draw(&PathElement::new(vec![(f.left - MINOR_LEN, y), (f.left, y)], mark))?;
    }
    let ls = axis_label_style();
    if !style.x_desc.is_empty() {
        let s = ls.pos(Pos::new(HPos::Center, VPos::Bottom));
        let y = (f.bottom + x_axis_height(true) - 4).min(ah as i32 - 2);
        draw_text(area, style.x_desc, &s, ((f.left + f.right) / 2, y))?;
    }
    if !style.y_desc.is_empty() {
        let s: TextStyle = ls.transform(FontTransform::Rotate270).pos(Pos::new(HPos::Center, VPos::Top));
        let used = if style.y_labels { y_ticks_width(yt) } else { TICK_LEN + 4 };
        let x = (f.left - used - y_desc_width(true) + 2).max(0);
        draw_text(area, style.y_desc, &s, (x, (f.top + f.bottom) / 2))?;
    }
    let _ = aw;
    Ok(())
}

/// The axis lines (left and bottom) or a closed box, drawn over the data.
pub(crate) fn draw_frame_lines<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, f: &Frame, boxed: bool) -> DResult {
    if boxed {
        area.draw(&Rectangle::new(
            [(f.left, f.top), (f.right, f.bottom)],
            ShapeStyle { color: BLACK.to_rgba(), filled: false, stroke_width: 2 },
        ))?;
    } else {
        area.draw(&PathElement::new(
            vec![(f.left, f.top), (f.left, f.bottom), (f.right, f.bottom)],
            BLACK.stroke_width(2),
        ))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn labels(t: &Ticks) -> Vec<&str> {
        t.major.iter().map(|t| t.label.as_str()).filter(|l| !l.is_empty()).collect()
    }

    #[test]
    fn log_axes_have_two_labels_and_no_repeats() {
        for (lo, hi) in [(10.0, 100_000.0), (9.0, 4500.0), (150.0, 400.0), (101.0, 180.0), (0.02, 0.03), (5.0, 9.0)] {
            let t = log_ticks(lo, hi, 8);
            assert!(labels(&t).len() >= 2, "{lo}..{hi}: {:?}", t.major);
            let mut v: Vec<f64> = t.major.iter().map(|t| t.v).chain(t.minor.iter().copied()).collect();
            let n = v.len();
            v.sort_by(f64::total_cmp);
            v.dedup_by(|a, b| (*a - *b).abs() < 1e-9 * a.abs());
            assert_eq!(v.len(), n, "{lo}..{hi}: repeated tick in {:?} / {:?}", t.major, t.minor);
            assert!(t.major.iter().all(|t| t.v >= lo * (1.0 - 1e-9) && t.v <= hi * (1.0 + 1e-9)));
        }
        // plotters' log axis drew 100 twice over 10..1000.
        let t = log_ticks(9.0, 1100.0, 8);
        assert_eq!(t.major.iter().filter(|t| (t.v - 100.0).abs() < 1e-9).count(), 1);
        assert_eq!(
            labels(&log_ticks(10.0, 100_000.0, 8)),
            vec!["10\u{B9}", "10\u{B2}", "10\u{B3}", "10\u{2074}", "10\u{2075}"]
        );
        assert_eq!(labels(&log_ticks(9.0, 4500.0, 8)), vec!["10", "100", "1000"]);
        assert_eq!(labels(&log_ticks(1e-6, 1e2, 9))[..2], ["1e\u{2212}6", "1e\u{2212}5"]);
    }

    #[test]
    fn linear_ticks_are_nice_and_clean() {
        let (v, d) = linear_values(0.0, 1.0, 5);
        assert_eq!(v, vec![0.0, 0.2, 0.4, 0.6, 0.8, 1.0]);
        assert_eq!(d, 1);
        let (v, _) = linear_values(-0.026, 1.026, 5);
        assert_eq!(v.first(), Some(&0.0));
        assert_eq!(v.last(), Some(&1.0));
        let (v, _) = linear_values(0.95, 1.05, 2);
        assert!(v.len() >= 2);
        assert_eq!(linear_values(0.0, 2418.0, 10).1, 0, "250 steps need no decimals");
        assert_eq!(linear_values(0.0, 1.0, 4).1, 2, "0.25 steps need two");
        assert_eq!(linear_values(0.0, 10.0, 4).1, 1, "2.5 steps need one");
    }

    #[test]
    fn ticks_at_values_are_kept_and_labels_thinned() {
        let offsets: Vec<f64> = (0..=24).chain([30, 36]).map(f64::from).collect();
        let t = fitting_ticks(-0.5, 39.0, false, &TickRule::At(offsets.clone()), 300.0, |s| 9.0 * s.len() as f64);
        assert_eq!(t.major.len(), offsets.len(), "a mark at every sampled value");
        let shown = labels(&t);
        assert!(shown.len() >= 2 && shown.len() < offsets.len(), "{shown:?}");
        assert_eq!(shown[0], "0");
        assert!(shown.contains(&"30") && shown.contains(&"36"), "sparse samples keep their labels: {shown:?}");
        // Wide enough: every label.
        let t = fitting_ticks(-0.5, 39.0, false, &TickRule::At(offsets.clone()), 3000.0, |s| 9.0 * s.len() as f64);
        assert_eq!(labels(&t).len(), offsets.len());
    }
}
