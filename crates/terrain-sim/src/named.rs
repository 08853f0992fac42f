//! The `NAME:key=value,...` syntax that names a terrain generator or an
//! estimator with its parameters on the command line and in experiment
//! files (`ripples:count=8`, `grid:levels=5,sigma_scale=0.5`,
//! `dem:FILE.asc,cell_in=6`). One parser for both.
//!
//! Values are read as TOML values (`12`, `0.5`, `true`, `"text"`); a value
//! TOML cannot read is a number if Rust's float syntax reads it (`.5`), else
//! a string (a bare word such as `mean-scaled`).

/// A name with its options, as written.
#[derive(Debug, Clone, PartialEq)]
pub struct Named {
    /// The name before the first `:`, trimmed.
    pub name: String,
    /// The first item when the syntax has a positional one (a DEM's path).
    pub positional: Option<String>,
    /// The `key=value` options, as a TOML table.
    pub options: toml::Table,
}

/// Splits `text` into its name and options; with `positional`, the first
/// item after the `:` is taken as is (not as `key=value`). Errors say what
/// is wrong: an item that is not `key=value`, a key given twice.
pub fn parse(text: &str, positional: bool) -> Result<Named, String> {
    let (name, rest) = text.split_once(':').unwrap_or((text, ""));
    if text.contains(':') && rest.split(',').all(|s| s.trim().is_empty()) {
        return Err(format!(
            "`{}:` has nothing after its `:`; write `{}` alone or `{}:key=value,...`",
            name.trim(),
            name.trim(),
            name.trim()
        ));
    }
    let mut items = rest.split(',').map(str::trim).filter(|s| !s.is_empty());
    let positional = if positional { items.next().map(String::from) } else { None };
    let mut options = toml::Table::new();
    for item in items {
        let Some((key, value)) = item.split_once('=') else {
            return Err(format!("expected `key=value`, got `{item}`"));
        };
        let (key, value) = (key.trim(), value.trim());
        if options.insert(key.to_string(), value_of(value)).is_some() {
            return Err(format!("parameter `{key}` given twice"));
        }
    }
    Ok(Named { name: name.trim().to_string(), positional, options })
}

/// One value: TOML's reading, else a float, else a string.
pub fn value_of(text: &str) -> toml::Value {
    format!("v = {text}")
        .parse::<toml::Table>()
        .ok()
        .and_then(|mut t| t.remove("v"))
        .or_else(|| text.parse::<f64>().ok().map(toml::Value::Float))
        .unwrap_or_else(|| toml::Value::String(text.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_colon_with_no_parameters_is_refused() {
        assert!(parse("grid:", false).unwrap_err().contains("nothing after its `:`"));
        assert!(parse("grid: , ", false).is_err());
        assert!(parse("grid", false).is_ok());
    }

    #[test]
    fn values_are_toml_values_numbers_or_strings() {
        assert_eq!(value_of("12"), toml::Value::Integer(12));
        assert_eq!(value_of("0.5"), toml::Value::Float(0.5));
        assert_eq!(value_of(".5"), toml::Value::Float(0.5));
        assert_eq!(value_of("true"), toml::Value::Boolean(true));
        assert_eq!(value_of("\"a b\""), toml::Value::String("a b".into()));
        assert_eq!(value_of("mean-scaled"), toml::Value::String("mean-scaled".into()));
    }

    #[test]
    fn names_options_and_positional_items() {
        let n = parse("ripples:count=8, amplitude_in=2.5", false).unwrap();
        assert_eq!(n.name, "ripples");
        assert_eq!(n.options.get("count"), Some(&toml::Value::Integer(8)));
        let d = parse("dem:a/b.asc,cell_in=6", true).unwrap();
        assert_eq!((d.name.as_str(), d.positional.as_deref()), ("dem", Some("a/b.asc")));
        assert_eq!(parse("thesis", false).unwrap().options.len(), 0);
        assert!(parse("grid:levels", false).unwrap_err().contains("expected `key=value`"));
        assert!(parse("flat:rows=2,rows=3", false).unwrap_err().contains("`rows` given twice"));
    }
}
