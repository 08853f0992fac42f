//! The two drawing backends figures are saved with.
//!
//! - [`PngCanvas`] wraps plotters' `BitMapBackend` and draws text itself
//!   (see [`crate::text`]) so glyphs sit where the font puts them.
//! - [`SvgCanvas`] writes SVG directly: text as glyph outlines (each glyph
//!   defined once as a `<path>` in `<defs>` and placed with `<use>`), so
//!   the file renders identically without any font installed, and dense
//!   colour maps as one embedded PNG `<image>` instead of a `<rect>` per
//!   cell (see [`draw_image`]).
//!
//! Both measure text with the same layout, so PNG and SVG agree.

use std::cell::{Cell, RefCell};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::{BitMapBackend, DrawingArea, DrawingBackend};
use plotters_backend::{
    BackendColor, BackendCoord, BackendStyle, BackendTextStyle, DrawingErrorKind, FontStyle as BFontStyle,
};

use crate::error::DrawError;
use crate::text;

/// Which of this crate's backends is drawing on this thread, if any.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Kind {
    Png,
    Svg,
}

thread_local! {
    static ACTIVE: Cell<Option<Kind>> = const { Cell::new(None) };
    static PENDING_IMAGE: RefCell<Option<ScaledImage>> = const { RefCell::new(None) };
}

/// Marks this thread as drawing with `kind` until dropped.
pub(crate) struct ActiveGuard(Option<Kind>);

impl ActiveGuard {
    pub(crate) fn new(kind: Kind) -> Self {
        ActiveGuard(ACTIVE.with(|a| a.replace(Some(kind))))
    }
}

impl Drop for ActiveGuard {
    fn drop(&mut self) {
        ACTIVE.with(|a| a.set(self.0));
    }
}

/// The backend of this crate drawing on this thread (None for a caller's
/// own backend).
#[allow(dead_code)] // used by the heat map's dense path
pub(crate) fn active() -> Option<Kind> {
    ACTIVE.with(Cell::get)
}

/// An RGB image to be drawn scaled into a rectangle.
#[derive(Debug, Clone)]
pub(crate) struct ScaledImage {
    pub width: u32,
    pub height: u32,
    pub rgb: Vec<u8>,
    /// Target rectangle in backend pixels: top-left and size.
    pub at: (i32, i32),
    pub size: (u32, u32),
}

/// Draw `image` scaled into its target rectangle. Only this crate's SVG
/// backend keeps it as an image; callers check [`active`] first and draw
/// cells otherwise. Returns false (drawing nothing) on other backends.
#[allow(dead_code)]
pub(crate) fn draw_image<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    image: ScaledImage,
) -> Result<bool, DrawError> {
    if active() != Some(Kind::Svg) {
        return Ok(false);
    }
    let base = area.get_base_pixel();
    let local = (image.at.0 - base.0, image.at.1 - base.1);
    PENDING_IMAGE.with(|p| *p.borrow_mut() = Some(image));
    // A 1 x 1 blit carries the call to the backend in drawing order; the
    // SVG backend takes the pending image instead of the pixel.
    let result = area.draw(
        &plotters::element::BitMapElement::<_>::with_owned_buffer(local, (1, 1), vec![0, 0, 0])
            .ok_or_else(|| DrawError::Backend("image buffer".into()))?,
    );
    PENDING_IMAGE.with(|p| p.borrow_mut().take());
    result?;
    Ok(true)
}

fn is_bold<S: BackendTextStyle>(style: &S) -> bool {
    matches!(style.style(), BFontStyle::Bold)
}

// ---------------------------------------------------------------- PNG

/// plotters' bitmap backend with this crate's text drawing.
pub(crate) struct PngCanvas<'a> {
    inner: BitMapBackend<'a>,
}

impl<'a> PngCanvas<'a> {
    pub(crate) fn new(path: &'a Path, size: (u32, u32)) -> Self {
        PngCanvas { inner: BitMapBackend::new(path, size) }
    }

