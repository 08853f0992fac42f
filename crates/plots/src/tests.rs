//! Rendering tests: every figure type to PNG and SVG in a temp dir.

use std::fs;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

use crate::*;

static DIR_COUNTER: AtomicUsize = AtomicUsize::new(0);

/// A fresh, unique temp directory (removed by `cleanup`).
fn temp_dir(name: &str) -> PathBuf {
    let n = DIR_COUNTER.fetch_add(1, Ordering::Relaxed);
    let dir = std::env::temp_dir().join(format!("driftlock-plots-test-{}-{n}-{name}", std::process::id()));
    let _ = fs::remove_dir_all(&dir);
    fs::create_dir_all(&dir).expect("create temp dir");
    dir
}

fn cleanup(dir: &Path) {
    let _ = fs::remove_dir_all(dir);
}

/// PNG signature, IHDR size, and a minimum file size.
fn check_png(path: &Path, size: (u32, u32)) {
    let bytes = fs::read(path).expect("read png");
    assert!(bytes.len() > 8 * 1024, "{} is only {} bytes", path.display(), bytes.len());
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "PNG signature");
    assert_eq!(&bytes[12..16], b"IHDR");
    let w = u32::from_be_bytes(bytes[16..20].try_into().unwrap());
    let h = u32::from_be_bytes(bytes[20..24].try_into().unwrap());
    assert_eq!((w, h), size);
}

fn check_svg(path: &Path, must_contain: &[&str]) {
    let text = fs::read_to_string(path).expect("read svg");
    assert!(text.len() > 2 * 1024, "{} is only {} bytes", path.display(), text.len());
    assert!(text.starts_with("<svg") || text.starts_with("<?xml"), "not an SVG");
    for s in must_contain {
        assert!(text.contains(s), "{} lacks {s:?}", path.display());
    }
}

fn no_temp_files_left(dir: &Path) {
    for e in fs::read_dir(dir).unwrap() {
        let name = e.unwrap().file_name().to_string_lossy().into_owned();
        assert!(!name.contains(".tmp."), "temporary file left behind: {name}");
    }
}

fn landscape(rows: usize, cols: usize) -> Vec<f64> {
    (0..rows * cols)
        .map(|i| {
            let (r, c) = ((i / cols) as f64 / rows as f64, (i % cols) as f64 / cols as f64);
            ((r - 0.5).powi(2) + (c - 0.4).powi(2)) * 10.0 + (c * 12.0).sin() * 0.4
        })
        .collect()
}

pub(crate) fn sample_heatmap() -> HeatMap {
    let (rows, cols) = (60, 80);
    let mut values = landscape(rows, cols);
    for v in values.iter_mut().skip(5).step_by(97).take(20) {
        *v = f64::NAN;
    }
    HeatMap::new(rows, cols, values)
        .title("Cost landscape around the INS fix")
        .extent_from_centers(-4.0, 4.0, -3.0, 3.0)
        .x_label("x offset (in)")
        .y_label("y offset (in)")
        .colorbar_label("RMS range residual (in)")
        .overlay(
            Overlay::new(vec![(-3.0, 2.5), (-2.0, 1.0), (-1.2, 0.3), (-0.8, 0.0), (-0.75, 0.02)]).label("Nelder–Mead"),
        )
        .overlay(Overlay::new(vec![(3.0, -2.5), (1.5, -1.0), (0.0, -0.3), (-0.8, 0.0)]).label("gradient descent"))
        .point(LabelledPoint::new(-0.8, 0.0, "truth"))
        .point(LabelledPoint::new(-3.0, 2.5, "INS start").marker(Marker::Circle))
}

pub(crate) fn sample_line_chart() -> LineChart {
    let xs: Vec<f64> = (0..12).map(|i| 0.25 * f64::from(i)).collect();
    let mut c =
        LineChart::new("Lock rate vs INS drift").x_label("INS drift σ (in)").y_label("lock rate").y_range(0.0, 1.0);
    for (k, name) in ["Nelder–Mead", "grid search", "ICP"].iter().enumerate() {
        let f = |x: f64| 1.0 / (1.0 + (x / (1.0 + k as f64 * 0.5)).powi(2));
        let pts: Vec<(f64, f64)> = xs.iter().map(|&x| (x, f(x))).collect();
        let lo = xs.iter().map(|&x| (f(x) - 0.08).max(0.0)).collect();
        let hi = xs.iter().map(|&x| (f(x) + 0.08).min(1.05)).collect();
        c = c.series(Series::new(*name, pts).band(lo, hi));
    }
    c.ref_line(RefLine::horizontal(0.5).label("50 %")).ref_line(RefLine::vertical(1.0))
}

