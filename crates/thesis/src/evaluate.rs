//! Evaluating claims: selecting trials (`trials.csv`) or walker runs
//! (`runs.csv`), computing each claim's metric with a 95% interval, and the
//! verdict ([`crate::verdict`]).

use crate::results::ClaimResult;
use crate::schema::{Band, ClaimConfig, ClaimRole, Metric, PoseSelect};
use crate::verdict::{interval_verdict, pose_bootstrap, Verdict};
use experiment_runner::kinds::lockin::TrialRow;
use experiment_runner::kinds::mapping::RunRow;
use experiment_runner::mix_seed;
use experiment_runner::sinks::stats::{mean_t, quantile, wilson};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::collections::BTreeMap;

/// Bootstrap resamples.
pub(crate) const RESAMPLES: usize = 2000;

fn expected_text(c: &ClaimConfig) -> String {
    let f = |v: f64| if c.metric.is_rate() { format!("{:.0}%", 100.0 * v) } else { format!("{v}{}", c.metric.unit()) };
    match (c.expect_min, c.expect_max) {
        (Some(a), Some(b)) => format!("{} to {}", f(a), f(b)),
        (Some(a), None) => format!("at least {}", f(a)),
        (None, Some(b)) => format!("at most {}", f(b)),
        (None, None) => String::new(),
    }
}

/// What a claim measured: the figure, the interval that decides the
/// verdict and the intervals shown beside it.
#[derive(Debug, Clone)]
pub(crate) struct Figures {
    /// The figure.
    pub value: f64,
    /// The deciding interval (NaN ends: none; the point figure decides).
    pub ci: (f64, f64),
    /// Trials (lock-in) or poses (mapping).
    pub n: u64,
    /// Distinct poses among the selected trials or runs.
    pub poses: u64,
    /// Rates: the trials that count.
    pub hits: Option<u64>,
    /// Rates: Wilson's interval.
    pub wilson: Option<(f64, f64)>,
    /// Rates: the pose-clustered bootstrap interval.
    pub clustered: Option<(f64, f64)>,
    /// Which interval decided the verdict, in words.
    pub decided_by: String,
}

impl Figures {
    fn none() -> Figures {
        Figures {
            value: f64::NAN,
            ci: (f64::NAN, f64::NAN),
            n: 0,
            poses: 0,
            hits: None,
            wilson: None,
            clustered: None,
            decided_by: String::new(),
        }
    }
}

/// The verdict of figures against a claim's range: the interval decides;
/// without one (a single pose of a mapping experiment) the point figure.
pub(crate) fn own_verdict(c: &ClaimConfig, f: &Figures) -> Verdict {
    if f.n == 0 || f.value.is_nan() {
        return Verdict::NoData;
    }
    let (lo, hi) = if f.ci.0.is_nan() || f.ci.1.is_nan() { (f.value, f.value) } else { f.ci };
    interval_verdict(lo, hi, c.expect_min, c.expect_max)
}

/// Whether a row whose pose belongs to `pose_set` is selected: `reference`
/// rows are those labelled so (the reference pose of a sweep, or a mapping
/// experiment's own `pose`), `sampled` every other.
fn poses_ok(sel: PoseSelect, pose_set: &str) -> bool {
    match sel {
        PoseSelect::All => true,
        PoseSelect::Sampled => pose_set != "reference",
        PoseSelect::Reference => pose_set == "reference",
    }
}