    /// Draw into an RGB buffer (tests).
    #[cfg(test)]
    pub(crate) fn with_buffer(buf: &'a mut [u8], size: (u32, u32)) -> Self {
        PngCanvas { inner: BitMapBackend::with_buffer(buf, size) }
    }
}

type BmErr = <BitMapBackend<'static> as DrawingBackend>::ErrorType;

impl DrawingBackend for PngCanvas<'_> {
    type ErrorType = BmErr;

    fn get_size(&self) -> (u32, u32) {
        self.inner.get_size()
    }
    fn ensure_prepared(&mut self) -> Result<(), DrawingErrorKind<BmErr>> {
        self.inner.ensure_prepared()
    }
    fn present(&mut self) -> Result<(), DrawingErrorKind<BmErr>> {
        self.inner.present()
    }
    fn draw_pixel(&mut self, point: BackendCoord, color: BackendColor) -> Result<(), DrawingErrorKind<BmErr>> {
        self.inner.draw_pixel(point, color)
    }
    fn draw_line<S: BackendStyle>(
        &mut self,
        from: BackendCoord,
        to: BackendCoord,
        style: &S,
    ) -> Result<(), DrawingErrorKind<BmErr>> {
        self.inner.draw_line(from, to, style)
    }
    fn draw_rect<S: BackendStyle>(
        &mut self,
        upper_left: BackendCoord,
        bottom_right: BackendCoord,
        style: &S,
        fill: bool,
    ) -> Result<(), DrawingErrorKind<BmErr>> {
        self.inner.draw_rect(upper_left, bottom_right, style, fill)
    }
    fn draw_path<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        path: I,
        style: &S,
    ) -> Result<(), DrawingErrorKind<BmErr>> {
        self.inner.draw_path(path, style)
    }
    fn draw_circle<S: BackendStyle>(
        &mut self,
        center: BackendCoord,
        radius: u32,
        style: &S,
        fill: bool,
    ) -> Result<(), DrawingErrorKind<BmErr>> {
        self.inner.draw_circle(center, radius, style, fill)
    }
    fn fill_polygon<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        vert: I,
        style: &S,
    ) -> Result<(), DrawingErrorKind<BmErr>> {
        self.inner.fill_polygon(vert, style)
    }
    fn draw_text<TStyle: BackendTextStyle>(
        &mut self,
        text: &str,
        style: &TStyle,
        pos: BackendCoord,
    ) -> Result<(), DrawingErrorKind<BmErr>> {
        let color = style.color();
        if color.alpha == 0.0 || text.is_empty() {
            return Ok(());
        }
        let run = text::layout(text, style.size(), is_bold(style));
        let mut result = Ok(());
        text::rasterize(&run, style.anchor(), &style.transform(), pos, |x, y, c| {
            if result.is_ok() {
                result = self.inner.draw_pixel((x, y), color.mix(f64::from(c)));
            }
        });
        result
    }
    fn estimate_text_size<TStyle: BackendTextStyle>(
        &self,
        text: &str,
        style: &TStyle,
    ) -> Result<(u32, u32), DrawingErrorKind<BmErr>> {
        Ok(text::measure(text, style.size(), is_bold(style)))
    }
    fn blit_bitmap(&mut self, pos: BackendCoord, size: (u32, u32), src: &[u8]) -> Result<(), DrawingErrorKind<BmErr>> {
        self.inner.blit_bitmap(pos, size, src)
    }
}

// ---------------------------------------------------------------- SVG

/// Error type of [`SvgCanvas`] (it cannot fail; PNG encoding of an
/// embedded image is the only fallible step).
#[derive(Debug)]
pub(crate) struct SvgError(String);

impl std::fmt::Display for SvgError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for SvgError {}

/// An SVG writer: text as glyph outlines, dense maps as embedded PNGs.
pub(crate) struct SvgCanvas<'a> {
    out: &'a mut String,
    size: (u32, u32),
    body: String,
    /// (bold, glyph id) -> (def id, path data).
    glyphs: BTreeMap<(bool, u16), (usize, String)>,
    finished: bool,
}

