//! Colour-blind-safe colours: the Okabe–Ito categorical palette and two
//! colour maps (viridis, sequential; RdBu-like, diverging).

use plotters::style::RGBColor;

/// The eight Okabe–Ito colours, in the order used for successive series.
///
/// The order puts the most distinct, high-contrast colours first; yellow,
/// which is weak on white paper, comes last.
pub const OKABE_ITO: [RGBColor; 8] = [
    RGBColor(0x00, 0x72, 0xB2), // blue
    RGBColor(0xD5, 0x5E, 0x00), // vermillion
    RGBColor(0x00, 0x9E, 0x73), // bluish green
    RGBColor(0xCC, 0x79, 0xA7), // reddish purple
    RGBColor(0xE6, 0x9F, 0x00), // orange
    RGBColor(0x56, 0xB4, 0xE9), // sky blue
    RGBColor(0x00, 0x00, 0x00), // black
    RGBColor(0xF0, 0xE4, 0x42), // yellow
];

/// Okabe–Ito blue.
pub const BLUE: RGBColor = OKABE_ITO[0];
/// Okabe–Ito vermillion.
pub const VERMILLION: RGBColor = OKABE_ITO[1];
/// Okabe–Ito bluish green.
pub const BLUISH_GREEN: RGBColor = OKABE_ITO[2];
/// Okabe–Ito reddish purple.
pub const REDDISH_PURPLE: RGBColor = OKABE_ITO[3];
/// Okabe–Ito orange.
pub const ORANGE: RGBColor = OKABE_ITO[4];
/// Okabe–Ito sky blue.
pub const SKY_BLUE: RGBColor = OKABE_ITO[5];
/// Black.
pub const BLACK: RGBColor = OKABE_ITO[6];
/// Okabe–Ito yellow.
pub const YELLOW: RGBColor = OKABE_ITO[7];
/// White.
pub const WHITE: RGBColor = RGBColor(0xFF, 0xFF, 0xFF);

/// Colour of heat-map cells that hold no data (NaN).
pub const NO_DATA: RGBColor = RGBColor(0xC8, 0xC8, 0xC8);
/// Colour of reference lines, grid accents and similar neutral marks.
pub const NEUTRAL: RGBColor = RGBColor(0x55, 0x55, 0x55);

/// Colour of context lines in small multiples (the other series, behind
/// the one a panel is about).
pub const CONTEXT: RGBColor = RGBColor(0xB4, 0xB4, 0xB4);

/// Four more colours for more than eight series, from Paul Tol's "muted"
/// scheme, chosen to stay apart from the Okabe–Ito eight: indigo, wine,
/// olive and a mid grey.
pub const EXTRA: [RGBColor; 4] = [
    RGBColor(0x33, 0x22, 0x88), // indigo
    RGBColor(0x88, 0x22, 0x55), // wine
    RGBColor(0x99, 0x99, 0x33), // olive
    RGBColor(0x77, 0x77, 0x77), // grey
];

/// The `i`-th categorical colour: the eight Okabe–Ito colours, then the
/// four [`EXTRA`] ones (cycles after twelve).
pub fn categorical(i: usize) -> RGBColor {
    let i = i % (OKABE_ITO.len() + EXTRA.len());
    if i < OKABE_ITO.len() {
        OKABE_ITO[i]
    } else {
        EXTRA[i - OKABE_ITO.len()]
    }
}

/// The `i`-th of `n` colours for ordered categories (e.g. successive INS
/// sigmas): evenly spaced along viridis from dark purple to green, leaving
/// out the pale yellow end that is weak on white paper.
pub fn ordered(i: usize, n: usize) -> RGBColor {
    let t = if n > 1 { i.min(n - 1) as f64 / (n - 1) as f64 } else { 0.0 };
    ColorMap::Viridis.at(0.05 + 0.75 * t)
}

/// Colour and marker of a stable category id (an estimator's registry
/// position): [`categorical`]`(id)` with [`crate::Marker::nth`]`(id)`; the
/// pair repeats only after 84 ids.
pub fn category_style(id: usize) -> (RGBColor, crate::Marker) {
    (categorical(id), crate::Marker::nth(id))
}

/// viridis (matplotlib), 16 evenly spaced stops.
const VIRIDIS: [(u8, u8, u8); 16] = [
    (0x44, 0x01, 0x54),
    (0x48, 0x1A, 0x6C),
    (0x47, 0x2F, 0x7D),
    (0x41, 0x44, 0x87),
    (0x39, 0x56, 0x8C),
    (0x31, 0x68, 0x8E),
    (0x2A, 0x78, 0x8E),
    (0x23, 0x88, 0x8E),
    (0x1F, 0x98, 0x8B),
    (0x22, 0xA8, 0x84),
    (0x35, 0xB7, 0x79),
    (0x54, 0xC5, 0x68),
    (0x7A, 0xD1, 0x51),
    (0xA5, 0xDB, 0x36),
    (0xD2, 0xE2, 0x1B),
    (0xFD, 0xE7, 0x25),
];