pub(crate) fn sample_scatter() -> ScatterChart {
    let names = ["NM", "grid", "ICP", "PSO", "BFGS"];
    let evals = [120.0, 40_000.0, 900.0, 15_000.0, 300.0];
    let err = [0.4, 0.15, 0.7, 0.2, 0.5];
    let pts: Vec<(f64, f64)> = evals.iter().zip(err).map(|(&e, r)| (e, r)).collect();
    LineChart::new("Cost vs benefit")
        .x_label("cost function evaluations")
        .y_label("median position error (in)")
        .log_x(true)
        .x_range(10.0, 100_000.0)
        .series(Series::points("estimators", pts).point_labels(names))
}

pub(crate) fn sample_panels() -> PanelGrid {
    let panels = [0.5, 1.0, 2.0].map(|s: f64| {
        let mut c = LineChart::new(format!("σ = {s} in")).x_label("iteration").y_label("error (in)");
        for (k, name) in ["NM", "GD", "PSO"].iter().enumerate() {
            let pts = (0..30).map(|i| (f64::from(i), s * (-(f64::from(i)) / (4.0 + 3.0 * k as f64)).exp())).collect();
            c = c.series(Series::line(*name, pts));
        }
        c
    });
    PanelGrid::new("Convergence by initial drift", 3).panels(panels).share_y(true)
}

pub(crate) fn sample_drawing() -> LineDrawing {
    // An oblique wire frame of a bumpy surface.
    let n = 30;
    let h = |i: usize, j: usize| ((i as f64) * 0.3).sin() * ((j as f64) * 0.2).cos() * 2.0;
    let proj = |i: usize, j: usize| (i as f64 + 0.5 * j as f64, 0.45 * j as f64 + h(i, j));
    let mut lines = Vec::new();
    for j in 0..n {
        lines.push((0..n).map(|i| proj(i, j)).collect::<Vec<_>>());
    }
    for i in 0..n {
        lines.push((0..n).map(|j| proj(i, j)).collect::<Vec<_>>());
    }
    LineDrawing::new("Terrain, oblique wire frame").polylines(lines)
}

fn render_both<F: Figure>(fig: &F, name: &str, title: &str) {
    let dir = temp_dir(name);
    let [png, svg] = save_png_and_svg(fig, dir.join(name)).expect("render");
    assert_eq!(png, dir.join(format!("{name}.png")));
    assert_eq!(svg, dir.join(format!("{name}.svg")));
    check_png(&png, fig.size());
    check_svg(&svg, &[title]);
    no_temp_files_left(&dir);
    cleanup(&dir);
}

#[test]
fn heatmap_renders_png_and_svg() {
    render_both(&sample_heatmap(), "heatmap", "Cost landscape around the INS fix");
}

#[test]
fn diverging_heatmap_renders() {
    let values: Vec<f64> = (0..40 * 40).map(|i| ((i % 40) as f64 - 20.0) * 0.01).collect();
    let map = HeatMap::new(40, 40, values)
        .title("Signed error")
        .colormap(ColorMap::RdBu)
        .equal_aspect(true)
        .colorbar_label("error (in)");
    assert_eq!(map.color_range(), (-0.2, 0.2));
    render_both(&map, "diverging", "Signed error");
}

#[test]
fn line_chart_renders_png_and_svg() {
    render_both(&sample_line_chart(), "lines", "Lock rate vs INS drift");
}

#[test]
fn scatter_with_labels_and_log_x_renders() {
    let dir = temp_dir("scatter");
    let [_, svg] = sample_scatter().save_png_and_svg(dir.join("scatter")).unwrap();
    check_svg(&svg, &["Cost vs benefit", "PSO", "BFGS", "10\u{2074}"]);
    cleanup(&dir);
    render_both(&sample_scatter(), "scatter", "Cost vs benefit");
}

#[test]
fn panel_grid_renders_png_and_svg() {
    render_both(&sample_panels(), "panels", "Convergence by initial drift");
    let dir = temp_dir("panels-text");
    let svg = sample_panels().save(dir.join("p.svg")).unwrap();
    check_svg(&svg, &["σ = 0.5 in", "σ = 2 in", "NM", "PSO"]);
    cleanup(&dir);
}

#[test]
fn line_drawing_renders_with_and_without_axes() {
    render_both(&sample_drawing(), "drawing", "Terrain, oblique wire frame");
    let with_axes = sample_drawing().axes(true).x_label("screen x").y_label("screen y").equal_aspect(false);
    render_both(&with_axes, "drawing-axes", "screen x");
}

