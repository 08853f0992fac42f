//! Text layout and rendering with the embedded Noto Sans, independent of
//! plotters' own glyph drawing.
//!
//! plotters 0.3.7's `ab_glyph` text drawing puts each glyph's ink at the
//! pen position and drops the glyph's left side bearing
//! (`OutlinedGlyph::px_bounds().min.x`), so a glyph with a small bearing
//! after one with a large bearing gets a visible gap: "poin t", "coun t"
//! (worst in bold, whose bearings differ more). The backends of this crate
//! (see the backend module) therefore draw all text themselves from the
//! same layout: PNG text is rasterised here with ab_glyph at the true glyph
//! positions, SVG text is written as glyph outlines (`<path>`s referenced
//! by `<use>`), so SVGs need no font at all.
//!
//! Sizes are plotters font sizes: the font's full height (ascender −
//! descender) in pixels, i.e. [`PLOTTERS_SIZE_PER_EM`] × the
//! em size; widths are the sum of advances plus kerning, exactly as
//! plotters measures text, so layouts computed with either agree.

use std::sync::OnceLock;

use ab_glyph::{point, Font, FontRef, GlyphId, OutlineCurve, PxScale, ScaleFont};
use plotters_backend::text_anchor::{HPos, Pos, VPos};
use plotters_backend::FontTransform;

/// plotters' ab_glyph backend treats a font size as the font's full height
/// (ascender − descender), which for Noto Sans is 1.362 em; multiplying by
/// this makes the sizes above true em sizes (CSS `font-size`).
pub(crate) const PLOTTERS_SIZE_PER_EM: f64 = (2189.0 + 600.0) / 2048.0;

