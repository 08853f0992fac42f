//! What turns rows into files a reader sees: interval estimates
//! ([`stats`]), markdown ([`markdown`]) and figures of single objects
//! ([`figures`]). Each kind's own tables and plots use these.

pub mod figures;
pub mod markdown;
pub mod stats;

/// `s` with every character but ASCII letters, digits, `-` and `_` replaced by `_` (for file names).
pub fn file_safe(s: &str) -> String {
    s.chars().map(|c| if c.is_ascii_alphanumeric() || c == '-' || c == '_' { c } else { '_' }).collect()
}

/// A rate as a whole percentage (`–` for NaN).
pub fn pct(x: f64) -> String {
    if x.is_nan() {
        "–".into()
    } else {
        format!("{:.0}%", 100.0 * x)
    }
}
