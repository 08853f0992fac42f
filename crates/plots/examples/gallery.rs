//! Writes one example of every figure kind the driftlock runner draws (PNG
//! and SVG) into a directory, from realistic synthetic data:
//! `cargo run --release -p driftlock-plots --example gallery -- OUT_DIR`.
//!
//! Each figure is built the way the runner should build it (stable colours
//! from the registry position, true-valued heat-map axes, error bars on
//! rates, small multiples for many estimators, ...), so the calls here are
//! the reference for the runner's call sites.

use driftlock_plots::{
    palette, ColorMap, Dash, HeatMap, LabelledPoint, LegendPosition, LineChart, LineDrawing, Marker, Overlay,
    PanelGrid, RefLine, Series,
};

/// The estimator registry, in registry order (position = category id).
const REGISTRY: [&str; 11] = [
    "thesis-grid",
    "grid",
    "expanding-grid",
    "thesis-newton",
    "newton",
    "exhaustive",
    "nelder-mead",
    "lbfgs",
    "gauss-newton",
    "particle-swarm",
    "simulated-annealing",
];

/// A deterministic pseudo-random number in [0, 1).
fn noise(k: u64) -> f64 {
    let mut x = k.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ 0xD1B5_4A32_D192_ED03;
    x ^= x >> 31;
    x = x.wrapping_mul(0xBF58_476D_1CE4_E5B9);
    x ^= x >> 29;
    (x >> 11) as f64 / (1u64 << 53) as f64
}

/// Lock-in rate of estimator `e` at offset `o` and sigma `s`.
fn rate(e: usize, o: f64, s: f64) -> f64 {
    let reach = [1.2, 1.5, 1.9, 0.4, 0.9, 6.0, 1.4, 1.0, 0.8, 2.4, 1.7][e];
    let floor = [0.2, 0.2, 0.25, 0.0, 0.05, 0.0, 0.2, 0.1, 0.12, 0.3, 0.2][e];
    let basin = 6.0 * reach * (0.6 + s / 30.0);
    let r = floor + (0.97 - floor) / (1.0 + (o / basin).powi(4));
    (r + 0.06 * (noise((e as u64) << 20 ^ (o as u64) << 8 ^ s as u64) - 0.5)).clamp(0.0, 1.0)
}

/// Wilson 95 % interval of k successes in n trials.
fn wilson(p: f64, n: f64) -> (f64, f64) {
    let z: f64 = 1.96;
    let d = 1.0 + z * z / n;
    let c = (p + z * z / (2.0 * n)) / d;
    let h = z * (p * (1.0 - p) / n + z * z / (4.0 * n * n)).sqrt() / d;
    ((c - h).max(0.0), (c + h).min(1.0))
}

fn rate_series(name: &str, id: usize, pts: &[(f64, f64)], trials: f64) -> Series {
    let (lo, hi): (Vec<f64>, Vec<f64>) = pts.iter().map(|p| wilson(p.1, trials)).unzip();
    Series::new(name, pts.to_vec()).band(lo, hi).category(id)
}

