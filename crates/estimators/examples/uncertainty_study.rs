//! A small in-crate study of the new estimators against the "done"
//! criteria (the experiment suite measures them at scale):
//!
//! 1. `branch-and-bound` against `exhaustive` (same window and lattice): same
//!    optimum, fraction of evaluations.
//! 2. Lock-in from offsets within 3 sigma with 8 noisy frames: `point-mass`,
//!    `particle`, one-frame `exhaustive`, `thesis-grid`.
//! 3. Locked-in RMSE against the Cramér-Rao bound and the mean NEES of the
//!    filters on exact-bilinear ranging.
//! 4. Flat terrain and ridges: the degeneracy flag and the weak axis.
//!
//! `cargo run --release -p estimators --example uncertainty_study [TRIALS [SECTIONS]]`
//! (default 24 trials per cell and sections `1234`; a few minutes on one core).

use estimators::uncertainty::{fisher_information, nees, nees_mean_band, NoiseModel};
use estimators::{registry, CriterionKind, DropoutPolicy, EstimatorConfig, FrameInput, SearchInput};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use terrain_sim::{Pose, RangeNoise, Ranging, ScanPattern, Scanner, Terrain, TerrainSpec};

/// Poses on the thesis terrain whose footprints stay on the map.
fn poses() -> Vec<Pose> {
    let mut v = Vec::new();
    for x in [100.0, 150.0, 250.0, 330.0] {
        for y in [-150.625, -303.125, -452.375, -610.5] {
            v.push(Pose::level(x, y, -120.0));
        }
    }
    v
}

struct Trial {
    pose: Pose,
    offset: [f64; 2],
    seed: u64,
}

fn trials(n: usize, sigma: f64, seed: u64) -> Vec<Trial> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let poses = poses();
    (0..n)
        .map(|k| {
            let r = 3.0 * sigma * rng.random::<f64>().sqrt();
            let a = std::f64::consts::TAU * rng.random::<f64>();
            Trial { pose: poses[k % poses.len()], offset: [r * a.cos(), r * a.sin()], seed: 1000 + k as u64 }
        })
        .collect()
}

fn frames(
    map: &Terrain,
    scanner: &Scanner,
    t: &Trial,
    count: u64,
) -> (terrain_sim::PreparedScan, Vec<Vec<Option<f64>>>) {
    let scan = scanner.prepare(&t.pose);
    let f = (0..count)
        .map(|k| {
            let mut m = scan.ranges(map, t.pose.position());
            RangeNoise::default().apply(&mut m, t.seed, k);
            m
        })
        .collect();
    (scan, f)
}

/// Runs `name` as a tracker over the frames; returns the last estimate.
fn track(
    name: &str,
    map: &Terrain,
    scan: &terrain_sim::PreparedScan,
    frames: &[Vec<Option<f64>>],
    kind: CriterionKind,
    t: &Trial,
    sigma: f64,
) -> estimators::Estimate {
    let estimator = EstimatorConfig::parse(name).unwrap().build().unwrap();
    let start = [t.pose.x_in + t.offset[0], t.pose.y_in + t.offset[1]];
    let mut tracker = estimator.tracker(start, sigma);
    let mut last = None;
    for (k, m) in frames.iter().enumerate() {
        let c = kind.build(map, scan, m, t.pose.z_in, DropoutPolicy::MeanScaled);
        last = Some(
            tracker
                .update(&FrameInput { criterion: &*c, motion_in: [0.0, 0.0], seed: t.seed * 31 + k as u64 })
                .unwrap(),
        );
    }
    last.unwrap()
}

fn error(e: &estimators::Estimate, t: &Trial) -> [f64; 2] {
    [e.position[0] - t.pose.x_in, e.position[1] - t.pose.y_in]
}