fn selection_text(c: &ClaimConfig, scans: u32) -> String {
    let mut parts = Vec::new();
    if let Some(e) = &c.estimator {
        parts.push(e.clone());
    }
    match (c.sigma_in, c.versus_sigma_in) {
        (Some(s), Some(v)) => parts.push(format!("sigma {s} over sigma {v}")),
        (Some(s), None) => parts.push(format!("sigma {s}")),
        _ => {}
    }
    if let Some(o) = c.offset_xy_in {
        parts.push(format!("offset ({}, {})", o[0], o[1]));
    }
    match (c.offset_min_in, c.offset_max_in) {
        (Some(a), Some(b)) => parts.push(format!("|offset| {a}-{b} in")),
        (Some(a), None) => parts.push(format!("|offset| >= {a} in")),
        (None, Some(b)) => parts.push(format!("|offset| <= {b} in")),
        _ => {}
    }
    let r = match c.band {
        Band::Norm => "|offset|/sigma",
        Band::PerAxis => "max(|dx|, |dy|)/sigma",
    };
    match (c.ratio_min, c.ratio_max) {
        (Some(a), Some(b)) => parts.push(format!("{r} {a}-{b}")),
        (Some(a), None) => parts.push(format!("{r} >= {a}")),
        (None, Some(b)) => parts.push(format!("{r} <= {b}")),
        _ => {}
    }
    if let Some(cell) = &c.cell {
        parts.push(format!("cell {cell}"));
    }
    parts.push(format!("after scan {}", c.scan.unwrap_or(scans)));
    parts.push(match c.poses {
        PoseSelect::All => "all poses".into(),
        PoseSelect::Sampled => "sampled poses".into(),
        PoseSelect::Reference => "reference pose".into(),
    });
    parts.join(", ")
}

fn result(c: &ClaimConfig, experiment: &str, scans: u32, f: Figures) -> ClaimResult {
    let verdict = own_verdict(c, &f).name().to_string();
    ClaimResult {
        id: c.id.clone(),
        experiment: experiment.to_string(),
        text: c.text.clone(),
        thesis: c.thesis.clone(),
        role: match c.role {
            ClaimRole::Thesis => "thesis".into(),
            ClaimRole::Explanation => "explanation".into(),
        },
        metric: c.metric.name().into(),
        selection: selection_text(c, scans),
        expected: expected_text(c),
        expect_min: c.expect_min,
        expect_max: c.expect_max,
        value: f.value,
        lo: f.ci.0,
        hi: f.ci.1,
        n: f.n,
        poses: f.poses,
        hits: f.hits,
        wilson_lo: f.wilson.map(|w| w.0),
        wilson_hi: f.wilson.map(|w| w.1),
        clustered_lo: f.clustered.map(|w| w.0),
        clustered_hi: f.clustered.map(|w| w.1),
        decided_by: f.decided_by,
        within_tolerance: 0,
        rate: c.metric.is_rate(),
        own_verdict: verdict.clone(),
        verdict,
        explanation: c.explanation.clone(),
        explained_by: c.explained_by.clone(),
    }
}

/// The rate `hits / n` of trials grouped by pose (`(hits, trials)` per
/// pose), with Wilson's and the pose-clustered interval; the clustered one
/// decides, unless there are too few poses for it or it is narrower than
/// Wilson's (no variation between poses, where resampling poses is
/// degenerate).
pub(crate) fn rate_figures(per_pose: &[(u64, u64)], seed: u64) -> Figures {
    let hits: u64 = per_pose.iter().map(|p| p.0).sum();
    let n: u64 = per_pose.iter().map(|p| p.1).sum();
    let poses = per_pose.iter().filter(|p| p.1 > 0).count() as u64;
    let value = if n == 0 { f64::NAN } else { hits as f64 / n as f64 };
    let w = wilson(hits, n);
    let clustered = pose_bootstrap(per_pose, seed, RESAMPLES);
    let (ci, decided_by) = match clustered {
        Some(cl) if cl.1 - cl.0 >= w.1 - w.0 => (cl, format!("pose-clustered bootstrap ({poses} poses)")),
        Some(_) => (w, format!("Wilson (the pose-clustered interval over {poses} poses is narrower)")),
        None => (w, format!("Wilson ({poses} pose{})", if poses == 1 { "" } else { "s" })),
    };
    Figures { value, ci, n, poses, hits: Some(hits), wilson: Some(w), clustered, decided_by }
}

