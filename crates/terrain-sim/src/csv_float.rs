//! How floats are written in every table driftlock writes, as serde
//! modules (`#[serde(with = "terrain_sim::csv_float::float")]`, `fixed6`,
//! and `float::opt` for `Option<f64>`).
//!
//! One rule, enforced here: a float always has a decimal point (`6.0`, not
//! `6`), so pandas and polars infer a float column from its first rows; a
//! value that is not finite (NaN, infinity) is written as an empty field (a
//! missing value), never as `NaN` or `inf`; it reads back as NaN (or
//! `None`).

use serde::{Deserialize, Deserializer, Serializer};

/// `v` as the shortest text that reads back as the same `f64`, with a
/// decimal point; `None` when `v` is not finite.
pub fn text(v: f64) -> Option<String> {
    if !v.is_finite() {
        return None;
    }
    let s = v.to_string();
    Some(if s.contains('.') { s } else { s + ".0" })
}

/// `v` with `digits` decimals; `None` when `v` is not finite.
pub fn fixed_text(v: f64, digits: usize) -> Option<String> {
    v.is_finite().then(|| format!("{v:.digits$}"))
}

fn put<S: Serializer>(t: Option<String>, s: S) -> Result<S::Ok, S::Error> {
    match t {
        Some(t) => s.serialize_str(&t),
        None => s.serialize_none(),
    }
}

/// Reads an `f64`, an empty field as NaN.
fn nan_if_empty<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
}

macro_rules! float_format {
    ($(#[$doc:meta])* $name:ident, $text:expr) => {
        $(#[$doc])*
        pub mod $name {
            use serde::{Deserializer, Serializer};

            /// Writes the value.
            pub fn serialize<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
                crate::csv_float::put($text(*v), s)
            }

            /// Reads the value (an empty field as NaN).
            pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
                crate::csv_float::nan_if_empty(d)
            }

            /// The same for `Option<f64>` (empty for `None`).
            pub mod opt {
                use serde::{Deserialize, Deserializer, Serializer};

                /// Writes the value.
                pub fn serialize<S: Serializer>(v: &Option<f64>, s: S) -> Result<S::Ok, S::Error> {
                    crate::csv_float::put(v.and_then($text), s)
                }

                /// Reads the value.
                pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Option<f64>, D::Error> {
                    Option::<f64>::deserialize(d)
                }
            }
        }
    };
}

float_format!(
    /// `#[serde(with = "float")]`: [`text`], the shortest round-trip text with a decimal point.
    float,
    crate::csv_float::text
);
float_format!(
    /// `#[serde(with = "fixed3")]`: three decimals.
    fixed3,
    |v: f64| crate::csv_float::fixed_text(v, 3)
);
float_format!(
    /// `#[serde(with = "fixed4")]`: four decimals.
    fixed4,
    |v: f64| crate::csv_float::fixed_text(v, 4)
);
float_format!(
    /// `#[serde(with = "fixed6")]`: six decimals.
    fixed6,
    |v: f64| crate::csv_float::fixed_text(v, 6)
);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn floats_always_have_a_decimal_point_and_never_nan() {
        assert_eq!(text(6.0).as_deref(), Some("6.0"));
        assert_eq!(text(-0.0).as_deref(), Some("-0.0"));
        assert_eq!(text(-3.99).as_deref(), Some("-3.99"));
        assert_eq!(text(1e21).as_deref(), Some("1000000000000000000000.0"));
        assert_eq!(text(f64::NAN), None);
        assert_eq!(text(f64::INFINITY), None);
        assert_eq!(fixed_text(0.5, 3).as_deref(), Some("0.500"));
        for v in [0.1, 1.0 / 3.0, -303.125, 1e-7] {
            assert_eq!(text(v).unwrap().parse::<f64>().unwrap(), v, "round trip");
        }
    }
}