/// ColorBrewer RdBu (11 classes), ordered from blue (low) to red (high).
const RDBU: [(u8, u8, u8); 11] = [
    (0x05, 0x30, 0x61),
    (0x21, 0x66, 0xAC),
    (0x43, 0x93, 0xC3),
    (0x92, 0xC5, 0xDE),
    (0xD1, 0xE5, 0xF0),
    (0xF7, 0xF7, 0xF7),
    (0xFD, 0xDB, 0xC7),
    (0xF4, 0xA5, 0x82),
    (0xD6, 0x60, 0x4D),
    (0xB2, 0x18, 0x2B),
    (0x67, 0x00, 0x1F),
];

/// A continuous colour map for heat maps.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ColorMap {
    /// Sequential, perceptually uniform (viridis): dark purple (low) to
    /// yellow (high). For magnitudes such as cost or elevation.
    #[default]
    Viridis,
    /// Diverging blue–white–red (ColorBrewer RdBu, reversed so that negative
    /// is blue). For signed quantities such as errors; a heat map using it is
    /// centred at zero with a symmetric range unless a range is fixed.
    RdBu,
}

impl ColorMap {
    /// Whether the map is diverging (centred at zero).
    pub fn is_diverging(self) -> bool {
        matches!(self, ColorMap::RdBu)
    }

    /// Colour at position `t` in `[0, 1]` (clamped; NaN gives [`NO_DATA`]).
    pub fn at(self, t: f64) -> RGBColor {
        if t.is_nan() {
            return NO_DATA;
        }
        let table: &[(u8, u8, u8)] = match self {
            ColorMap::Viridis => &VIRIDIS,
            ColorMap::RdBu => &RDBU,
        };
        interpolate(table, t.clamp(0.0, 1.0))
    }
}

fn interpolate(table: &[(u8, u8, u8)], t: f64) -> RGBColor {
    let n = table.len() - 1;
    let pos = t * n as f64;
    let i = (pos.floor() as usize).min(n - 1);
    let f = pos - i as f64;
    let (a, b) = (table[i], table[i + 1]);
    let mix = |x: u8, y: u8| (f64::from(x) + (f64::from(y) - f64::from(x)) * f).round() as u8;
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// Relative luminance (0 = black, 1 = white) of an sRGB colour, used to pick a
/// contrasting halo colour.
pub(crate) fn luminance(c: RGBColor) -> f64 {
    let lin = |v: u8| {
        let s = f64::from(v) / 255.0;
        if s <= 0.04045 {
            s / 12.92
        } else {
            ((s + 0.055) / 1.055).powf(2.4)
        }
    };
    0.2126 * lin(c.0) + 0.7152 * lin(c.1) + 0.0722 * lin(c.2)
}

/// A colour that contrasts with `c` (black for light colours, white for dark).
pub(crate) fn contrasting(c: RGBColor) -> RGBColor {
    if luminance(c) > 0.35 {
        BLACK
    } else {
        WHITE
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn colour_maps_hit_their_stops() {
        assert_eq!(ColorMap::Viridis.at(0.0), RGBColor(0x44, 0x01, 0x54));
        assert_eq!(ColorMap::Viridis.at(1.0), RGBColor(0xFD, 0xE7, 0x25));
        assert_eq!(ColorMap::RdBu.at(0.5), RGBColor(0xF7, 0xF7, 0xF7));
        assert_eq!(ColorMap::RdBu.at(0.0), RGBColor(0x05, 0x30, 0x61));
        assert_eq!(ColorMap::Viridis.at(-3.0), ColorMap::Viridis.at(0.0));
        assert_eq!(ColorMap::Viridis.at(7.0), ColorMap::Viridis.at(1.0));
        assert_eq!(ColorMap::Viridis.at(f64::NAN), NO_DATA);
    }

    #[test]
    fn viridis_lightness_is_monotonic() {
        let mut last = -1.0;
        for i in 0..=100 {
            let l = luminance(ColorMap::Viridis.at(f64::from(i) / 100.0));
            assert!(l >= last - 1e-3, "luminance drops at {i}");
            last = l;
        }
    }

    #[test]
    fn categorical_has_twelve_distinct_colours_then_cycles() {
        let first: Vec<RGBColor> = (0..12).map(categorical).collect();
        for (i, a) in first.iter().enumerate() {
            for b in &first[i + 1..] {
                assert_ne!(a, b);
            }
        }
        assert_eq!(categorical(0), categorical(12));
        assert_eq!(categorical(8), EXTRA[0]);
    }
}