fn locked(err: [f64; 2]) -> bool {
    err[0].abs() <= 3.0 && err[1].abs() <= 3.0
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let n: usize = std::env::args().nth(1).and_then(|a| a.parse().ok()).unwrap_or(24);
    let sections = std::env::args().nth(2).unwrap_or_else(|| "1234".into());
    let map = TerrainSpec::default().build().unwrap();

    if sections.contains('1') {
        println!(
            "## 1. branch-and-bound vs exhaustive (height criterion, one noisy frame, default window and lattice)\n"
        );
        println!("| ranging | sigma | trials | same optimum | median evaluations bnb / exhaustive | median nodes |");
        println!("|---|---|---|---|---|---|");
        for ranging in [Ranging::March, Ranging::ExactBilinear] {
            for sigma in [6.0, 12.0] {
                let scanner = Scanner::new(ScanPattern::thesis(), ranging);
                let (mut same, mut ratios, mut nodes) = (0, Vec::new(), Vec::new());
                for t in trials(n, sigma, 1) {
                    let (scan, f) = frames(&map, &scanner, &t, 1);
                    let start = [t.pose.x_in + t.offset[0], t.pose.y_in + t.offset[1]];
                    let run = |name: &str| {
                        let c = CriterionKind::Height.build(&map, &scan, &f[0], t.pose.z_in, DropoutPolicy::MeanScaled);
                        let e = EstimatorConfig::parse(name).unwrap().build().unwrap();
                        e.estimate(&SearchInput { criterion: &*c, start, sigma_in: sigma, seed: 0 }).unwrap()
                    };
                    let (ex, bb) = (run("exhaustive"), run("branch-and-bound"));
                    same += usize::from(ex.position.map(f64::to_bits) == bb.position.map(f64::to_bits));
                    ratios.push(bb.evaluations as f64 / ex.evaluations as f64);
                    nodes.push(bb.iterations as f64);
                }
                println!(
                    "| {} | {sigma} | {n} | {same} | {:.4} | {:.0} |",
                    ranging.name(),
                    median(ratios),
                    median(nodes)
                );
            }
        }
    }
    if sections.contains('2') {
        println!("\n## 2. lock-in from offsets within 3 sigma (uniform in the disc), 8 noisy frames (thesis-grid, point-mass, particle) or 1 (exhaustive)\n");
        println!("| criterion | ranging | sigma | trials | exhaustive (1 frame) | thesis-grid | point-mass | particle | point-mass suspect when not locked / locked |");
        println!("|---|---|---|---|---|---|---|---|---|");
        for (kind, ranging, count) in
            [(CriterionKind::Height, Ranging::March, n), (CriterionKind::Range, Ranging::March, n / 2)]
        {
            for sigma in [6.0, 12.0] {
                let scanner = Scanner::new(ScanPattern::thesis(), ranging);
                let mut locks = [0usize; 4];
                let (mut suspect_unlocked, mut unlocked, mut suspect_locked) = (0, 0, 0);
                for t in trials(count, sigma, 2) {
                    let (scan, f) = frames(&map, &scanner, &t, 8);
                    let ex = track("exhaustive", &map, &scan, &f[..1], kind, &t, sigma);
                    let tg = track("thesis-grid", &map, &scan, &f, kind, &t, sigma);
                    let pm = track("point-mass", &map, &scan, &f, kind, &t, sigma);
                    let pf = track("particle", &map, &scan, &f, kind, &t, sigma);
                    for (k, e) in [&ex, &tg, &pm, &pf].into_iter().enumerate() {
                        locks[k] += usize::from(locked(error(e, &t)));
                    }
                    if std::env::var("STUDY_VERBOSE").is_ok() && !locked(error(&pm, &t)) {
                        eprintln!(
                        "{} sigma {sigma} pose ({}, {}) offset {:?}: exhaustive {:?} pm {:?} pm consistency {:?} multimodality {:?} degenerate {}",
                        kind.name(), t.pose.x_in, t.pose.y_in, t.offset, error(&ex, &t), error(&pm, &t), pm.consistency, pm.multimodality, pm.is_degenerate()
                    );
                    }
                    if locked(error(&pm, &t)) {
                        suspect_locked += usize::from(pm.suspect);
                    } else {
                        unlocked += 1;
                        suspect_unlocked += usize::from(pm.suspect);
                    }
                }
                println!(
                "| {} | {} | {sigma} | {count} | {} | {} | {} | {} | {suspect_unlocked}/{unlocked} / {suspect_locked}/{} |",
                kind.name(),
                ranging.name(),
                locks[0],
                locks[1],
                locks[2],
                locks[3],
                count - unlocked
            );
            }
        }
    }
    if sections.contains('3') {
        println!(
            "\n## 3. locked-in RMSE vs the CRLB (8 frames), NEES: range criterion, exact-bilinear ranging, sigma 12\n"
        );
        println!("| estimator | locked / trials | RMSE x, y (in) | CRLB x, y (in, rms over trials) | RMSE / CRLB | mean NEES (95% band) |");
        println!("|---|---|---|---|---|---|");
        let scanner = Scanner::new(ScanPattern::thesis(), Ranging::ExactBilinear);
        let sigma = 12.0;
        let ts = trials(n, sigma, 3);
        for name in ["point-mass", "particle"] {
            let (mut se, mut crlb2, mut nees_sum, mut k) = ([0.0; 2], [0.0; 2], 0.0, 0usize);
            for t in &ts {
                let (scan, f) = frames(&map, &scanner, t, 8);
                let e = track(name, &map, &scan, &f, CriterionKind::Range, t, sigma);
                let err = error(&e, t);
                if !locked(err) {
                    continue;
                }
                let j = fisher_information(&map, &scan, t.pose.position(), &NoiseModel::LISTING).times(8);
                let c = j.crlb().unwrap();
                for i in 0..2 {
                    se[i] += err[i] * err[i];
                    crlb2[i] += c[i][i];
                }
                nees_sum += nees(err, e.covariance.unwrap()).unwrap_or(f64::NAN);
                k += 1;
            }
            let rmse = se.map(|s| (s / k as f64).sqrt());
            let crlb = crlb2.map(|s| (s / k as f64).sqrt());
            let (lo, hi) = nees_mean_band(k, 2, 0.95);
            println!(
                "| {name} | {k}/{n} | {:.3}, {:.3} | {:.3}, {:.3} | {:.2}, {:.2} | {:.2} ({lo:.2}..{hi:.2}) |",
                rmse[0],
                rmse[1],
                crlb[0],
                crlb[1],
                rmse[0] / crlb[0],
                rmse[1] / crlb[1],
                nees_sum / k as f64
            );
        }
    }
    if sections.contains('6') {
        println!("\n## 6. NEES and RMSE / CRLB after 1, 2, 4 and 8 frames: point-mass, range criterion, exact-bilinear ranging, sigma 12\n");
        println!("| frames | mean NEES (95% band) | RMSE / CRLB x, y |");
        println!("|---|---|---|");
        let scanner = Scanner::new(ScanPattern::thesis(), Ranging::ExactBilinear);
        let ts = trials(n, 12.0, 3);
        let mut rows = vec![(0.0, [0.0; 2], [0.0; 2]); 8];
        for t in &ts {
            let (scan, f) = frames(&map, &scanner, t, 8);
            let estimator = EstimatorConfig::parse("point-mass").unwrap().build().unwrap();
            let mut tracker = estimator.tracker([t.pose.x_in + t.offset[0], t.pose.y_in + t.offset[1]], 12.0);
            let j = fisher_information(&map, &scan, t.pose.position(), &NoiseModel::LISTING);
            for (k, m) in f.iter().enumerate() {
                let c = CriterionKind::Range.build(&map, &scan, m, t.pose.z_in, DropoutPolicy::MeanScaled);
                let e = tracker.update(&FrameInput { criterion: &*c, motion_in: [0.0, 0.0], seed: k as u64 }).unwrap();
                let err = error(&e, t);
                let crlb = j.times(k + 1).crlb().unwrap();
                rows[k].0 += nees(err, e.covariance.unwrap()).unwrap_or(f64::NAN);
                for i in 0..2 {
                    rows[k].1[i] += err[i] * err[i];
                    rows[k].2[i] += crlb[i][i];
                }
            }
        }
        let (lo, hi) = nees_mean_band(n, 2, 0.95);
        for k in [0, 1, 3, 7] {
            let (s, e2, c2) = rows[k];
            println!(
                "| {} | {:.2} ({lo:.2}..{hi:.2}) | {:.2}, {:.2} |",
                k + 1,
                s / n as f64,
                (e2[0] / c2[0]).sqrt(),
                (e2[1] / c2[1]).sqrt()
            );
        }
    }
    if sections.contains('5') {
        println!("\n## 5. false fixes: offsets of 4 to 6 sigma (outside the 3 sigma window), range criterion, march ranging, sigma 6\n");
        println!("| estimator | trials | locked | suspect when locked | suspect when not locked |");
        println!("|---|---|---|---|---|");
        let scanner = Scanner::new(ScanPattern::thesis(), Ranging::March);
        let sigma = 6.0;
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let poses = poses();
        let ts: Vec<Trial> = (0..n)
            .map(|k| {
                let r = sigma * rng.random_range(4.0..6.0);
                let a = std::f64::consts::TAU * rng.random::<f64>();
                Trial { pose: poses[k % poses.len()], offset: [r * a.cos(), r * a.sin()], seed: 5000 + k as u64 }
            })
            .collect();
        for (name, count) in [("exhaustive", 1), ("thesis-grid", 1), ("point-mass", 8)] {
            let (mut locked_n, mut s_locked, mut s_unlocked) = (0, 0, 0);
            for t in &ts {
                let (scan, f) = frames(&map, &scanner, t, count);
                let e = track(name, &map, &scan, &f, CriterionKind::Range, t, sigma);
                if locked(error(&e, t)) {
                    locked_n += 1;
                    s_locked += usize::from(e.suspect);
                } else {
                    s_unlocked += usize::from(e.suspect);
                }
            }
            println!(
                "| {name} ({count} frames) | {n} | {locked_n} | {s_locked}/{locked_n} | {s_unlocked}/{} |",
                n - locked_n
            );
        }
    }
    if sections.contains('4') {
        println!("\n## 4. degeneracy: every registered estimator, one noisy frame, height criterion, exact ranging\n");
        println!("| terrain | estimators flagged degenerate | weak axis (deg), median over estimators |");
        println!("|---|---|---|");
        for spec in ["flat", "ridges", "plane", "thesis"] {
            let terrain = TerrainSpec::parse(spec).unwrap().build().unwrap();
            let scanner = Scanner::new(ScanPattern::thesis(), Ranging::Exact);
            let t = Trial { pose: Pose::reference(), offset: [4.0, -3.0], seed: 9 };
            let (scan, f) = frames(&terrain, &scanner, &t, 1);
            let (mut flagged, mut angles, mut total) = (0, Vec::new(), 0);
            for entry in registry() {
                let e = track(entry.name, &terrain, &scan, &f, CriterionKind::Height, &t, 12.0);
                total += 1;
                if e.is_degenerate() {
                    flagged += 1;
                }
                if let Some(d) = e.degeneracy {
                    angles.push(d.weak_axis_deg());
                }
            }
            println!("| {spec} | {flagged}/{total} | {:.1} |", median(angles));
        }
    }
}
