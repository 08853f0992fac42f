//! Markdown pieces of reports.

use std::fmt::Write as _;
use std::path::Path;

/// The body of a suite report: the list of experiments with links, then
/// each experiment's `report.md`, in order, with headings demoted, image
/// links rewritten to point into the experiment's folder and SVG links
/// dropped.
pub fn suite_body(suite_dir: &Path, experiments: &[String]) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "Experiments: {}.\n",
        experiments.iter().map(|e| format!("[{e}](#{})", e.to_lowercase())).collect::<Vec<_>>().join(", ")
    );
    for name in experiments {
        let text = std::fs::read_to_string(suite_dir.join(name).join("report.md")).unwrap_or_default();
        for line in text.lines() {
            // Demote headings one level and prefix relative links.
            let line = if line.starts_with('#') { format!("#{line}") } else { line.to_string() };
            let line = drop_svg_links(&line);
            out += &line
                .replace("](plots/", &format!("]({name}/plots/"))
                .replace("](cells.", &format!("]({name}/cells."))
                .replace("](map_", &format!("]({name}/map_"));
            out.push('\n');
        }
        out.push('\n');
    }
    out
}

/// Removes ` ([SVG](...))` from a line.
fn drop_svg_links(line: &str) -> String {
    let mut out = line.to_string();
    while let Some(i) = out.find(" ([SVG](") {
        match out[i..].find("))") {
            Some(j) => out.replace_range(i..i + j + 2, ""),
            None => break,
        }
    }
    out
}

/// A markdown table cell: pipes escaped, newlines folded.
pub fn cell(s: &str) -> String {
    s.replace('|', "\\|").replace('\n', " ")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn svg_links_are_dropped() {
        assert_eq!(drop_svg_links("*a.* ([SVG](plots/a.svg)) b"), "*a.* b");
    }
}