impl<'a> SvgCanvas<'a> {
    pub(crate) fn new(out: &'a mut String, size: (u32, u32)) -> Self {
        SvgCanvas { out, size, body: String::new(), glyphs: BTreeMap::new(), finished: false }
    }

    fn finish(&mut self) {
        if self.finished {
            return;
        }
        self.finished = true;
        let (w, h) = self.size;
        let mut s = String::with_capacity(self.body.len() + 64 * self.glyphs.len() + 512);
        let _ = writeln!(
            s,
            "<svg xmlns=\"http://www.w3.org/2000/svg\" xmlns:xlink=\"http://www.w3.org/1999/xlink\" \
             width=\"{w}\" height=\"{h}\" viewBox=\"0 0 {w} {h}\">"
        );
        if !self.glyphs.is_empty() {
            s.push_str("<defs>\n");
            let mut defs: Vec<&(usize, String)> = self.glyphs.values().collect();
            defs.sort_by_key(|d| d.0);
            for (id, d) in defs {
                let _ = writeln!(s, "<path id=\"g{id}\" d=\"{d}\"/>");
            }
            s.push_str("</defs>\n");
        }
        s.push_str(&self.body);
        s.push_str("</svg>\n");
        *self.out = s;
    }

    fn glyph_ref(&mut self, bold: bool, id: ab_glyph::GlyphId) -> Option<usize> {
        let key = (bold, id.0);
        if let Some((n, d)) = self.glyphs.get(&key) {
            return (!d.is_empty()).then_some(*n);
        }
        let d = text::glyph_path(bold, id).unwrap_or_default();
        let n = self.glyphs.len();
        let empty = d.is_empty();
        self.glyphs.insert(key, (n, d));
        (!empty).then_some(n)
    }
}

impl Drop for SvgCanvas<'_> {
    fn drop(&mut self) {
        self.finish();
    }
}

fn color_attr(c: BackendColor) -> String {
    format!("#{:02X}{:02X}{:02X}", c.rgb.0, c.rgb.1, c.rgb.2)
}

fn opacity_attr(name: &str, c: BackendColor) -> String {
    if c.alpha >= 1.0 {
        String::new()
    } else {
        format!(" {name}=\"{:.3}\"", c.alpha.max(0.0))
    }
}

/// Escape text for an XML attribute.
pub(crate) fn xml_escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            c if c.is_control() => out.push(' '),
            c => out.push(c),
        }
    }
    out
}

fn points_attr(pts: impl IntoIterator<Item = BackendCoord>) -> String {
    let mut s = String::new();
    for (i, (x, y)) in pts.into_iter().enumerate() {
        if i > 0 {
            s.push(' ');
        }
        let _ = write!(s, "{x},{y}");
    }
    s
}

fn base64(data: &[u8]) -> String {
    const T: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::with_capacity(data.len().div_ceil(3) * 4);
    for chunk in data.chunks(3) {
        let b = [chunk[0], *chunk.get(1).unwrap_or(&0), *chunk.get(2).unwrap_or(&0)];
        let n = (u32::from(b[0]) << 16) | (u32::from(b[1]) << 8) | u32::from(b[2]);
        out.push(T[(n >> 18) as usize & 63] as char);
        out.push(T[(n >> 12) as usize & 63] as char);
        out.push(if chunk.len() > 1 { T[(n >> 6) as usize & 63] as char } else { '=' });
        out.push(if chunk.len() > 2 { T[n as usize & 63] as char } else { '=' });
    }
    out
}

/// Encode an RGB image as PNG (deterministic: fixed compression settings).
pub(crate) fn encode_png(width: u32, height: u32, rgb: &[u8]) -> Result<Vec<u8>, String> {
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, width, height);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        enc.set_compression(png::Compression::Best);
        enc.set_filter(png::FilterType::Paeth);
        let mut w = enc.write_header().map_err(|e| e.to_string())?;
        w.write_image_data(rgb).map_err(|e| e.to_string())?;
    }
    Ok(out)
}

