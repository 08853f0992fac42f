//! Writes one example of every figure type (PNG and SVG) into a directory:
//! `cargo run --release -p driftlock-plots --example gallery -- OUT_DIR`.

use driftlock_plots::{
    ColorMap, HeatMap, LabelledPoint, LegendPosition, LineChart, LineDrawing, Marker, Overlay, PanelGrid, RefLine,
    Series,
};

fn main() -> Result<(), driftlock_plots::PlotError> {
    let out = std::path::PathBuf::from(std::env::args().nth(1).unwrap_or_else(|| "target/plots-gallery".into()));

    // Cost landscape with an optimizer trajectory.
    let (rows, cols) = (60, 80);
    let values: Vec<f64> = (0..rows * cols)
        .map(|i| {
            let (r, c) = ((i / cols) as f64 / rows as f64, (i % cols) as f64 / cols as f64);
            let v = ((r - 0.5).powi(2) + (c - 0.4).powi(2)) * 10.0 + (c * 12.0).sin() * 0.4;
            if i % 173 == 0 {
                f64::NAN
            } else {
                v
            }
        })
        .collect();
    HeatMap::new(rows, cols, values)
        .title("Cost landscape around the INS fix")
        .extent_from_centers(-4.0, 4.0, -3.0, 3.0)
        .x_label("x offset (in)")
        .y_label("y offset (in)")
        .colorbar_label("RMS range residual (in)")
        .overlay(Overlay::new(vec![(-3.0, 2.5), (-2.0, 1.0), (-1.2, 0.3), (-0.8, 0.0)]).label("Nelder–Mead"))
        .overlay(Overlay::new(vec![(3.0, -2.5), (1.5, -1.0), (0.0, -0.3), (-0.8, 0.0)]).label("gradient descent"))
        .point(LabelledPoint::new(-0.8, 0.0, "truth"))
        .point(LabelledPoint::new(-3.0, 2.5, "INS start").marker(Marker::Circle))
        .save_png_and_svg(out.join("heatmap"))?;

    // Signed errors, diverging map, equal aspect.
    let errs: Vec<f64> =
        (0..40 * 60).map(|i| (((i % 60) as f64) * 0.15).sin() * (((i / 60) as f64) * 0.1).cos() * 0.3).collect();
    HeatMap::new(40, 60, errs)
        .title("Signed range error")
        .extent(0.0, 60.0, 0.0, 40.0)
        .x_label("x (in)")
        .y_label("y (in)")
        .colorbar_label("error (in)")
        .colormap(ColorMap::RdBu)
        .equal_aspect(true)
        .save_png_and_svg(out.join("heatmap_diverging"))?;

    // Rates with 95 % bands.
    let xs: Vec<f64> = (0..12).map(|i| 0.25 * f64::from(i)).collect();
    let mut chart =
        LineChart::new("Lock rate vs INS drift").x_label("INS drift σ (in)").y_label("lock rate").y_range(0.0, 1.0);
    for (k, name) in ["Nelder–Mead", "grid search", "ICP"].iter().enumerate() {
        let f = |x: f64| 1.0 / (1.0 + (x / (1.0 + k as f64 * 0.5)).powi(2));
        let pts = xs.iter().map(|&x| (x, f(x))).collect();
        let lo = xs.iter().map(|&x| (f(x) - 0.08).max(0.0)).collect();
        let hi = xs.iter().map(|&x| (f(x) + 0.08).min(1.0)).collect();
        chart = chart.series(Series::new(*name, pts).band(lo, hi));
    }
    chart
        .ref_line(RefLine::horizontal(0.5).label("50 %"))
        .ref_line(RefLine::vertical(1.0))
        .save_png_and_svg(out.join("line_chart"))?;

    // Cost vs benefit scatter, log x, labelled points.
    let names = ["Nelder–Mead", "grid search", "ICP", "PSO", "BFGS"];
    let pts = vec![(120.0, 0.4), (40_000.0, 0.15), (900.0, 0.7), (15_000.0, 0.2), (300.0, 0.5)];
    LineChart::new("Cost vs benefit")
        .x_label("cost function evaluations")
        .y_label("median position error (in)")
        .log_x(true)
        .x_range(10.0, 100_000.0)
        .legend(LegendPosition::Hidden)
        .series(Series::points("estimators", pts).point_labels(names))
        .save_png_and_svg(out.join("scatter"))?;

    // Panels sharing a legend.
    let panels = [0.5, 1.0, 2.0].map(|s: f64| {
        let mut c = LineChart::new(format!("σ = {s} in")).x_label("iteration").y_label("error (in)");
        for (k, name) in ["Nelder–Mead", "gradient descent", "PSO"].iter().enumerate() {
            let pts = (0..30).map(|i| (f64::from(i), s * (-(f64::from(i)) / (4.0 + 3.0 * k as f64)).exp())).collect();
            c = c.series(Series::line(*name, pts));
        }
        c
    });
    PanelGrid::new("Convergence by initial drift", 3)
        .panels(panels)
        .share_y(true)
        .save_png_and_svg(out.join("panels"))?;

    // Wire frame.
    let n = 30;
    let h = |i: usize, j: usize| ((i as f64) * 0.3).sin() * ((j as f64) * 0.2).cos() * 2.0;
    let proj = |i: usize, j: usize| (i as f64 + 0.5 * j as f64, 0.45 * j as f64 + h(i, j));
    let mut lines: Vec<Vec<(f64, f64)>> = (0..n).map(|j| (0..n).map(|i| proj(i, j)).collect()).collect();
    lines.extend((0..n).map(|i| (0..n).map(|j| proj(i, j)).collect::<Vec<_>>()));
    LineDrawing::new("Terrain, oblique wire frame").polylines(lines).save_png_and_svg(out.join("wireframe"))?;

    // All eight palette colours, log y, legend outside on the right.
    let mut many = LineChart::new("Final error by estimator")
        .x_label("trial")
        .y_label("error (in)")
        .log_y(true)
        .legend(LegendPosition::OutsideRight);
    for k in 0..8 {
        let pts =
            (0..15).map(|i| (f64::from(i), 0.01 * 2f64.powf(f64::from(k) + (f64::from(i) * 0.7).sin()))).collect();
        many = many.series(Series::new(format!("estimator {}", k + 1), pts));
    }
    many.save_png_and_svg(out.join("line_chart_log_y"))?;

    // Wire frame with axes.
    let mut grid = LineDrawing::new("Wire frame with axes").axes(true).x_label("screen x").y_label("screen y");
    for j in 0..10 {
        grid = grid.polyline((0..40).map(|i| (f64::from(i), f64::from(j) + (f64::from(i) * 0.3).sin())).collect());
    }
    grid.save_png_and_svg(out.join("wireframe_axes"))?;

    println!("wrote gallery to {}", out.display());
    Ok(())
}