/// The ratio of two lock-in rates, `a` over `b`, each given as 0/1
/// outcomes per pose, with a percentile-bootstrap interval: over poses
/// (both selections resampled with the same draw of poses, since they share
/// them) when at least [`crate::verdict::MIN_CLUSTERS`] poses have trials in
/// both, otherwise over trials within each selection.
pub(crate) fn rate_ratio_figures(
    a: &BTreeMap<String, Vec<f64>>,
    b: &BTreeMap<String, Vec<f64>>,
    n: u64,
    poses: u64,
    seed: u64,
) -> Figures {
    let pooled = |m: &BTreeMap<String, Vec<f64>>| m.values().flatten().copied().collect::<Vec<f64>>();
    let (pa, pb) = (pooled(a), pooled(b));
    let mean = |v: &[f64]| if v.is_empty() { f64::NAN } else { v.iter().sum::<f64>() / v.len() as f64 };
    let ratio = |ra: f64, rb: f64| if rb > 0.0 { ra / rb } else { f64::NAN };
    let value = ratio(mean(&pa), mean(&pb));
    // A resample without a lock-in in the denominator is an unbounded ratio.
    let resampled = |ra: f64, rb: f64| if rb > 0.0 { ra / rb } else { f64::INFINITY };
    let shared: Vec<(&Vec<f64>, &Vec<f64>)> = a.iter().filter_map(|(k, va)| b.get(k).map(|vb| (va, vb))).collect();
    let (ci, decided_by) = if shared.len() >= crate::verdict::MIN_CLUSTERS {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut stats = Vec::with_capacity(RESAMPLES);
        for _ in 0..RESAMPLES {
            let (mut ha, mut na, mut hb, mut nb) = (0.0, 0.0, 0.0, 0.0);
            for _ in 0..shared.len() {
                let (va, vb) = shared[rng.random_range(0..shared.len())];
                ha += va.iter().sum::<f64>();
                na += va.len() as f64;
                hb += vb.iter().sum::<f64>();
                nb += vb.len() as f64;
            }
            stats.push(resampled(ha / na, hb / nb));
        }
        (
            (quantile(&stats, 0.025), quantile(&stats, 0.975)),
            format!("pose-clustered bootstrap ({} poses)", shared.len()),
        )
    } else if pa.is_empty() || pb.is_empty() {
        ((f64::NAN, f64::NAN), String::new())
    } else {
        let mut ci = bootstrap(&[pa, pb], seed, |g| resampled(mean(&g[0]), mean(&g[1])));
        if ci.1.is_nan() {
            ci.1 = f64::INFINITY; // interpolated between unbounded resamples
        }
        (ci, "percentile bootstrap over trials (each rate resampled apart)".into())
    };
    Figures { value, ci, n, poses, decided_by, ..Figures::none() }
}

/// A claim's seed offset, from its id (mixed with the experiment's seed).
fn seed_of(id: &str) -> u64 {
    id.bytes().fold(0x5eed_u64, |h, b| mix_seed(h, u64::from(b)))
}

/// Percentile bootstrap 95% interval of `stat` over resamples of `groups`
/// (each group resampled with replacement within itself).
fn bootstrap(groups: &[Vec<f64>], seed: u64, stat: impl Fn(&[Vec<f64>]) -> f64) -> (f64, f64) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut stats = Vec::with_capacity(RESAMPLES);
    let mut resample: Vec<Vec<f64>> = groups.iter().map(|g| Vec::with_capacity(g.len())).collect();
    for _ in 0..RESAMPLES {
        for (g, out) in groups.iter().zip(resample.iter_mut()) {
            out.clear();
            for _ in 0..g.len() {
                out.push(g[rng.random_range(0..g.len())]);
            }
        }
        stats.push(stat(&resample));
    }
    (quantile(&stats, 0.025), quantile(&stats, 0.975))
}

/// The offset at which the lock-in rate first falls below 50%, going
/// outward, interpolated linearly between offsets; the smallest offset when
/// it starts below, the largest when it never falls below. `groups` are the
/// 0/1 outcomes per offset, `offsets` ascending.
pub fn radius50(offsets: &[f64], groups: &[Vec<f64>]) -> f64 {
    let rates: Vec<f64> =
        groups.iter().map(|g| if g.is_empty() { f64::NAN } else { g.iter().sum::<f64>() / g.len() as f64 }).collect();
    if rates.is_empty() {
        return f64::NAN;
    }
    if rates[0] < 0.5 {
        return offsets[0];
    }
    for i in 1..rates.len() {
        if rates[i] < 0.5 {
            let (r0, r1) = (rates[i - 1], rates[i]);
            let t = (r0 - 0.5) / (r0 - r1);
            return offsets[i - 1] + t * (offsets[i] - offsets[i - 1]);
        }
    }
    offsets[offsets.len() - 1]
}