fn main() -> Result<(), driftlock_plots::PlotError> {
    let out = std::path::PathBuf::from(std::env::args().nth(1).unwrap_or_else(|| "target/plots-gallery".into()));
    let sub = "thesis terrain, range criterion, exact ranging, gaussian noise, 64 trials per point";
    let trials = 64.0;
    let offsets: Vec<f64> = (0..=24).step_by(3).chain([30, 36]).map(f64::from).collect();
    let sigmas = [3.0, 6.0, 12.0];

    // 1. Lock-in against offset, one panel per sigma, few estimators:
    //    shared x range, distinct reference-line styles, stable colours.
    let few = [0usize, 6, 9];
    let panels: Vec<LineChart> = sigmas
        .iter()
        .map(|&s| {
            let mut c = LineChart::new(format!("sigma = {s} in"))
                .x_label("offset (in)")
                .y_label("lock-in rate")
                .y_range(0.0, 1.0)
                .x_ticks_at(&offsets);
            for &e in &few {
                let pts: Vec<(f64, f64)> = offsets.iter().map(|&o| (o, rate(e, o, s))).collect();
                c = c.series(rate_series(REGISTRY[e], e, &pts, trials));
            }
            c.ref_line(RefLine::vertical(s).label("sigma").dash(Dash::Dashed))
                .ref_line(RefLine::vertical(2.0 * s).label("2 sigma").dash(Dash::Dotted))
        })
        .collect();
    PanelGrid::new(format!("Lock-in rate against offset\n{sub}"), 3)
        .panels(panels)
        .share_x(true)
        .share_y(true)
        .size(1500, 620)
        .save_png_and_svg(out.join("lockin_vs_offset"))?;

    // 2. The same with all eleven estimators: small multiples, one panel per
    //    estimator, for one sigma (the others in grey behind).
    let s = 6.0;
    let mut all =
        LineChart::new("").x_label("offset (in)").y_label("lock-in rate").y_range(0.0, 1.0).x_ticks_at(&offsets);
    for (e, name) in REGISTRY.iter().enumerate() {
        let pts: Vec<(f64, f64)> = offsets.iter().map(|&o| (o, rate(e, o, s))).collect();
        all = all.series(rate_series(name, e, &pts, trials));
    }
    all = all
        .ref_line(RefLine::vertical(s).label("sigma").dash(Dash::Dashed))
        .ref_line(RefLine::vertical(2.0 * s).label("2 sigma").dash(Dash::Dotted));
    PanelGrid::small_multiples(format!("Lock-in rate against offset, sigma = {s} in\n{sub}"), &all, 4)
        .context_label("other estimators")
        .size(1600, 1150)
        .save_png_and_svg(out.join("lockin_vs_offset_many"))?;

    // 3. Lock-in against offset / sigma, one panel per estimator, sigmas in
    //    ordered colours, shared axes.
    let panels: Vec<LineChart> = [0usize, 5, 6, 9]
        .iter()
        .map(|&e| {
            let mut c = LineChart::new(REGISTRY[e]).x_label("offset / sigma").y_label("lock-in rate").y_range(0.0, 1.0);
            for (k, &s) in sigmas.iter().enumerate() {
                let pts: Vec<(f64, f64)> = offsets.iter().map(|&o| (o / s, rate(e, o, s))).collect();
                let (lo, hi): (Vec<f64>, Vec<f64>) = pts.iter().map(|p| wilson(p.1, trials)).unzip();
                c = c.series(
                    Series::new(format!("sigma {s} in"), pts)
                        .band(lo, hi)
                        .color(palette::ordered(k, sigmas.len()))
                        .marker(Marker::nth(k)),
                );
            }
            c.ref_line(RefLine::vertical(2.0).label("2 sigma").dash(Dash::Dotted))
        })
        .collect();
    PanelGrid::new(format!("Lock-in rate against offset / sigma\n{sub}"), 4)
        .panels(panels)
        .share_x(true)
        .share_y(true)
        .size(1600, 620)
        .save_png_and_svg(out.join("lockin_vs_ratio"))?;

    // 4. Lock-in heat map over non-uniform offsets and three sigmas.
    let hm_offsets: Vec<f64> = (0..=24).chain([30, 36]).map(f64::from).collect();
    let hm_sigmas = [3.0, 6.0, 12.0];
    let values: Vec<f64> = hm_sigmas.iter().flat_map(|&s| hm_offsets.iter().map(move |&o| rate(6, o, s))).collect();
    HeatMap::new(hm_sigmas.len(), hm_offsets.len(), values)
        .title(format!("nelder-mead: lock-in rate\n{sub}"))
        .x_centers(&hm_offsets)
        .y_centers(&hm_sigmas)
        .x_label("offset (in)")
        .y_label("INS sigma (in)")
        .colorbar_label("lock-in rate")
        .value_range(0.0, 1.0)
        .size(1200, 560)
        .save_png_and_svg(out.join("heatmap_lockin"))?;

    // 5. Cost against benefit: eleven estimators, log x with IQR whiskers,
    //    Wilson error bars on the rate, labels that hide no marker.
    let evals = [49.0, 64.0, 75.0, 10.0, 100.0, 4500.0, 160.0, 650.0, 380.0, 500.0, 230.0];
    let mut cb = LineChart::new(format!("Cost against benefit\n{sub}"))
        .x_label("median criterion evaluations per trial")
        .y_label("overall lock-in rate")
        .y_range(0.0, 1.0)
        .log_x(true)
        .legend(LegendPosition::Hidden);
    for (e, name) in REGISTRY.iter().enumerate() {
        let y = offsets.iter().map(|&o| rate(e, o, 6.0)).sum::<f64>() / offsets.len() as f64;
        let (lo, hi) = wilson(y, trials * offsets.len() as f64);
        let x = evals[e];
        cb = cb.series(
            Series::points(*name, vec![(x, y)])
                .category(e)
                .y_errors(vec![lo], vec![hi])
                .x_errors(vec![x * 0.8], vec![x * 1.3])
                .point_labels([*name]),
        );
    }
    cb.size(1200, 800).save_png_and_svg(out.join("cost_benefit"))?;

    // 6. Basin of attraction: median final error per starting offset.
    let n = 21;
    let grid: Vec<f64> = (0..n).map(|i| -30.0 + 3.0 * i as f64).collect();
    let basin: Vec<f64> = grid
        .iter()
        .flat_map(|&dy| {
            grid.iter().map(move |&dx| {
                let r = (dx * dx + dy * dy).sqrt();
                if r < 14.0 + 4.0 * (dx * 0.2).sin() {
                    0.3 * noise((dx * 100.0 + dy) as u64)
                } else {
                    r * (0.6 + 0.4 * noise((dx * 7.0 + dy * 3.0) as u64))
                }
            })
        })
        .collect();
    HeatMap::new(n, n, basin)
        .title(format!("thesis-grid, sigma 12 in: median final error\n{sub}"))
        .x_centers(&grid)
        .y_centers(&grid)
        .equal_aspect(true)
        .x_label("starting offset dx (in)")
        .y_label("starting offset dy (in)")
        .colorbar_label("median final error (in)")
        .value_range(0.0, 40.0)
        .point(LabelledPoint::new(0.0, 0.0, "truth").color(palette::WHITE).marker(Marker::Star))
        .size(1100, 1000)
        .save_png_and_svg(out.join("basin"))?;

    // 6b. Heat maps as panels: a posterior after 1, 2, 4, 8 frames, each
    //     with its own axes and colour bar.
    let mut posterior = PanelGrid::new(format!("Posterior after 1, 2, 4, 8 frames\n{sub}"), 4).size(2000, 560);
    for frames in [1.0f64, 2.0, 4.0, 8.0] {
        let n = 41;
        let half = 2.0 / frames.sqrt();
        let c: Vec<f64> = (0..n).map(|i| -half + 2.0 * half * (i as f64 + 0.5) / n as f64).collect();
        let values = (0..n * n)
            .map(|k| {
                let (x, y) = (c[k % n], c[k / n]);
                (-frames * (x * x + 2.0 * y * y - x * y) / 0.5).exp()
            })
            .collect();
        posterior = posterior.heat_map(
            HeatMap::new(n, n, values)
                .title(format!("after {frames} frame{}", if frames == 1.0 { "" } else { "s" }))
                .extent(-half, half, -half, half)
                .x_label("x - true x (in)")
                .y_label("y - true y (in)")
                .colorbar_label("density")
                .point(LabelledPoint::new(0.0, 0.0, "truth").color(palette::WHITE).marker(Marker::Star)),
        );
    }
    posterior.save_png_and_svg(out.join("posterior_panels"))?;

    // 7. Tracked cells: every tip fused into the cell (small translucent
    //    points), the tracked beam's own tips marked, the filtered altitude
    //    with its ±1 sd band, the truth as a reference line.
    let walker = "40 scans, thesis terrain, march ranging, gaussian noise, listing variance";
    let panels: Vec<LineChart> = [(61, 19.8), (204, -17.8), (336, -19.8)]
        .iter()
        .map(|&(beam, truth)| {
            let mut fused = Vec::new();
            let mut own = Vec::new();
            let mut filtered = Vec::new();
            let (mut lo, mut hi) = (Vec::new(), Vec::new());
            let (mut est, mut var) = (truth + 2.0, 4.0f64);
            for scan in 1..=40 {
                let k = 2 + (noise(beam * 1000 + scan) * 5.0) as u64;
                for t in 0..k {
                    let z = truth + 2.0 * (noise(beam * 77 + scan * 13 + t) - 0.5) * 2.2;
                    fused.push((scan as f64, z));
                    if t == 0 {
                        own.push((scan as f64, z));
                    }
                    let r = 1.2;
                    let g = var / (var + r);
                    est += g * (z - est);
                    var *= 1.0 - g;
                }
                filtered.push((scan as f64, est));
                lo.push(est - var.sqrt());
                hi.push(est + var.sqrt());
            }
            LineChart::new(format!("cell of beam {beam}"))
                .x_label("scan")
                .y_label("altitude (in)")
                .series(
                    Series::points("tip fused into the cell", fused)
                        .color(palette::SKY_BLUE)
                        .marker(Marker::Circle)
                        .marker_size(3)
                        .outline(false)
                        .opacity(0.55),
                )
                .series(
                    Series::points("tracked beam's tip", own)
                        .color(palette::BLUE)
                        .marker(Marker::Diamond)
                        .marker_size(5)
                        .outline(false),
                )
                .series(Series::line("filtered (±1 sd)", filtered).band(lo, hi).color(palette::VERMILLION))
                .ref_line(RefLine::horizontal(truth).label("truth").dash(Dash::Dashed))
        })
        .collect();
    PanelGrid::new(format!("Filtered altitude against scan\n{walker}"), 3)
        .panels(panels)
        .share_x(true)
        .size(1500, 560)
        .save_png_and_svg(out.join("cells"))?;

    // 8. Map error and std over the walker's observed cells: a wide strip,
    //    equal aspect; the canvas shrinks to the map.
    let (rows, cols) = (16, 56);
    let observed = |r: usize, c: usize| {
        (2..14).contains(&r) && ((2..12).contains(&c) || (16..40).contains(&c) || (50..54).contains(&c))
    };
    let err: Vec<f64> = (0..rows * cols)
        .map(|i| {
            let (r, c) = (i / cols, i % cols);
            if observed(r, c) {
                (noise(i as u64) - 0.5) * 3.0 + if c > 49 { -8.0 * noise(i as u64 + 5) } else { 0.0 }
            } else {
                f64::NAN
            }
        })
        .collect();
    let sd: Vec<f64> = err
        .iter()
        .enumerate()
        .map(|(i, e)| if e.is_nan() { f64::NAN } else { 0.4 + 0.9 * noise(i as u64 * 3) })
        .collect();
    let m = err.iter().filter(|v| v.is_finite()).fold(0.0f64, |m, v| m.max(v.abs()));
    HeatMap::new(rows, cols, err)
        .title(format!("Filtered altitude error (map − truth)\n{walker}"))
        .extent(198.0, 198.0 + 6.0 * cols as f64, -351.0, -351.0 + 6.0 * rows as f64)
        .rows_top_down(true)
        .equal_aspect(true)
        .x_label("x, forward (in)")
        .y_label("y, right (in)")
        .colorbar_label("error (in)")
        .colormap(ColorMap::RdBu)
        .value_range(-m, m)
        .size(1100, 900)
        .save_png_and_svg(out.join("map_error"))?;
    HeatMap::new(rows, cols, sd)
        .title(format!("Filter standard deviation\n{walker}"))
        .extent(198.0, 198.0 + 6.0 * cols as f64, -351.0, -351.0 + 6.0 * rows as f64)
        .rows_top_down(true)
        .equal_aspect(true)
        .x_label("x, forward (in)")
        .y_label("y, right (in)")
        .colorbar_label("standard deviation (in)")
        .size(1100, 900)
        .save_png_and_svg(out.join("map_std"))?;

    // 9. Terrain colour maps: 128 x 128 rings and a 344 x 403 DEM (dense:
    //    embedded as an image in SVG).
    let t: Vec<f64> = (0..128 * 128)
        .map(|i| {
            let (r, c) = ((i / 128) as f64 - 64.0, (i % 128) as f64 - 60.0);
            let d = (r * r + c * c).sqrt();
            40.0 * (d / 9.0).cos() * (-d / 80.0).exp() + 6.0 * (noise(i as u64) - 0.5)
        })
        .collect();
    HeatMap::new(128, 128, t)
        .title("Terrain thesis (rand1=13, rand2=17): 128 x 128 cells of 6 in")
        .extent(0.0, 768.0, -768.0, 0.0)
        .rows_top_down(true)
        .equal_aspect(true)
        .x_label("x, forward (in)")
        .y_label("y, right (in)")
        .colorbar_label("altitude (in)")
        .size(1200, 1000)
        .save_png_and_svg(out.join("terrain"))?;
    let (dr, dc) = (344, 403);
    let dem: Vec<f64> = (0..dr * dc)
        .map(|i| {
            let (r, c) = ((i / dc) as f64, (i % dc) as f64);
            300.0
                + 80.0 * ((c - 1.3 * r) / 40.0).sin()
                + 30.0 * (r / 23.0).cos() * (c / 31.0).sin()
                + 8.0 * noise(i as u64)
        })
        .collect();
    HeatMap::new(dr, dc, dem)
        .title("Terrain dem (jacksboro_fault_dem.asc): 344 x 403 cells of 6 in")
        .extent(0.0, 6.0 * dc as f64, -6.0 * dr as f64, 0.0)
        .rows_top_down(true)
        .equal_aspect(true)
        .x_label("x, forward (in)")
        .y_label("y, right (in)")
        .colorbar_label("altitude (in)")
        .size(1200, 1000)
        .save_png_and_svg(out.join("dem"))?;

    // 10. Elevation-oblique wire frame.
    let n = 64;
    let h = |i: usize, j: usize| {
        let (x, y) = (i as f64 - 30.0, j as f64 - 32.0);
        let d = (x * x + y * y).sqrt();
        40.0 * (d / 9.0).cos() * (-d / 80.0).exp()
    };
    let proj = |i: usize, j: usize| (i as f64 * 12.0 + 0.5 * j as f64 * 12.0, h(i, j) + 0.5 * j as f64 * 12.0);
    let mut lines: Vec<Vec<(f64, f64)>> = (0..n).map(|j| (0..n).map(|i| proj(i, j)).collect()).collect();
    lines.extend((0..n).map(|i| (0..n).map(|j| proj(i, j)).collect::<Vec<_>>()));
    LineDrawing::new("Terrain thesis: elevation-oblique view (thesis Eqs. 4.1-4.4)")
        .polylines(lines)
        .color(palette::BLUE)
        .width(1)
        .axes(true)
        .x_label("u = x + 0.5 depth (in)")
        .y_label("v = altitude + 0.5 depth (in)")
        .save_png_and_svg(out.join("terrain_oblique"))?;

    // 11. Criterion landscape of `driftlock estimate --plot`.
    let (rows, cols) = (61, 61);
    let phi: Vec<f64> = (0..rows * cols)
        .map(|i| {
            let (r, c) = ((i / cols) as f64 - 30.0, (i % cols) as f64 - 30.0);
            let d = (r * r + c * c).sqrt();
            (d / 10.0).powi(2).min(4.0) + 0.6 * (c / 3.0).sin() * (r / 4.0).cos() + 0.2 * noise(i as u64)
        })
        .collect();
    HeatMap::new(rows, cols, phi)
        .title("Phi (range criterion) around the truth: nelder-mead from offset (18, -17), sigma 12 in")
        .extent_from_centers(120.0, 180.0, -333.125, -273.125)
        .equal_aspect(true)
        .x_label("x (in)")
        .y_label("y (in)")
        .colorbar_label("phi (in²)")
        .overlay(
            Overlay::new(vec![(168.0, -320.1), (160.0, -312.0), (155.0, -306.0), (151.0, -304.0), (150.0, -303.1)])
                .color(palette::VERMILLION)
                .marker(Marker::Circle)
                .width(3)
                .label("nelder-mead"),
        )
        .point(LabelledPoint::new(150.0, -303.125, "truth").color(palette::SKY_BLUE).marker(Marker::Cross))
        .point(LabelledPoint::new(168.0, -320.125, "INS").color(palette::ORANGE).marker(Marker::Square))
        .point(LabelledPoint::new(150.4, -303.4, "estimate").color(palette::VERMILLION).marker(Marker::Triangle))
        .size(1200, 1000)
        .save_png_and_svg(out.join("landscape"))?;

    // 12. A log-y line chart with eight series, legend outside.
    let mut many = LineChart::new("Final error by estimator")
        .x_label("trial")
        .y_label("error (in)")
        .log_y(true)
        .legend(LegendPosition::OutsideRight);
    for k in 0..8 {
        let pts =
            (0..15).map(|i| (f64::from(i), 0.01 * 2f64.powf(f64::from(k) + (f64::from(i) * 0.7).sin()))).collect();
        many = many.series(Series::new(REGISTRY[k as usize], pts).category(k as usize));
    }
    many.save_png_and_svg(out.join("line_chart_log_y"))?;

    // 13. A short log axis (less than a decade): still two labelled ticks.
    LineChart::new("Evaluations against sigma")
        .x_label("INS sigma (in)")
        .y_label("median evaluations")
        .log_y(true)
        .series(Series::new("nelder-mead", vec![(3.0, 150.0), (6.0, 190.0), (12.0, 260.0), (18.0, 390.0)]).category(6))
        .size(900, 600)
        .save_png_and_svg(out.join("short_log_axis"))?;

    println!("wrote gallery to {}", out.display());
    Ok(())
}