impl DrawingBackend for SvgCanvas<'_> {
    type ErrorType = SvgError;

    fn get_size(&self) -> (u32, u32) {
        self.size
    }
    fn ensure_prepared(&mut self) -> Result<(), DrawingErrorKind<SvgError>> {
        Ok(())
    }
    fn present(&mut self) -> Result<(), DrawingErrorKind<SvgError>> {
        self.finish();
        Ok(())
    }
    fn draw_pixel(&mut self, (x, y): BackendCoord, color: BackendColor) -> Result<(), DrawingErrorKind<SvgError>> {
        if color.alpha == 0.0 {
            return Ok(());
        }
        let _ = writeln!(
            self.body,
            "<rect x=\"{x}\" y=\"{y}\" width=\"1\" height=\"1\" fill=\"{}\"{}/>",
            color_attr(color),
            opacity_attr("fill-opacity", color)
        );
        Ok(())
    }
    fn draw_line<S: BackendStyle>(
        &mut self,
        from: BackendCoord,
        to: BackendCoord,
        style: &S,
    ) -> Result<(), DrawingErrorKind<SvgError>> {
        let c = style.color();
        if c.alpha == 0.0 {
            return Ok(());
        }
        let _ = writeln!(
            self.body,
            "<line x1=\"{}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" stroke=\"{}\" stroke-width=\"{}\"{}/>",
            from.0,
            from.1,
            to.0,
            to.1,
            color_attr(c),
            style.stroke_width(),
            opacity_attr("stroke-opacity", c)
        );
        Ok(())
    }
    fn draw_rect<S: BackendStyle>(
        &mut self,
        ul: BackendCoord,
        br: BackendCoord,
        style: &S,
        fill: bool,
    ) -> Result<(), DrawingErrorKind<SvgError>> {
        let c = style.color();
        if c.alpha == 0.0 {
            return Ok(());
        }
        let (w, h) = (br.0 - ul.0, br.1 - ul.1);
        if fill {
            let _ = writeln!(
                self.body,
                "<rect x=\"{}\" y=\"{}\" width=\"{w}\" height=\"{h}\" fill=\"{}\"{}/>",
                ul.0,
                ul.1,
                color_attr(c),
                opacity_attr("fill-opacity", c)
            );
        } else {
            let _ = writeln!(
                self.body,
                "<rect x=\"{}\" y=\"{}\" width=\"{w}\" height=\"{h}\" fill=\"none\" stroke=\"{}\" stroke-width=\"{}\"{}/>",
                ul.0,
                ul.1,
                color_attr(c),
                style.stroke_width(),
                opacity_attr("stroke-opacity", c)
            );
        }
        Ok(())
    }
    fn draw_path<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        path: I,
        style: &S,
    ) -> Result<(), DrawingErrorKind<SvgError>> {
        let c = style.color();
        if c.alpha == 0.0 {
            return Ok(());
        }
        let _ = writeln!(
            self.body,
            "<polyline fill=\"none\" stroke=\"{}\" stroke-width=\"{}\" stroke-linejoin=\"round\"{} points=\"{}\"/>",
            color_attr(c),
            style.stroke_width(),
            opacity_attr("stroke-opacity", c),
            points_attr(path)
        );
        Ok(())
    }
    fn draw_circle<S: BackendStyle>(
        &mut self,
        center: BackendCoord,
        radius: u32,
        style: &S,
        fill: bool,
    ) -> Result<(), DrawingErrorKind<SvgError>> {
        let c = style.color();
        if c.alpha == 0.0 {
            return Ok(());
        }
        if fill {
            let _ = writeln!(
                self.body,
                "<circle cx=\"{}\" cy=\"{}\" r=\"{radius}\" fill=\"{}\"{}/>",
                center.0,
                center.1,
                color_attr(c),
                opacity_attr("fill-opacity", c)
            );
        } else {
            let _ = writeln!(
                self.body,
                "<circle cx=\"{}\" cy=\"{}\" r=\"{radius}\" fill=\"none\" stroke=\"{}\" stroke-width=\"{}\"{}/>",
                center.0,
                center.1,
                color_attr(c),
                style.stroke_width(),
                opacity_attr("stroke-opacity", c)
            );
        }
        Ok(())
    }
    fn fill_polygon<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        vert: I,
        style: &S,
    ) -> Result<(), DrawingErrorKind<SvgError>> {
        let c = style.color();
        if c.alpha == 0.0 {
            return Ok(());
        }
        let _ = writeln!(
            self.body,
            "<polygon fill=\"{}\"{} points=\"{}\"/>",
            color_attr(c),
            opacity_attr("fill-opacity", c),
            points_attr(vert)
        );
        Ok(())
    }
    fn draw_text<TStyle: BackendTextStyle>(
        &mut self,
        txt: &str,
        style: &TStyle,
        pos: BackendCoord,
    ) -> Result<(), DrawingErrorKind<SvgError>> {
        let color = style.color();
        if color.alpha == 0.0 || txt.trim().is_empty() {
            return Ok(());
        }
        let bold = is_bold(style);
        let run = text::layout(txt, style.size(), bold);
        let (dx, dy) = run.anchor_offset(style.anchor());
        let upp = text::units_per_px(bold, run.size);
        let s = 1.0 / upp;
        let rot = text::rotation_degrees(&style.transform());
        let mut uses = String::new();
        for &(id, x) in &run.glyphs {
            if let Some(n) = self.glyph_ref(bold, id) {
                let xu = ((dx + x) * upp).round() as i64;
                let _ = write!(uses, "<use xlink:href=\"#g{n}\" x=\"{xu}\"/>");
            }
        }
        if uses.is_empty() {
            return Ok(());
        }
        let rotate = if rot == 0 { String::new() } else { format!(" rotate({rot})") };
        let _ = writeln!(
            self.body,
            "<g aria-label=\"{}\" fill=\"{}\"{} transform=\"translate({} {}){rotate} translate(0 {:.2}) scale({s:.6} -{s:.6})\">{uses}</g>",
            xml_escape(txt),
            color_attr(color),
            opacity_attr("fill-opacity", color),
            pos.0,
            pos.1,
            dy,
        );
        Ok(())
    }
    fn estimate_text_size<TStyle: BackendTextStyle>(
        &self,
        text: &str,
        style: &TStyle,
    ) -> Result<(u32, u32), DrawingErrorKind<SvgError>> {
        Ok(text::measure(text, style.size(), is_bold(style)))
    }
    fn blit_bitmap(
        &mut self,
        pos: BackendCoord,
        (iw, ih): (u32, u32),
        src: &[u8],
    ) -> Result<(), DrawingErrorKind<SvgError>> {
        let pending = PENDING_IMAGE.with(|p| p.borrow_mut().take());
        let (img, at, size) = match pending {
            Some(p) => {
                let at = p.at;
                let size = p.size;
                ((p.width, p.height, p.rgb), at, size)
            }
            None => ((iw, ih, src.to_vec()), pos, (iw, ih)),
        };
        let png = encode_png(img.0, img.1, &img.2).map_err(|e| DrawingErrorKind::DrawingError(SvgError(e)))?;
        let _ = writeln!(
            self.body,
            "<image x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" preserveAspectRatio=\"none\" \
             image-rendering=\"optimizeSpeed\" \
             xlink:href=\"data:image/png;base64,{}\"/>",
            at.0,
            at.1,
            size.0,
            size.1,
            base64(&png)
        );
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_matches_rfc4648_vectors() {
        assert_eq!(base64(b""), "");
        assert_eq!(base64(b"f"), "Zg==");
        assert_eq!(base64(b"fo"), "Zm8=");
        assert_eq!(base64(b"foo"), "Zm9v");
        assert_eq!(base64(b"foobar"), "Zm9vYmFy");
    }
}