/// Evaluates a lock-in experiment's claims over its trials.
/// `seed` is the experiment's seed: the pose-clustered bootstrap of each
/// claim draws from a seed derived from it and the claim id.
/// `tolerance_in` is the experiment's lock-in tolerance on each axis: a
/// lock-rate claim leaves out the trials that start within it (they are
/// locked in before any search) and reports their count apart.
pub fn evaluate_lockin(
    claims: &[ClaimConfig],
    rows: &[TrialRow],
    experiment: &str,
    scans: u32,
    seed: u64,
    tolerance_in: f64,
) -> Vec<ClaimResult> {
    claims
        .iter()
        .map(|c| {
            let k = c.scan.unwrap_or(scans) as usize;
            let select = |sigma_in: Option<f64>| -> Vec<&TrialRow> {
                rows.iter()
                    .filter(|r| {
                        let (off, sigma) = (r.offset_in, r.sigma_in);
                        let ratio = match c.band {
                            Band::Norm => off,
                            Band::PerAxis => r.offset_dx_in.abs().max(r.offset_dy_in.abs()),
                        } / sigma;
                        c.estimator.as_ref().is_none_or(|e| &r.estimator == e)
                            && sigma_in.is_none_or(|s| (sigma - s).abs() < 1e-9)
                            && c.offset_min_in.is_none_or(|m| off >= m - 1e-9)
                            && c.offset_max_in.is_none_or(|m| off <= m + 1e-9)
                            && c.ratio_min.is_none_or(|m| ratio >= m - 1e-9)
                            && c.ratio_max.is_none_or(|m| ratio <= m + 1e-9)
                            && c.offset_xy_in.is_none_or(|o| {
                                (r.offset_dx_in - o[0]).abs() < 1e-9 && (r.offset_dy_in - o[1]).abs() < 1e-9
                            })
                            && poses_ok(c.poses, &r.pose_set)
                    })
                    .collect()
            };
            let mut sel = select(c.sigma_in);
            let mut versus = if c.metric == Metric::RateRatio { select(c.versus_sigma_in) } else { Vec::new() };
            // Starts already within the tolerance on both axes count as
            // locked in before any search: lock-in rates leave them out.
            let at_start = |r: &TrialRow| {
                r.offset_dx_in.abs() <= tolerance_in + 1e-9 && r.offset_dy_in.abs() <= tolerance_in + 1e-9
            };
            let within_tolerance = if matches!(c.metric, Metric::LockRate | Metric::RateRatio) {
                let k = sel.iter().chain(&versus).filter(|r| at_start(r)).count() as u64;
                sel.retain(|r| !at_start(r));
                versus.retain(|r| !at_start(r));
                k
            } else {
                0
            };
            let locked = |r: &TrialRow| r.locked_after(k);
            let error = |r: &TrialRow| r.error_after(k);
            let n = (sel.len() + versus.len()) as u64;
            let claim_seed = mix_seed(seed, seed_of(&c.id));
            let pose_of = |r: &TrialRow| format!("{}/{}/{}", r.terrain, r.pose_set, r.pose);
            let poses =
                sel.iter().chain(&versus).map(|r| pose_of(r)).collect::<std::collections::BTreeSet<_>>().len() as u64;
            let bootstrap_figures = |value: f64, ci: (f64, f64)| Figures {
                value,
                ci,
                n,
                poses,
                decided_by: "percentile bootstrap over trials".into(),
                ..Figures::none()
            };
            let figures = match c.metric {
                Metric::LockRate | Metric::StayRate => {
                    let mut per_pose: BTreeMap<String, (u64, u64)> = BTreeMap::new();
                    for r in &sel {
                        let hit = match c.metric {
                            Metric::LockRate => locked(r),
                            _ => (r.est_x_in - r.ins_x_in).abs() < 1e-9 && (r.est_y_in - r.ins_y_in).abs() < 1e-9,
                        };
                        let e = per_pose.entry(pose_of(r)).or_default();
                        e.0 += u64::from(hit);
                        e.1 += 1;
                    }
                    let per_pose: Vec<(u64, u64)> = per_pose.into_values().collect();
                    rate_figures(&per_pose, claim_seed)
                }
                Metric::MedianError => {
                    let e: Vec<f64> = sel.iter().map(|r| error(r)).collect();
                    let ci = if e.is_empty() {
                        (f64::NAN, f64::NAN)
                    } else {
                        bootstrap(std::slice::from_ref(&e), claim_seed, |g| quantile(&g[0], 0.5))
                    };
                    bootstrap_figures(quantile(&e, 0.5), ci)
                }
                Metric::Radius50 => {
                    let mut by: BTreeMap<String, (f64, Vec<f64>)> = BTreeMap::new();
                    for r in &sel {
                        let o = r.offset_in;
                        by.entry(format!("{o:020.9}")).or_insert_with(|| (o, Vec::new())).1.push(if locked(r) {
                            1.0
                        } else {
                            0.0
                        });
                    }
                    let offsets: Vec<f64> = by.values().map(|v| v.0).collect();
                    let groups: Vec<Vec<f64>> = by.into_values().map(|v| v.1).collect();
                    let v = radius50(&offsets, &groups);
                    let ci = if groups.is_empty() {
                        (f64::NAN, f64::NAN)
                    } else {
                        bootstrap(&groups, claim_seed, |g| radius50(&offsets, g))
                    };
                    bootstrap_figures(v, ci)
                }
                Metric::RateRatio => {
                    let outcomes = |s: &[&TrialRow]| -> BTreeMap<String, Vec<f64>> {
                        let mut by: BTreeMap<String, Vec<f64>> = BTreeMap::new();
                        for r in s {
                            by.entry(pose_of(r)).or_default().push(if locked(r) { 1.0 } else { 0.0 });
                        }
                        by
                    };
                    let (a, b) = (outcomes(&sel), outcomes(&versus));
                    rate_ratio_figures(&a, &b, n, poses, claim_seed)
                }
                _ => Figures::none(),
            };
            let mut out = result(c, experiment, scans, figures);
            out.within_tolerance = within_tolerance;
            out
        })
        .collect()
}