#[test]
fn bad_extension_names_the_path() {
    let dir = temp_dir("badext");
    let path = dir.join("figure.jpg");
    let err = sample_line_chart().save(&path).unwrap_err();
    assert!(matches!(err, PlotError::BadExtension { .. }));
    let msg = err.to_string();
    assert!(msg.contains(&path.display().to_string()), "{msg}");
    assert!(msg.contains(".png") && msg.contains(".svg"), "{msg}");
    assert!(matches!(sample_drawing().save(dir.join("noext")), Err(PlotError::BadExtension { .. })));
    assert!(fs::read_dir(&dir).unwrap().next().is_none(), "nothing written");
    cleanup(&dir);
}

#[test]
fn upper_case_extension_and_nested_dirs_work() {
    let dir = temp_dir("nested");
    let p = sample_drawing().save(dir.join("a/b/fig.PNG")).unwrap();
    assert!(p.exists());
    // A non-figure extension in the base name is kept.
    let [png, svg] = sample_drawing().save_png_and_svg(dir.join("sigma_0.5")).unwrap();
    assert_eq!(png.file_name().unwrap(), "sigma_0.5.png");
    assert_eq!(svg.file_name().unwrap(), "sigma_0.5.svg");
    cleanup(&dir);
}

#[test]
fn nan_and_constant_heatmaps_do_not_crash() {
    let dir = temp_dir("degenerate");
    let constant = HeatMap::new(10, 12, vec![3.5; 120]).title("Constant");
    let (lo, hi) = constant.color_range();
    assert!(lo < hi && lo.is_finite() && hi.is_finite());
    constant.save(dir.join("constant.png")).unwrap();
    constant.save(dir.join("constant.svg")).unwrap();
    let zeros = HeatMap::new(3, 3, vec![0.0; 9]).colormap(ColorMap::RdBu);
    assert_eq!(zeros.color_range(), (-1.0, 1.0));
    zeros.save(dir.join("zeros.png")).unwrap();
    let all_nan = HeatMap::new(4, 5, vec![f64::NAN; 20]).title("All NaN");
    all_nan.save(dir.join("nan.png")).unwrap();
    all_nan.save(dir.join("nan.svg")).unwrap();
    let one = HeatMap::new(1, 1, vec![f64::INFINITY]).value_range(2.0, 2.0);
    one.save(dir.join("one.png")).unwrap();
    cleanup(&dir);
}

#[test]
fn inconsistent_data_is_an_error_not_a_panic() {
    let dir = temp_dir("invalid");
    let err = HeatMap::new(3, 3, vec![1.0; 8]).save(dir.join("bad.png")).unwrap_err();
    assert!(matches!(err, PlotError::InvalidData { .. }), "{err}");
    assert!(err.to_string().contains("bad.png"));
    let err = LineChart::new("x")
        .series(Series::new("s", vec![(0.0, 1.0), (1.0, 2.0)]).band(vec![0.0], vec![1.0, 2.0]))
        .save(dir.join("bad.svg"))
        .unwrap_err();
    assert!(matches!(err, PlotError::InvalidData { .. }), "{err}");
    assert!(!dir.join("bad.png").exists() && !dir.join("bad.svg").exists());
    no_temp_files_left(&dir);
    cleanup(&dir);
}

#[test]
fn empty_and_degenerate_charts_render() {
    let dir = temp_dir("empty");
    LineChart::new("Empty").save(dir.join("empty.png")).unwrap();
    LineChart::new("One point")
        .series(Series::new("p", vec![(1.0, 1.0)]))
        .series(Series::new("nan", vec![(f64::NAN, 1.0), (2.0, f64::INFINITY)]))
        .log_y(true)
        .save(dir.join("one.svg"))
        .unwrap();
    LineDrawing::new("").save(dir.join("blank.png")).unwrap();
    PanelGrid::new("No panels", 2).save(dir.join("nopanels.png")).unwrap();
    cleanup(&dir);
}

#[test]
fn fonts_register_once_and_text_is_measurable() {
    ensure_fonts();
    ensure_fonts();
    use plotters::prelude::*;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (200, 100)).into_drawing_area();
        let (w, _) = root.estimate_text_size("hello", &("sans-serif", 20).into_text_style(&root)).unwrap();
        assert!(w > 20);
        let (wb, _) = root
            .estimate_text_size("hello", &("sans-serif", 20).into_font().style(FontStyle::Bold).into_text_style(&root))
            .unwrap();
        assert!(wb >= w);
    }
}
