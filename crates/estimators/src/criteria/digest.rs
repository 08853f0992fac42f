//! Bit-identity guard for the hot loops: ranges (every ranging method, the
//! thesis, ERIM and a rectangular pattern, poses with attitude, near the
//! edges, off the map and beyond the maximum range, holes, noise on and
//! off), criterion values, gradients and residuals (both criteria, both
//! dropout policies, many candidate positions), and every estimator
//! registered when the guard was written (estimate, Phi, evaluations,
//! iterations, status, trajectory), all by `to_bits`, hashed per section.
//!
//! The expected hashes were computed with the code before the performance
//! work (a9f8978). `DIGEST_DUMP=DIR` writes every pinned value, one line
//! each, to `DIR/<section>.txt` for a diff when a hash moves.

use crate::core::{Criterion, FrameInput, SearchInput};
use crate::{CriterionKind, DropoutPolicy, EstimatorConfig};
use std::io::Write;
use terrain_sim::{NoiseKind, Pose, PreparedScan, RangeNoise, Ranging, ScanPattern, Scanner, Terrain, TerrainSpec};

/// FNV-1a over 64-bit words, with an optional text dump.
pub(crate) struct Digest {
    hash: u64,
    dump: Option<std::io::BufWriter<std::fs::File>>,
}

impl Digest {
    pub(crate) fn new(section: &str) -> Self {
        let dump = std::env::var_os("DIGEST_DUMP").map(|dir| {
            let path = std::path::Path::new(&dir).join(format!("{section}.txt"));
            std::io::BufWriter::new(std::fs::File::create(path).expect("DIGEST_DUMP file"))
        });
        Digest { hash: 0xcbf2_9ce4_8422_2325, dump }
    }