static FONTS: OnceLock<[FontRef<'static>; 2]> = OnceLock::new();

/// The embedded regular (`bold == false`) or bold face.
pub(crate) fn face(bold: bool) -> &'static FontRef<'static> {
    let fonts = FONTS.get_or_init(|| {
        [
            FontRef::try_from_slice(ttf_noto_sans::REGULAR).expect("embedded Noto Sans Regular parses"),
            FontRef::try_from_slice(ttf_noto_sans::BOLD).expect("embedded Noto Sans Bold parses"),
        ]
    });
    &fonts[usize::from(bold)]
}

/// One line of text laid out at a size: glyphs with their pen positions.
#[derive(Debug, Clone)]
pub(crate) struct Run {
    /// Glyph and pen x in pixels from the start of the line.
    pub glyphs: Vec<(GlyphId, f32)>,
    /// Advance width in pixels.
    pub width: f32,
    /// plotters font size (full font height in pixels).
    pub size: f32,
    /// Bold face.
    pub bold: bool,
}

impl Run {
    /// Em size in pixels.
    pub fn em(&self) -> f32 {
        self.size / PLOTTERS_SIZE_PER_EM as f32
    }

    /// Offset from the anchor point to the start of the baseline, in the
    /// text's own (unrotated) frame, for the anchor `pos`.
    ///
    /// The text box is `size / 1.24` high (as plotters measures it) with the
    /// baseline placed so capitals and descenders sit centred in it;
    /// `VPos::Center` centres the capital height on the anchor, which is
    /// what looks centred for numbers and labels.
    pub fn anchor_offset(&self, pos: Pos) -> (f32, f32) {
        let em = self.em();
        let dx = match pos.h_pos {
            HPos::Left => 0.0,
            HPos::Center => -self.width / 2.0,
            HPos::Right => -self.width,
        };
        let box_h = self.size / 1.24;
        let top_baseline = 0.786 * em;
        let dy = match pos.v_pos {
            VPos::Top => top_baseline,
            VPos::Center => 0.36 * em,
            VPos::Bottom => top_baseline - box_h,
        };
        (dx, dy)
    }
}

/// Lay out `text` (one line; control characters are skipped) at plotters
/// size `size`.
pub(crate) fn layout(text: &str, size: f64, bold: bool) -> Run {
    let font = face(bold);
    let scaled = font.as_scaled(PxScale::from(size as f32));
    let mut glyphs = Vec::with_capacity(text.len());
    let mut x = 0f32;
    let mut prev: Option<GlyphId> = None;
    for c in text.chars().filter(|c| !c.is_control()) {
        let id = scaled.glyph_id(c);
        if let Some(p) = prev {
            x += scaled.kern(p, id);
        }
        glyphs.push((id, x));
        x += scaled.h_advance(id);
        prev = Some(id);
    }
    Run { glyphs, width: x, size: size as f32, bold }
}

/// Width and height in pixels as plotters reports them (height = size / 1.24).
pub(crate) fn measure(text: &str, size: f64, bold: bool) -> (u32, u32) {
    let run = layout(text, size, bold);
    (run.width.round().max(0.0) as u32, (size / 1.24) as u32)
}

/// Rotation in degrees for SVG `rotate()` matching plotters' `FontTransform::transform`.
pub(crate) fn rotation_degrees(t: &FontTransform) -> i32 {
    match t {
        FontTransform::None => 0,
        FontTransform::Rotate90 => 90,
        FontTransform::Rotate180 => 180,
        FontTransform::Rotate270 => -90,
    }
}

/// Rasterise a run: calls `plot(x, y, coverage)` for every covered pixel
/// (backend pixel coordinates), coverage summed over overlapping glyphs
/// and clamped to 1. `at` is the anchor point.
pub(crate) fn rasterize(
    run: &Run,
    anchor: Pos,
    transform: &FontTransform,
    at: (i32, i32),
    mut plot: impl FnMut(i32, i32, f32),
) {
    let font = face(run.bold);
    let scale = PxScale::from(run.size);
    let (dx, dy) = run.anchor_offset(anchor);
    let outlined: Vec<_> = run
        .glyphs
        .iter()
        .filter_map(|&(id, x)| font.outline_glyph(id.with_scale_and_position(scale, point(dx + x, dy))))
        .collect();
    if outlined.is_empty() {
        return;
    }
    let (mut x0, mut y0, mut x1, mut y1) = (i32::MAX, i32::MAX, i32::MIN, i32::MIN);
    for g in &outlined {
        let b = g.px_bounds();
        x0 = x0.min(b.min.x.floor() as i32);
        y0 = y0.min(b.min.y.floor() as i32);
        x1 = x1.max(b.max.x.ceil() as i32);
        y1 = y1.max(b.max.y.ceil() as i32);
    }
    let (w, h) = ((x1 - x0).max(0) as usize, (y1 - y0).max(0) as usize);
    if w == 0 || h == 0 || w * h > 64_000_000 {
        return;
    }
    let mut cov = vec![0f32; w * h];
    for g in &outlined {
        let b = g.px_bounds();
        let (ox, oy) = (b.min.x.floor() as i32 - x0, b.min.y.floor() as i32 - y0);
        g.draw(|gx, gy, c| {
            let (px, py) = (ox + gx as i32, oy + gy as i32);
            if px >= 0 && py >= 0 && (px as usize) < w && (py as usize) < h {
                let k = py as usize * w + px as usize;
                cov[k] = (cov[k] + c).min(1.0);
            }
        });
    }
    for py in 0..h {
        for px in 0..w {
            let c = cov[py * w + px];
            if c <= 0.0 {
                continue;
            }
            // Pixel (lx, ly) covers [lx, lx+1] x [ly, ly+1]; its image under a
            // quarter turn is the pixel whose top-left corner is the image of
            // the corner that ends up top-left.
            let (lx, ly) = (x0 + px as i32, y0 + py as i32);
            let (rx, ry) = match transform {
                FontTransform::None => (lx, ly),
                FontTransform::Rotate90 => (-ly - 1, lx),
                FontTransform::Rotate180 => (-lx - 1, -ly - 1),
                FontTransform::Rotate270 => (ly, -lx - 1),
            };
            plot(at.0 + rx, at.1 + ry, c);
        }
    }
}

/// SVG path data (`d`) of a glyph in font units, y up.
pub(crate) fn glyph_path(bold: bool, id: GlyphId) -> Option<String> {
    let outline = face(bold).outline(id)?;
    let mut d = String::new();
    let mut last: Option<ab_glyph::Point> = None;
    let n = |v: f32| {
        let r = (v * 2.0).round() / 2.0;
        if r.fract() == 0.0 {
            format!("{}", r as i64)
        } else {
            format!("{r:.1}")
        }
    };
    for c in &outline.curves {
        let (start, end) = match c {
            OutlineCurve::Line(a, b) => (*a, *b),
            OutlineCurve::Quad(a, _, b) => (*a, *b),
            OutlineCurve::Cubic(a, _, _, b) => (*a, *b),
        };
        if last != Some(start) {
            if last.is_some() {
                d.push('Z');
            }
            d.push_str(&format!("M{} {}", n(start.x), n(start.y)));
        }
        match c {
            OutlineCurve::Line(_, b) => d.push_str(&format!("L{} {}", n(b.x), n(b.y))),
            OutlineCurve::Quad(_, c1, b) => d.push_str(&format!("Q{} {} {} {}", n(c1.x), n(c1.y), n(b.x), n(b.y))),
            OutlineCurve::Cubic(_, c1, c2, b) => {
                d.push_str(&format!("C{} {} {} {} {} {}", n(c1.x), n(c1.y), n(c2.x), n(c2.y), n(b.x), n(b.y)))
            }
        }
        last = Some(end);
    }
    if !d.is_empty() {
        d.push('Z');
    }
    Some(d)
}

/// Font units per pixel at plotters size `size`.
pub(crate) fn units_per_px(bold: bool, size: f32) -> f32 {
    face(bold).height_unscaled() / size
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Ink extents of a run's glyphs in pixels, per glyph.
    fn ink(text: &str, bold: bool) -> Vec<(f32, f32)> {
        let run = layout(text, 38.0, bold);
        let font = face(bold);
        run.glyphs
            .iter()
            .filter_map(|&(id, x)| {
                font.outline_glyph(id.with_scale_and_position(PxScale::from(38.0), point(x, 0.0)))
                    .map(|g| (g.px_bounds().min.x, g.px_bounds().max.x))
            })
            .collect()
    }

    #[test]
    fn letter_gaps_follow_the_font_not_the_bearings() {
        // "poin t": with the left bearing dropped, the n-t gap was about
        // (lsb(n) - lsb(t)) wider than the font says. Laid out here, the
        // gap between the ink of n and of t is the font's own side bearings
        // (small), no larger than the i-n gap plus a pixel.
        for bold in [false, true] {
            let g = ink("point", bold);
            let gap = |a: usize| g[a + 1].0 - g[a].1;
            assert!(gap(3) < gap(2) + 1.5, "bold={bold}: n-t gap {} vs i-n gap {}", gap(3), gap(2));
        }
    }

    #[test]
    fn measure_matches_layout_width() {
        let (w, h) = measure("offset (in)", 30.0, false);
        assert!((w as f32 - layout("offset (in)", 30.0, false).width).abs() <= 0.5);
        assert_eq!(h, (30.0 / 1.24) as u32);
        assert!(measure("title", 30.0, true).0 >= measure("title", 30.0, false).0);
    }

    #[test]
    fn superscripts_used_by_log_axes_exist() {
        for c in [
            '\u{2070}', '\u{00B9}', '\u{00B2}', '\u{00B3}', '\u{2074}', '\u{2079}', '\u{2212}', '\u{2013}', '\u{03C3}',
            '\u{00B1}', '\u{00D7}',
        ] {
            assert_ne!(face(false).glyph_id(c).0, 0, "{c:?} missing from Noto Sans");
        }
        // No superscript minus: log axes write 1e−6 instead.
        assert_eq!(face(false).glyph_id('\u{207B}').0, 0);
    }

    #[test]
    fn glyph_paths_exist_for_letters() {
        let id = face(false).glyph_id('o');
        let d = glyph_path(false, id).unwrap();
        // 'o' has two contours.
        assert_eq!(d.matches('M').count(), 2, "{d}");
        assert!(glyph_path(false, face(false).glyph_id(' ')).unwrap_or_default().is_empty());
    }
}
