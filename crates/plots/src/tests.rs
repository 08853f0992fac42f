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

/// Heat maps as panels: each with its own title and colour bar label, after
/// the line-chart panels; the grid counts them in its rows and columns.
#[test]
fn panel_grid_of_heat_maps_renders_each_panel() {
    let maps = ["after 1 frame", "after 2 frames", "after 4 frames"]
        .map(|t| sample_heatmap().title(t).colorbar_label(format!("density {t}")));
    let grid = maps.iter().cloned().fold(PanelGrid::new("Posterior panels", 2), PanelGrid::heat_map);
    assert_eq!((grid.rows(), grid.grid_cols()), (2, 2));
    let with_chart = PanelGrid::new("Mixed", 4).panel(sample_line_chart()).heat_map(maps[0].clone());
    assert_eq!((with_chart.rows(), with_chart.grid_cols()), (1, 2));
    let dir = temp_dir("heat-panels");
    let svg = grid.save(dir.join("p.svg")).unwrap();
    check_svg(&svg, &["Posterior panels", "after 1 frame", "after 2 frames", "density after 4 frames"]);
    cleanup(&dir);
    render_both(&with_chart, "mixed-panels", "Mixed");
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

/// Columns of ink runs of `text` drawn by the PNG backend (bold title style).
fn ink_runs(text: &str) -> Vec<(usize, usize)> {
    use crate::backend::{ActiveGuard, Kind, PngCanvas};
    use plotters::prelude::*;
    let (w, h) = (400u32, 80u32);
    let mut buf = vec![255u8; (w * h * 3) as usize];
    {
        let _g = ActiveGuard::new(Kind::Png);
        let root = PngCanvas::with_buffer(&mut buf, (w, h)).into_drawing_area();
        let style = crate::fonts::title_style();
        root.draw(&Text::new(text.to_string(), (10, 20), style)).unwrap();
        root.present().unwrap();
    }
    let ink = |x: usize| (0..h as usize).any(|y| buf[(y * w as usize + x) * 3] < 160);
    let mut runs = Vec::new();
    let mut start = None;
    for x in 0..w as usize {
        match (ink(x), start) {
            (true, None) => start = Some(x),
            (false, Some(s)) => {
                runs.push((s, x));
                start = None;
            }
            _ => {}
        }
    }
    runs
}

#[test]
fn bold_letters_are_evenly_spaced() {
    // "poin t": plotters' own glyph drawing dropped each glyph's left side
    // bearing, so the n-t gap was several pixels wider than the i-n gap.
    let runs = ink_runs("point");
    assert_eq!(runs.len(), 5, "{runs:?}");
    let gap = |k: usize| runs[k + 1].0 as i64 - runs[k].1 as i64;
    assert!(gap(3) <= gap(2) + 2, "n-t gap {} vs i-n gap {}: {runs:?}", gap(3), gap(2));
    let runs = ink_runs("count");
    let gap = |k: usize| runs[k + 1].0 as i64 - runs[k].1 as i64;
    assert!(gap(3) <= gap(2) + 2, "n-t gap {} vs u-n gap {}: {runs:?}", gap(3), gap(2));
}

fn svg_text(fig: &impl Figure, name: &str) -> (String, usize) {
    let dir = temp_dir(name);
    let path = save(fig, dir.join(format!("{name}.svg"))).unwrap();
    let text = fs::read_to_string(&path).unwrap();
    let len = text.len();
    cleanup(&dir);
    (text, len)
}

#[test]
fn svgs_need_no_font() {
    // Text is drawn as glyph outlines: no <text>, no font-family, nothing to
    // look up on the viewer's machine; every glyph used is defined inside.
    let figs: Vec<(String, usize)> = vec![
        svg_text(&sample_heatmap(), "font-heat"),
        svg_text(&sample_line_chart(), "font-line"),
        svg_text(&sample_scatter(), "font-scatter"),
        svg_text(&sample_panels(), "font-panels"),
        svg_text(&sample_drawing().axes(true).x_label("x"), "font-drawing"),
    ];
    for (svg, _) in &figs {
        assert!(!svg.contains("<text"), "SVG has a <text> element");
        assert!(
            !svg.contains("font-family") && !svg.contains("@font-face") && !svg.contains("font:"),
            "SVG names a font"
        );
        assert!(svg.contains("<use xlink:href=\"#g"), "no glyphs placed");
        // Every referenced glyph is defined in the file.
        for r in svg.split("xlink:href=\"#").skip(1) {
            let id = &r[..r.find('"').unwrap()];
            assert!(svg.contains(&format!("<path id=\"{id}\"")), "glyph {id} not defined");
        }
    }
}

#[test]
fn dense_heatmap_svgs_stay_small() {
    // 128 x 128 cells of noise (no two neighbours alike): as rectangles this
    // was about 16 000 elements and over 1 MB; as an embedded PNG it is small.
    let values: Vec<f64> = (0..128 * 128).map(|i| ((i as f64) * 12.9898).sin().fract().abs()).collect();
    let map = HeatMap::new(128, 128, values).title("noise").equal_aspect(true).size(1200, 1000);
    let (svg, len) = svg_text(&map, "dense");
    assert!(len < 600_000, "128 x 128 heat map SVG is {len} bytes");
    assert!(svg.contains("data:image/png;base64,"));
    assert!(svg.matches("<rect").count() < 50);
    // A small map keeps vector cells.
    let small = HeatMap::new(3, 9, (0..27).map(f64::from).collect());
    let (svg, _) = svg_text(&small, "small");
    assert!(!svg.contains("data:image/png") || svg.matches("<rect").count() >= 3);
}

#[test]
fn rendering_is_deterministic() {
    let dir = temp_dir("determinism");
    for (i, name) in ["a", "b"].iter().enumerate() {
        let _ = i;
        sample_heatmap().save_png_and_svg(dir.join(name)).unwrap();
        sample_scatter().save_png_and_svg(dir.join(format!("s{name}"))).unwrap();
    }
    for ext in ["png", "svg"] {
        assert_eq!(fs::read(dir.join(format!("a.{ext}"))).unwrap(), fs::read(dir.join(format!("b.{ext}"))).unwrap());
        assert_eq!(fs::read(dir.join(format!("sa.{ext}"))).unwrap(), fs::read(dir.join(format!("sb.{ext}"))).unwrap());
    }
    cleanup(&dir);
}

#[test]
fn new_builders_render() {
    let dir = temp_dir("builders");
    let offsets: Vec<f64> = (0..=24).chain([30, 36]).map(f64::from).collect();
    let mut chart = LineChart::new("many").y_range(0.0, 1.0).x_ticks_at(&offsets);
    for id in 0..9 {
        let pts: Vec<(f64, f64)> = offsets.iter().map(|&o| (o, 1.0 / (1.0 + o / (3.0 + id as f64)))).collect();
        let lo = pts.iter().map(|p| (p.1 - 0.1).max(0.0)).collect();
        let hi = pts.iter().map(|p| (p.1 + 0.1).min(1.0)).collect();
        chart = chart.series(Series::new(format!("e{id}"), pts).band(lo, hi).category(id));
    }
    chart = chart.ref_line(RefLine::vertical(6.0).label("sigma")).ref_line(RefLine::vertical(12.0).label("2 sigma"));
    let grid = PanelGrid::small_multiples("small multiples", &chart, 3).context_label("other estimators");
    grid.save_png_and_svg(dir.join("sm")).unwrap();
    let (svg, _) = svg_text(&grid, "sm-text");
    assert!(svg.contains("other estimators") && svg.contains("e8"));
    let cb = LineChart::new("errors")
        .log_x(true)
        .series(Series::points("a", vec![(10.0, 0.5)]).y_errors(vec![0.4], vec![0.6]).x_errors(vec![8.0], vec![13.0]));
    cb.save_png_and_svg(dir.join("err")).unwrap();
    let bad = LineChart::new("bad").series(Series::points("a", vec![(1.0, 0.5)]).y_errors(vec![], vec![0.6]));
    assert!(matches!(bad.save(dir.join("bad.png")), Err(PlotError::InvalidData { .. })));
    let bad = HeatMap::new(1, 3, vec![1.0; 3]).x_centers(&[0.0, 2.0, 1.0]);
    assert!(matches!(bad.save(dir.join("bad.png")), Err(PlotError::InvalidData { .. })));
    cleanup(&dir);
}
