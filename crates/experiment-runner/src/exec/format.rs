//! How numbers are written in result tables, as `#[serde(serialize_with)]`
//! helpers: Rust's shortest round-trip `Display` for measured values, and
//! fixed decimals where a column says so.

use serde::Serializer;

/// `v` as Rust's `Display` writes it (shortest text that reads back as the same `f64`).
pub fn display<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
    s.collect_str(v)
}

/// [`display`], or an empty field for `None`.
pub fn display_opt<S: Serializer>(v: &Option<f64>, s: S) -> Result<S::Ok, S::Error> {
    match v {
        Some(v) => s.collect_str(v),
        None => s.serialize_none(),
    }
}

/// Three decimals.
pub fn fixed3<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
    s.collect_str(&format_args!("{v:.3}"))
}

/// Six decimals.
pub fn fixed6<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
    s.collect_str(&format_args!("{v:.6}"))
}

/// Six decimals, or an empty field for `None`.
pub fn fixed6_opt<S: Serializer>(v: &Option<f64>, s: S) -> Result<S::Ok, S::Error> {
    match v {
        Some(v) => s.collect_str(&format_args!("{v:.6}")),
        None => s.serialize_none(),
    }
}