    fn word(&mut self, w: u64) {
        for b in w.to_le_bytes() {
            self.hash ^= u64::from(b);
            self.hash = self.hash.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }

    pub(crate) fn push(&mut self, tag: &str, words: &[u64]) {
        for b in tag.bytes() {
            self.word(u64::from(b));
        }
        for &w in words {
            self.word(w);
        }
        if let Some(d) = self.dump.as_mut() {
            let hex: Vec<String> = words.iter().map(|w| format!("{w:016x}")).collect();
            writeln!(d, "{tag} {}", hex.join(" ")).unwrap();
        }
    }

    pub(crate) fn range(&mut self, tag: &str, r: &[Option<f64>]) {
        let words: Vec<u64> = r.iter().map(|r| r.map_or(u64::MAX, f64::to_bits)).collect();
        self.push(tag, &words);
    }

    pub(crate) fn finish(self) -> u64 {
        self.hash
    }
}

pub(crate) fn thesis() -> Terrain {
    TerrainSpec::default().build().unwrap()
}

/// The thesis terrain with holes: a block, a line and scattered cells.
pub(crate) fn holey() -> Terrain {
    let t = thesis();
    let mut alt = t.altitudes().to_vec();
    let cols = t.cols();
    for (i, a) in alt.iter_mut().enumerate() {
        let (k, l) = (i / cols, i % cols);
        if (60..66).contains(&k) && (40..47).contains(&l) || l == 70 && k > 30 || i % 97 == 5 {
            *a = f64::NAN;
        }
    }
    Terrain::from_rows(t.rows(), t.cols(), t.cell_in(), t.x0_in(), t.y0_in(), alt)
}

/// A non-square grid with a different cell size and origin.
pub(crate) fn odd_grid() -> Terrain {
    let (rows, cols) = (90, 130);
    let alt = (0..rows * cols)
        .map(|i| {
            let (k, l) = ((i / cols) as f64, (i % cols) as f64);
            12.0 * (l * 0.21).sin() * (k * 0.13).cos() + 0.05 * k - 3.0
        })
        .collect();
    Terrain::from_rows(rows, cols, 4.5, -100.0, 50.0, alt)
}

pub(crate) fn poses() -> Vec<Pose> {
    vec![
        Pose::reference(),
        Pose::level(152.3, -301.7, -120.0),
        Pose { azimuth_deg: 17.0, elevation_deg: -4.0, roll_deg: 6.0, ..Pose::level(300.0, -420.0, -110.0) },
        Pose { azimuth_deg: -160.0, elevation_deg: 3.5, roll_deg: -2.0, ..Pose::level(500.25, -250.5, -130.0) },
        Pose::level(10.0, -10.0, -120.0),
        Pose::level(740.0, -740.0, -120.0),
        Pose::level(-50.0, 50.0, -120.0),
        Pose::level(384.0, -384.0, -300.0),
        Pose { azimuth_deg: 90.0, ..Pose::level(384.0, -100.0, -60.0) },
        Pose { azimuth_deg: 45.0, ..Pose::level(200.0, -200.0, -120.0) },
    ]
}

pub(crate) const RANGINGS: [Ranging; 3] = [Ranging::March, Ranging::Exact, Ranging::ExactBilinear];

fn patterns() -> Vec<ScanPattern> {
    vec![ScanPattern::thesis(), ScanPattern::erim(), ScanPattern::parse("rect:7x9,-10,-80,60,-60").unwrap()]
}

pub(crate) fn ranges_digest() -> u64 {
    let mut d = Digest::new("ranges");
    let terrains = [("thesis", thesis()), ("holey", holey()), ("odd", odd_grid())];
    for (tname, terrain) in &terrains {
        for pattern in patterns() {
            let erim = pattern.name() == "erim";
            for ranging in RANGINGS {
                for max_range in [384.0, 200.0] {
                    if erim && max_range != 384.0 {
                        continue;
                    }
                    let mut scanner = Scanner::new(pattern.clone(), ranging);
                    scanner.max_range_in = max_range;
                    for (p, pose) in poses().iter().enumerate() {
                        if erim && (*tname != "thesis" && p % 3 != 0) {
                            continue;
                        }
                        let tag = format!("{tname}/{}/{}/{max_range}/{p}", pattern.name(), ranging.name());
                        let clean = scanner.ranges(terrain, pose);
                        d.range(&format!("{tag}/clean"), &clean);
                        if p < 3 && max_range == 384.0 {
                            for kind in [NoiseKind::Gaussian, NoiseKind::Listing] {
                                let mut r = clean.clone();
                                RangeNoise::of_kind(kind).apply(&mut r, 5 + p as u64, 2);
                                d.range(&format!("{tag}/{}", kind.name()), &r);
                            }
                        }
                    }
                }
            }
        }
    }
    d.finish()
}

/// Candidate positions around `centre`: a lattice with fractional spacing,
/// far offsets and an off-map point.
pub(crate) fn candidates(centre: [f64; 2], n: i32) -> Vec<[f64; 2]> {
    let mut out = Vec::new();
    for j in -n..=n {
        for i in -n..=n {
            out.push([centre[0] + f64::from(i) * 1.37, centre[1] + f64::from(j) * 1.37]);
        }
    }
    for k in 0..12 {
        let a = f64::from(k) * 0.83;
        let m = 3.0 * f64::from(k);
        out.push([centre[0] + m * a.cos(), centre[1] + m * a.sin()]);
    }
    out.push([1e5, 1e5]);
    out.push([centre[0].round(), centre[1].round()]);
    out
}

pub(crate) struct Frame {
    pub(crate) tag: String,
    pub(crate) map: Terrain,
    pub(crate) scan: PreparedScan,
    pub(crate) measured: Vec<Option<f64>>,
    pub(crate) pose: Pose,
}

/// Measured frames: thesis and ERIM patterns, three rangings, noise on and
/// off, with and without extra dropouts, on the thesis and the holey map.
pub(crate) fn frames() -> Vec<Frame> {
    let mut out = Vec::new();
    let pose_list = [Pose::reference(), poses()[2]];
    for (mname, map) in [("thesis", thesis()), ("holey", holey())] {
        for pattern in [ScanPattern::thesis(), ScanPattern::erim()] {
            for ranging in RANGINGS {
                for (p, pose) in pose_list.iter().enumerate() {
                    if pattern.name() == "erim" && (mname != "thesis" || p != 0) {
                        continue;
                    }
                    let scan = Scanner::new(pattern.clone(), ranging).prepare(pose);
                    for noise in [NoiseKind::None, NoiseKind::Gaussian] {
                        for holes in [false, true] {
                            let mut measured = scan.ranges(&map, pose.position());
                            RangeNoise::of_kind(noise).apply(&mut measured, 11, 0);
                            if holes {
                                measured.iter_mut().step_by(13).for_each(|m| *m = None);
                            }
                            out.push(Frame {
                                tag: format!(
                                    "{mname}/{}/{}/{p}/{}/{holes}",
                                    pattern.name(),
                                    ranging.name(),
                                    noise.name()
                                ),
                                map: map.clone(),
                                scan: scan.clone(),
                                measured,
                                pose: *pose,
                            });
                        }
                    }
                }
            }
        }
    }
    out
}

fn eval_words(c: &dyn Criterion, xy: [f64; 2]) -> Vec<u64> {
    let e = c.value(xy);
    let mut w = vec![e.phi.to_bits(), e.beams as u64];
    match c.gradient(xy) {
        Some(g) => w.extend([1, g[0].to_bits(), g[1].to_bits()]),
        None => w.push(0),
    }
    w
}

pub(crate) fn criteria_digest() -> u64 {
    let mut d = Digest::new("criteria");
    for f in frames() {
        let erim = f.scan.len() > 1000;
        let centre = [f.pose.x_in, f.pose.y_in];
        let cands = candidates(centre, if erim { 1 } else { 4 });
        for kind in [CriterionKind::Range, CriterionKind::Height] {
            for policy in [DropoutPolicy::MeanScaled, DropoutPolicy::PlainSum] {
                if kind == CriterionKind::Height && policy == DropoutPolicy::PlainSum {
                    continue;
                }
                let c = kind.build(&f.map, &f.scan, &f.measured, f.pose.z_in, policy);
                let tag = format!("{}/{}/{policy:?}", f.tag, kind.name());
                for (i, &xy) in cands.iter().enumerate() {
                    d.push(&format!("{tag}/{i}"), &eval_words(&*c, xy));
                    if i % 7 == 0 {
                        let r: Vec<u64> = c.residuals(xy).iter().map(|r| r.to_bits()).collect();
                        d.push(&format!("{tag}/{i}/res"), &r);
                    }
                }
                d.push(&format!("{tag}/evaluations"), &[c.evaluations()]);
            }
        }
    }
    d.finish()
}

/// The estimators registered at a9f8978 (a fixed list, so that estimators
/// added later do not move the hash).
pub(crate) const ESTIMATORS: [&str; 12] = [
    "thesis-grid",
    "listing-grid",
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

pub(crate) struct Trial {
    pub(crate) tag: &'static str,
    pub(crate) pattern: ScanPattern,
    pub(crate) ranging: Ranging,
    pub(crate) kind: CriterionKind,
    pub(crate) policy: DropoutPolicy,
    pub(crate) pose: Pose,
    pub(crate) offset: [f64; 2],
    pub(crate) sigma: f64,
    pub(crate) noise: NoiseKind,
    pub(crate) frames: u64,
}

pub(crate) fn trials() -> Vec<Trial> {
    let t = |tag, pattern: ScanPattern, ranging, kind, policy, pose, offset, sigma, noise, frames| Trial {
        tag,
        pattern,
        ranging,
        kind,
        policy,
        pose,
        offset,
        sigma,
        noise,
        frames,
    };
    use CriterionKind::{Height, Range};
    use DropoutPolicy::{MeanScaled, PlainSum};
    let att = poses()[2];
    vec![
        t(
            "a",
            ScanPattern::thesis(),
            Ranging::March,
            Range,
            MeanScaled,
            Pose::reference(),
            [10.0, -8.0],
            12.0,
            NoiseKind::None,
            1,
        ),
        t("b", ScanPattern::thesis(), Ranging::Exact, Range, MeanScaled, att, [-5.0, 7.0], 6.0, NoiseKind::Gaussian, 1),
        t(
            "c",
            ScanPattern::thesis(),
            Ranging::March,
            Height,
            MeanScaled,
            Pose::reference(),
            [18.0, -17.0],
            12.0,
            NoiseKind::Gaussian,
            2,
        ),
        t(
            "d",
            ScanPattern::thesis(),
            Ranging::ExactBilinear,
            Range,
            PlainSum,
            att,
            [4.0, 3.0],
            9.0,
            NoiseKind::Listing,
            1,
        ),
        t(
            "e",
            ScanPattern::erim(),
            Ranging::March,
            Height,
            MeanScaled,
            Pose::reference(),
            [5.0, -4.0],
            12.0,
            NoiseKind::Gaussian,
            1,
        ),
    ]
}

pub(crate) fn estimators_digest(names: &[&str]) -> u64 {
    let mut d = Digest::new("estimators");
    let map = holey();
    for trial in trials() {
        let scan = Scanner::new(trial.pattern.clone(), trial.ranging).prepare(&trial.pose);
        let frames: Vec<Vec<Option<f64>>> = (0..trial.frames)
            .map(|k| {
                let mut m = scan.ranges(&map, trial.pose.position());
                RangeNoise::of_kind(trial.noise).apply(&mut m, 3, k);
                m
            })
            .collect();
        let start = [trial.pose.x_in + trial.offset[0], trial.pose.y_in + trial.offset[1]];
        for name in names {
            let est = EstimatorConfig::parse(name).unwrap().build().unwrap();
            let mut tracker = est.tracker(start, trial.sigma);
            for (k, measured) in frames.iter().enumerate() {
                let c = trial.kind.build(&map, &scan, measured, trial.pose.z_in, trial.policy);
                let tag = format!("{}/{name}/{k}", trial.tag);
                if k == 0 {
                    let input = SearchInput { criterion: &*c, start, sigma_in: trial.sigma, seed: 7 };
                    push_estimate(&mut d, &format!("{tag}/single"), est.estimate(&input));
                }
                let frame = FrameInput { criterion: &*c, motion_in: [0.5 * k as f64, -0.25], seed: 9 + k as u64 };
                push_estimate(&mut d, &format!("{tag}/tracked"), tracker.update(&frame));
            }
        }
    }
    d.finish()
}

fn push_estimate(d: &mut Digest, tag: &str, e: Result<crate::Estimate, crate::EstimatorError>) {
    match e {
        Err(err) => d.push(&format!("{tag}/error/{err}"), &[]),
        Ok(e) => {
            let mut w =
                vec![e.position[0].to_bits(), e.position[1].to_bits(), e.phi.to_bits(), e.evaluations, e.iterations];
            for p in &e.trajectory {
                w.extend([p.position[0].to_bits(), p.position[1].to_bits(), p.phi.to_bits(), p.step_in.to_bits()]);
            }
            d.push(&format!("{tag}/{}", e.status.name()), &w);
        }
    }
}

/// Hashes at a9f8978, before the performance work. ESTIMATES leaves out
/// the covariance (the checks after every search fill it in since the
/// uncertainty work; the search's own results are what is pinned): the same
/// code gives 3729699428122768043 without it (11720101163835549834 with
/// `newton`'s covariance, the only one then).
const RANGES: u64 = 9780832651138055555;
const CRITERIA: u64 = 15727987613268661803;
const ESTIMATES: u64 = 3729699428122768043;

#[test]
fn ranges_are_bit_identical() {
    assert_eq!(ranges_digest(), RANGES, "ranges moved (DIGEST_DUMP=DIR to see which)");
}

#[test]
fn criterion_values_are_bit_identical() {
    assert_eq!(criteria_digest(), CRITERIA, "criterion values moved (DIGEST_DUMP=DIR to see which)");
}

#[test]
fn estimates_are_bit_identical() {
    assert_eq!(estimators_digest(&ESTIMATORS), ESTIMATES, "estimates moved (DIGEST_DUMP=DIR to see which)");
}
