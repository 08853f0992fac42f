//! Embedded fonts and the text sizes used by every figure.
//!
//! plotters (with the `ab_glyph` feature) has no access to system fonts: a
//! font must be registered under the family name before any text is laid
//! out, otherwise drawing fails with `FontUnavailable` — for SVG output too,
//! because text extents are measured with the font. [`ensure_fonts`]
//! registers Noto Sans (regular and bold) once per process; every figure in
//! this crate calls it before drawing, so callers only need it when they
//! draw with plotters directly. Figures saved by this crate draw their text
//! themselves from the same font (see `text.rs`): PNG text rasterised with
//! ab_glyph, SVG text as glyph outlines, so no SVG names a font.

use std::sync::Once;

use plotters::style::colors::BLACK;
use plotters::style::{register_font, FontDesc, FontFamily, FontStyle, TextStyle};

/// Title font size in pixels (em size, as CSS `font-size`).
pub const TITLE_PX: f64 = 28.0;
/// Panel (sub-figure) title font size in pixels.
pub const PANEL_TITLE_PX: f64 = 22.0;
/// Axis-label (axis description) font size in pixels.
pub const AXIS_LABEL_PX: f64 = 22.0;
/// Tick-label font size in pixels.
pub const TICK_PX: f64 = 18.0;
/// Legend font size in pixels.
pub const LEGEND_PX: f64 = 19.0;
/// Font size of point annotations (labels next to points) in pixels.
pub const ANNOTATION_PX: f64 = 18.0;

/// Family name under which the embedded font is registered.
pub const FAMILY: &str = "sans-serif";

static REGISTER: Once = Once::new();

/// Register the embedded Noto Sans font with plotters, exactly once per
/// process (thread-safe, cheap to call again).
///
/// It is registered as `"sans-serif"` (regular and bold) and, as a fallback
/// for code that asks for them, as `"serif"` and `"monospace"`.
pub fn ensure_fonts() {
    REGISTER.call_once(|| {
        for family in [FAMILY, "serif", "monospace"] {
            // The fonts are embedded at build time, so parsing cannot fail in
            // practice; if it somehow did, drawing reports FontUnavailable.
            let ok = register_font(family, FontStyle::Normal, ttf_noto_sans::REGULAR).is_ok()
                && register_font(family, FontStyle::Bold, ttf_noto_sans::BOLD).is_ok();
            debug_assert!(ok, "embedded Noto Sans failed to parse");
        }
    });
}

fn style(size_em_px: f64, font_style: FontStyle) -> TextStyle<'static> {
    FontDesc::new(FontFamily::SansSerif, size_em_px * crate::text::PLOTTERS_SIZE_PER_EM, font_style).color(&BLACK)
}

/// Bold title style.
pub(crate) fn title_style() -> TextStyle<'static> {
    style(TITLE_PX, FontStyle::Bold)
}

/// Subtitle style (later lines of a bold title): regular weight, panel-title size.
pub(crate) fn subtitle_style() -> TextStyle<'static> {
    style(PANEL_TITLE_PX, FontStyle::Normal)
}

/// Panel title style (regular weight, slightly smaller than the title).
pub(crate) fn panel_title_style() -> TextStyle<'static> {
    style(PANEL_TITLE_PX, FontStyle::Normal)
}

/// Axis description style.
pub(crate) fn axis_label_style() -> TextStyle<'static> {
    style(AXIS_LABEL_PX, FontStyle::Normal)
}

/// Tick label style.
pub(crate) fn tick_style() -> TextStyle<'static> {
    style(TICK_PX, FontStyle::Normal)
}

/// Legend entry style.
pub(crate) fn legend_style() -> TextStyle<'static> {
    style(LEGEND_PX, FontStyle::Normal)
}

/// Annotation style.
pub(crate) fn annotation_style() -> TextStyle<'static> {
    style(ANNOTATION_PX, FontStyle::Normal)
}

/// Width and height in pixels of `text` in `style` (as every backend of
/// this crate measures it; no drawing area needed).
pub(crate) fn text_size(text: &str, style: &TextStyle) -> (i32, i32) {
    let bold = matches!(style.font.get_style(), FontStyle::Bold);
    let (w, h) = crate::text::measure(text, style.font.get_size(), bold);
    (w as i32, h as i32)
}