/// Evaluates a mapping experiment's claims over its runs; `cells` are the
/// tracked cells' labels (`beam61`), in the order of the rows' cell errors.
pub fn evaluate_mapping(
    claims: &[ClaimConfig],
    runs: &[RunRow],
    cells: &[String],
    experiment: &str,
    scans: u32,
) -> Vec<ClaimResult> {
    // The mean over cells sums them in the order of their column names, as
    // `runs.csv`'s columns were once read.
    let mut by_name: Vec<(usize, String)> =
        cells.iter().enumerate().map(|(i, c)| (i, format!("error_{}_in", c.replace(':', "_")))).collect();
    by_name.sort_by(|a, b| a.1.cmp(&b.1));
    let cell_error = |r: &RunRow, i: usize| r.cells.get(i).copied().flatten().unwrap_or(f64::NAN);
    claims
        .iter()
        .map(|c| {
            let k = c.scan.unwrap_or(scans) as usize;
            let sel: Vec<&RunRow> = runs.iter().filter(|r| r.scan == k && poses_ok(c.poses, &r.pose_set)).collect();
            let cell_index = c.cell.as_deref().and_then(|spec| {
                let label = elevation_map::TrackedCell::parse(spec).map(|t| t.to_string()).unwrap_or_default();
                cells.iter().position(|l| *l == label)
            });
            let values: Vec<(String, f64)> = sel
                .iter()
                .map(|r| {
                    let v = match c.metric {
                        Metric::CellError => cell_index.map_or(f64::NAN, |i| cell_error(r, i)),
                        Metric::CellAbsError => cell_index.map_or(f64::NAN, |i| cell_error(r, i).abs()),
                        Metric::MeanAbsCellError => {
                            let v: Vec<f64> = by_name
                                .iter()
                                .map(|(i, _)| cell_error(r, *i).abs())
                                .filter(|v| v.is_finite())
                                .collect();
                            if v.is_empty() {
                                f64::NAN
                            } else {
                                v.iter().sum::<f64>() / v.len() as f64
                            }
                        }
                        Metric::RawSd => r.raw_sd_in,
                        Metric::MapBias => r.map_bias_in,
                        Metric::MapRms => r.map_rms_in,
                        Metric::PositionError => r.position_error_in,
                        _ => f64::NAN,
                    };
                    (format!("{}/{}", r.pose_set, r.pose_index), v)
                })
                .filter(|(_, v)| v.is_finite())
                .collect();
            // Runs at one pose share its terrain: average them, then the
            // interval over poses (the independent units).
            let mut by_pose: BTreeMap<String, Vec<f64>> = BTreeMap::new();
            for (p, v) in values {
                by_pose.entry(p).or_default().push(v);
            }
            let pose_means: Vec<f64> = by_pose.values().map(|v| v.iter().sum::<f64>() / v.len() as f64).collect();
            let (v, ci) = mean_t(&pose_means);
            let k = pose_means.len() as u64;
            let decided_by = if ci.0.is_nan() {
                format!("the point figure ({k} pose{}: no interval)", if k == 1 { "" } else { "s" })
            } else {
                format!("Student t over {k} poses")
            };
            result(c, experiment, scans, Figures { value: v, ci, n: k, poses: k, decided_by, ..Figures::none() })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use experiment_runner::kinds::lockin::ScanRow;

    /// A one-scan trial at sampled pose `pose` from offset `(dx, dy)`.
    fn trial(pose: usize, (dx, dy): (f64, f64), locked: bool) -> TrialRow {
        TrialRow {
            pose,
            pose_set: "sampled".into(),
            sigma_in: 12.0,
            offset_in: dx.hypot(dy),
            offset_dx_in: dx,
            offset_dy_in: dy,
            estimator: "thesis-grid".into(),
            per_scan: vec![ScanRow { scan: 1, locked_in: locked, ..ScanRow::default() }],
            ..TrialRow::default()
        }
    }

    fn claim(toml: &str) -> ClaimConfig {
        toml::from_str(&format!("id = \"c\"\ntext = \"t\"\nthesis = \"t\"\nmetric = \"lock-rate\"\n{toml}")).unwrap()
    }

    #[test]
    fn starts_within_the_tolerance_are_left_out_of_lock_in_rates() {
        let mut rows = Vec::new();
        for p in 0..6 {
            rows.push(trial(p, (0.0, 0.0), true));
            rows.push(trial(p, (3.0, -3.0), true));
            rows.push(trial(p, (10.0, 0.0), p % 2 == 0));
        }
        let c = claim("expect_min = 0.8");
        let r = &evaluate_lockin(&[c], &rows, "e", 1, 1, 3.0)[0];
        assert_eq!((r.n, r.within_tolerance, r.hits), (6, 12, Some(3)));
        assert_eq!(r.value, 0.5);
        assert_eq!(r.poses, 6);
        assert!(r.decided_by.starts_with("pose-clustered"), "{}", r.decided_by);
        // With a tolerance of 1 in only the zero offsets are left out.
        let r = &evaluate_lockin(&[claim("expect_min = 0.8")], &rows, "e", 1, 1, 1.0)[0];
        assert_eq!((r.n, r.within_tolerance), (12, 6));
    }

    fn ratio_claim(toml: &str) -> ClaimConfig {
        toml::from_str(&format!(
            "id = \"r\"\ntext = \"t\"\nthesis = \"t\"\nmetric = \"rate-ratio\"\nsigma_in = 12\nversus_sigma_in = 6\n{toml}"
        ))
        .unwrap()
    }

    #[test]
    fn a_rate_ratio_divides_the_two_sigmas_rates_and_its_interval_decides() {
        // One pose: sigma 12 locks 160 of 200, sigma 6 locks 80 of 200: ratio 2.
        let mut rows = Vec::new();
        for i in 0..200 {
            rows.push(trial(0, (10.0, 0.0), i < 160));
            let mut r = trial(0, (10.0, 0.0), i < 80);
            r.sigma_in = 6.0;
            rows.push(r);
        }
        let within = |lo: f64, hi: f64| ratio_claim(&format!("expect_min = {lo}\nexpect_max = {hi}"));
        let r = &evaluate_lockin(&[within(1.5, 3.0)], &rows, "e", 1, 1, 3.0)[0];
        assert_eq!(r.value, 2.0);
        assert_eq!(r.n, 400);
        assert!(r.lo < 2.0 && r.hi > 2.0 && r.lo > 1.6 && r.hi < 2.6, "[{}, {}]", r.lo, r.hi);
        assert!(r.decided_by.starts_with("percentile bootstrap over trials"), "{}", r.decided_by);
        assert_eq!(r.verdict, "reproduced");
        assert_eq!(r.figure(), format!("2.00 [{:.2}, {:.2}]", r.lo, r.hi), "a ratio has no unit");
        // The same data against a ratio of about 1 (a limit that does not depend on sigma).
        let r = &evaluate_lockin(&[within(0.67, 1.5)], &rows, "e", 1, 1, 3.0)[0];
        assert_eq!(r.verdict, "contradicted");
        // Over six poses the poses are resampled, both rates together; the
        // interval is seeded: the same twice.
        let many: Vec<TrialRow> =
            rows.iter().enumerate().map(|(i, r)| TrialRow { pose: (i / 2) % 6, ..r.clone() }).collect();
        let a = &evaluate_lockin(&[within(1.5, 3.0)], &many, "e", 1, 7, 3.0)[0];
        let b = &evaluate_lockin(&[within(1.5, 3.0)], &many, "e", 1, 7, 3.0)[0];
        assert!(a.decided_by.starts_with("pose-clustered"), "{}", a.decided_by);
        assert_eq!((a.lo, a.hi), (b.lo, b.hi));
    }

    #[test]
    fn a_rate_ratio_needs_both_sigmas() {
        let mut c = ratio_claim("expect_min = 1");
        assert!(c.validate(true, 1).is_ok());
        c.versus_sigma_in = None;
        assert!(c.validate(true, 1).unwrap_err().to_string().contains("versus_sigma_in"));
        c.versus_sigma_in = Some(12.0);
        assert!(c.validate(true, 1).unwrap_err().to_string().contains("would be 1"));
        let lock = claim("expect_min = 1\nversus_sigma_in = 6");
        assert!(lock.validate(true, 1).unwrap_err().to_string().contains("only to the rate-ratio"));
    }

    #[test]
    fn an_explanation_whose_check_fails_turns_its_claim_from_explained_to_contradicted() {
        let rows: Vec<TrialRow> = (0..24).map(|i| trial(i % 6, (10.0, 0.0), true)).collect();
        let thesis = claim("expect_max = 0.2\nexplained_by = [\"x\"]");
        let run = |explanation: &str| {
            let x: ClaimConfig = toml::from_str(&format!(
                "id = \"x\"\nrole = \"explanation\"\ntext = \"t\"\nthesis = \"t\"\nmetric = \"lock-rate\"\n{explanation}"
            ))
            .unwrap();
            let mut r = evaluate_lockin(&[thesis.clone(), x], &rows, "e", 1, 1, 3.0);
            crate::explain::resolve(&mut r).unwrap();
            (r[0].verdict.clone(), r[1].verdict.clone())
        };
        assert_eq!(run("expect_min = 0.8"), ("explained".to_string(), "reproduced".to_string()));
        assert_eq!(run("expect_max = 0.5"), ("contradicted".to_string(), "contradicted".to_string()));
    }

    #[test]
    fn per_axis_bands_follow_the_thesis() {
        // (21, 19) at sigma 12: 2.36 sigma by the norm, 1.75 per axis.
        let rows = vec![trial(0, (21.0, 19.0), false)];
        let norm = claim("ratio_max = 2\nexpect_min = 0.8");
        let axis = claim("ratio_max = 2\nband = \"per-axis\"\nexpect_min = 0.8");
        let r = evaluate_lockin(&[norm, axis], &rows, "e", 1, 1, 3.0);
        assert_eq!((r[0].n, r[1].n), (0, 1));
        assert!(r[1].selection.contains("max(|dx|, |dy|)/sigma <= 2"), "{}", r[1].selection);
    }

    #[test]
    fn radius_interpolates_the_first_crossing() {
        let g = |k: usize, n: usize| (0..n).map(|i| if i < k { 1.0 } else { 0.0 }).collect::<Vec<f64>>();
        assert_eq!(radius50(&[5.0, 10.0, 15.0], &[g(4, 4), g(3, 4), g(1, 4)]), 10.0 + 5.0 * (0.25 / 0.5));
        assert_eq!(radius50(&[5.0, 10.0], &[g(0, 4), g(4, 4)]), 5.0);
        assert_eq!(radius50(&[5.0, 10.0], &[g(4, 4), g(4, 4)]), 10.0);
    }
}
