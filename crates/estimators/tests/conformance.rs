//! Every registered estimator through the same cases: it finds the minimum
//! of a quadratic bowl from inside its basin, repeats itself bit for bit for
//! one seed (and depends on the seed exactly when it is stochastic), crosses
//! threads, tracks over frames as its searches chained by hand, and rejects
//! bad parameters by name.
//!
//! Each case runs on every entry of [`registry()`], reading what it needs to
//! know about an estimator (stochastic, bowl tolerance, in all) from the
//! entry, so that registering an estimator is all it takes to test it:
//! [`the_suite_runs_every_case_on_exactly_the_registry`] checks that.

mod common;

use common::{distance, Bowl};
use estimators::{
    names, registry, Estimate, Estimator, EstimatorConfig, EstimatorError, FrameInput, RegistryEntry, SearchInput,
};
use std::panic::{catch_unwind, AssertUnwindSafe};

/// The bowl's minimum: not on any grid the searches use.
const MIN: [f64; 2] = [3.3, -2.1];
const START: [f64; 2] = [7.0, -5.0];
const SIGMA: f64 = 12.0;

fn run(estimator: &dyn Estimator, criterion: &Bowl, seed: u64) -> Estimate {
    let input = SearchInput { criterion, start: START, sigma_in: SIGMA, seed };
    estimator.estimate(&input).unwrap_or_else(|e| panic!("{}: {e}", estimator.name()))
}

fn build(entry: &RegistryEntry) -> Box<dyn Estimator> {
    (entry.default)().build().unwrap_or_else(|e| panic!("{}: default does not build: {e}", entry.name))
}

fn same_bits(a: &Estimate, b: &Estimate) -> bool {
    let bits = |p: [f64; 2]| (p[0].to_bits(), p[1].to_bits());
    bits(a.position) == bits(b.position)
        && a.phi.to_bits() == b.phi.to_bits()
        && a.evaluations == b.evaluations
        && a.iterations == b.iterations
        && a.status == b.status
        && a.trajectory.len() == b.trajectory.len()
        && a.trajectory.iter().zip(&b.trajectory).all(|(p, q)| {
            bits(p.position) == bits(q.position)
                && p.phi.to_bits() == q.phi.to_bits()
                && p.step_in.to_bits() == q.step_in.to_bits()
        })
        && a.covariance.map(|c| c.map(|r| r.map(f64::to_bits))) == b.covariance.map(|c| c.map(|r| r.map(f64::to_bits)))
        && checks(a) == checks(b)
}

/// The checks after the search, as text (Debug prints every f64 so that it
/// reads back to the same bits).
fn checks(e: &Estimate) -> String {
    format!(
        "{:?}",
        (e.check_evaluations, e.consistency, e.multimodality, e.suspect, e.degeneracy, e.map_position, e.heading)
    )
}

/// One case of the suite, run on one registry entry; it fails by panicking.
type Case = fn(&RegistryEntry);

/// Runs `case` on every registry entry, in registry order, and fails naming
/// every estimator it failed for. Returns the names it ran.
fn on_every_entry(case: Case) -> Vec<&'static str> {
    let (mut ran, mut failures) = (Vec::new(), Vec::new());
    for entry in registry() {
        if let Err(panic) = catch_unwind(AssertUnwindSafe(|| case(entry))) {
            let message = panic
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| panic.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_default();
            failures.push(format!("{}: {message}", entry.name));
        }
        ran.push(entry.name);
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    ran
}

/// The suite: each `fn case(entry) { ... }` becomes `case::NAME`, a test of
/// the same name running it on every registry entry, and a row of [`CASES`].
macro_rules! cases {
    ($( $(#[doc = $doc:literal])* fn $name:ident($entry:ident) $body:block )+) => {
        mod case {
            use super::*;
            $(
                $(#[doc = $doc])*
                pub fn $name($entry: &RegistryEntry) $body
            )+
        }

        $(
            $(#[doc = $doc])*
            #[test]
            fn $name() {
                assert_eq!(on_every_entry(case::$name), names());
            }
        )+

        /// Every case of the suite, with its name.
        const CASES: &[(&str, Case)] = &[$( (stringify!($name), case::$name as Case), )+];
    };
}

cases! {
    /// From inside the bowl's basin it ends within its `bowl_tolerance_in`
    /// of the minimum (any estimator: the bookkeeping), not above the start
    /// unless it is not meant to find the minimum.
    fn finds_the_bowl_minimum_from_inside_its_basin(entry) {
        let bowl = Bowl::at(MIN);
        let e = run(&*build(entry), &bowl, 3);
        // The reported Phi and evaluation counts are the criterion's own.
        assert_eq!(e.phi, bowl.phi(e.position), "phi");
        assert_eq!(e.evaluations + e.check_evaluations, bowl.evaluations.get(), "evaluations");
        assert_eq!(e.trajectory.first().map(|p| p.position), Some(START), "trajectory start");
        assert_eq!(e.trajectory.last().map(|p| p.position), Some(e.position), "trajectory end");
        if let Some(tol) = entry.bowl_tolerance_in {
            let d = distance(e.position, MIN);
            assert!(d <= tol, "{:?} is {d:.4} in from the minimum (tolerance {tol})", e.position);
            assert!(e.phi <= bowl.phi(START), "ended above the start");
        }
    }

    /// The same seed gives the same estimate, bit for bit.
    fn the_same_seed_gives_the_same_estimate_bit_for_bit(entry) {
        let estimator = build(entry);
        let a = run(&*estimator, &Bowl::at(MIN), 11);
        let b = run(&*estimator, &Bowl::at(MIN), 11);
        assert!(same_bits(&a, &b), "{a:?}\nvs\n{b:?}");
    }

    /// Two seeds give two searches exactly when the entry is stochastic.
    fn the_seed_matters_exactly_when_stochastic(entry) {
        let estimator = build(entry);
        let a = run(&*estimator, &Bowl::at(MIN), 1);
        let b = run(&*estimator, &Bowl::at(MIN), 2);
        assert_eq!(!same_bits(&a, &b), entry.stochastic, "stochastic = {}: seeds 1 and 2", entry.stochastic);
    }

    /// One built estimator serves two threads at once, and its config
    /// crosses threads too.
    fn crosses_threads(entry) {
        let config = (entry.default)();
        let estimator = std::thread::spawn(move || config.build().unwrap()).join().unwrap();
        let results: Vec<Estimate> = std::thread::scope(|s| {
            let handles: Vec<_> = (0..2).map(|_| s.spawn(|| run(&*estimator, &Bowl::at(MIN), 5))).collect();
            handles.into_iter().map(|h| h.join().unwrap()).collect()
        });
        assert!(same_bits(&results[0], &results[1]));
    }

    /// Its default tracker over three frames, with motion, equals its
    /// searches chained by hand, bit for bit; a sequential filter's first
    /// update equals its `estimate()`, and its belief carries over.
    fn the_tracker_equals_the_searches_chained_by_hand(entry) {
        if entry.sequential {
            return sequential_filter_tracks(entry);
        }
        let estimator = build(entry);
        let frames = [(MIN, [0.0, 0.0]), ([4.1, -1.7], [0.75, 0.4]), ([5.2, -1.2], [1.1, -0.5])];
        let mut tracker = estimator.tracker(START, SIGMA);
        assert_eq!(tracker.position(), START);
        let mut position = START;
        for (k, (min, motion_in)) in frames.into_iter().enumerate() {
            let seed = 21 + k as u64;
            let (a, b) = (Bowl::at(min), Bowl::at(min));
            let tracked = tracker.update(&FrameInput { criterion: &a, motion_in, seed }).unwrap();
            let start = [position[0] + motion_in[0], position[1] + motion_in[1]];
            let by_hand = estimator.estimate(&SearchInput { criterion: &b, start, sigma_in: SIGMA, seed }).unwrap();
            assert!(same_bits(&tracked, &by_hand), "frame {k}: {tracked:?}\nvs\n{by_hand:?}");
            assert_eq!(tracked.trajectory.first().map(|p| p.position), Some(start), "frame {k} starts moved");
            position = by_hand.position;
            assert_eq!(tracker.position().map(f64::to_bits), position.map(f64::to_bits), "frame {k}");
        }
    }

    /// Its name is the same everywhere: the built estimator's, the
    /// config's, the serde tag.
    fn is_named_as_registered(entry) {
        let config = (entry.default)();
        assert_eq!(config.name(), entry.name);
        assert_eq!(config.description(), entry.description);
        assert_eq!(build(entry).name(), entry.name);
        let value = toml::Value::try_from(&config).unwrap();
        assert_eq!(value.get("kind").and_then(|k| k.as_str()), Some(entry.name));
        assert_eq!(EstimatorConfig::parse(entry.name).unwrap(), config);
    }

    /// Every numeric parameter rejects -1 or 0 naming itself and the
    /// estimator, and at least one is rejected by `check()`.
    fn rejects_bad_parameter_values_naming_the_parameter(entry) {
        let mut rejected_by_check = Vec::new();
        for (key, value) in entry.defaults() {
            if !(value.is_integer() || value.is_float()) {
                continue;
            }
            for bad in ["-1", "0"] {
                let text = format!("{}:{key}={bad}", entry.name);
                let error = match EstimatorConfig::parse(&text) {
                    Err(e) => e,
                    Ok(config) => match config.build() {
                        Err(e) => {
                            rejected_by_check.push(key.clone());
                            e
                        }
                        Ok(_) => continue,
                    },
                };
                let message = error.to_string();
                assert!(message.contains(&format!("`{key}`")), "`{text}` rejected without naming `{key}`: {message}");
                assert!(message.contains(entry.name), "`{text}`: {message}");
            }
        }
        assert!(!rejected_by_check.is_empty(), "no parameter value rejected by check()");
    }

    /// An unknown TOML field is rejected naming it, through both paths, and
    /// the defaults read back through both.
    fn rejects_unknown_toml_fields_naming_the_field(entry) {
        let text = format!("kind = \"{}\"\nstepm = 1", entry.name);
        let table: toml::Table = text.parse().unwrap();
        let e = EstimatorConfig::from_toml_table(&table).unwrap_err().to_string();
        assert!(e.contains("`stepm`") && e.contains(entry.name), "{e}");
        // serde's own path: deny_unknown_fields inside the internally tagged enum.
        let e = toml::from_str::<EstimatorConfig>(&text).unwrap_err().to_string();
        assert!(e.contains("stepm"), "{e}");
        let mut table = entry.defaults();
        table.insert("kind".into(), entry.name.into());
        let config = EstimatorConfig::from_toml_table(&table).unwrap();
        assert_eq!(config, (entry.default)());
        assert_eq!(toml::from_str::<EstimatorConfig>(&toml::to_string(&config).unwrap()).unwrap(), config);
    }

    /// `describe()` gives its description, every default, and its marks.
    fn is_described_with_its_defaults_and_marks(entry) {
        let described = estimators::describe();
        let (_, text) = described.iter().find(|(n, _)| *n == entry.name).expect("described");
        assert!(text.starts_with(entry.description), "{text}");
        for key in entry.defaults().keys() {
            assert!(text.contains(&format!("{key}=")), "{text}");
        }
        assert_eq!(text.contains("(not in all)"), !entry.in_all, "{text}");
        assert_eq!(text.contains("(stochastic)"), entry.stochastic, "{text}");
        assert_eq!(text.contains("(sequential filter)"), entry.sequential, "{text}");
        assert_eq!(text.contains("(x, y, heading)"), entry.heading, "{text}");
        assert_eq!(text.contains("(x, y: heading held at the INS value)"), !entry.heading, "{text}");
        let all = estimators::all_defaults();
        assert_eq!(all.iter().any(|c| c.name() == entry.name), entry.in_all, "in all_defaults()");
    }

    /// On the smooth height criterion at the reference pose it locks in from
    /// (4, -3) in off, unless it is not meant to find a minimum.
    fn locks_in_on_the_smooth_height_criterion_at_the_reference_pose(entry) {
        use estimators::{CriterionKind, DropoutPolicy};
        use terrain_sim::{Pose, Ranging, ScanPattern, Scanner, TerrainSpec};
        if entry.bowl_tolerance_in.is_none() {
            return;
        }
        let map = TerrainSpec::default().build().unwrap();
        let pose = Pose::reference();
        let scan = Scanner::new(ScanPattern::thesis(), Ranging::ExactBilinear).prepare(&pose);
        let measured = scan.ranges(&map, pose.position());
        let truth = [pose.x_in, pose.y_in];
        let start = [truth[0] + 4.0, truth[1] - 3.0];
        let criterion = CriterionKind::Height.build(&map, &scan, &measured, pose.z_in, DropoutPolicy::MeanScaled);
        let input = SearchInput { criterion: &*criterion, start, sigma_in: SIGMA, seed: 9 };
        let e = build(entry).estimate(&input).unwrap();
        if entry.name == "coarse-to-fine" {
            // It also counts its evaluations of the strided subset's criterion.
            assert!(e.evaluations + e.check_evaluations > criterion.evaluations());
        } else {
            assert_eq!(e.evaluations + e.check_evaluations, criterion.evaluations());
        }
        let error = [e.position[0] - truth[0], e.position[1] - truth[1]];
        // SPEC 8's "locked in": within half a cell on each axis.
        assert!(error[0].abs() <= 3.0 && error[1].abs() <= 3.0, "error {error:?}");
    }
}

/// A sequential filter's tracker: its first update is its `estimate()` bit
/// for bit; it repeats itself bit for bit; over frames whose minimum moves
/// with the motion it follows the minimum, and its covariance shrinks as the
/// frames' information adds up.
fn sequential_filter_tracks(entry: &RegistryEntry) {
    let estimator = build(entry);
    let first = run(&*estimator, &Bowl::at(MIN), 21);
    let motions = [[0.0, 0.0], [0.75, 0.4], [1.1, -0.5]];
    let track = || {
        let mut tracker = estimator.tracker(START, SIGMA);
        let mut min = MIN;
        let mut out = Vec::new();
        for (k, motion_in) in motions.into_iter().enumerate() {
            min = [min[0] + motion_in[0], min[1] + motion_in[1]];
            let bowl = Bowl::at(min);
            let e = tracker.update(&FrameInput { criterion: &bowl, motion_in, seed: 21 + k as u64 }).unwrap();
            assert_eq!(e.evaluations + e.check_evaluations, bowl.evaluations.get(), "frame {k} evaluations");
            assert_eq!(e.phi, bowl.phi(e.position), "frame {k} phi");
            assert_eq!(tracker.position(), e.position, "frame {k} position");
            out.push((e, min));
        }
        out
    };
    let (a, b) = (track(), track());
    assert!(same_bits(&a[0].0, &first), "first update {:?}\nvs estimate {first:?}", a[0].0);
    for (k, ((x, min), (y, _))) in a.iter().zip(&b).enumerate() {
        assert!(same_bits(x, y), "frame {k} repeats");
        let tol = entry.bowl_tolerance_in.unwrap_or(1.0);
        assert!(distance(x.position, *min) <= tol, "frame {k}: {:?} vs {min:?}", x.position);
    }
    let trace = |e: &Estimate| e.covariance.map(|c| c[0][0] + c[1][1]).expect("a filter has a covariance");
    assert!(
        trace(&a[2].0) < 0.6 * trace(&a[0].0),
        "{} after three frames, {} after one",
        trace(&a[2].0),
        trace(&a[0].0)
    );
}

/// Registering is enough: every case of the suite runs on exactly the
/// registered names, in registry order, so an estimator added with its file
/// and one registry line is tested with no other edit.
#[test]
fn the_suite_runs_every_case_on_exactly_the_registry() {
    let registered = names();
    let mut unique = registered.clone();
    unique.sort_unstable();
    unique.dedup();
    assert_eq!(unique.len(), registered.len(), "a name registered twice: {registered:?}");
    assert!(CASES.len() >= 9, "cases: {:?}", CASES.iter().map(|(n, _)| *n).collect::<Vec<_>>());
    for (name, case) in CASES {
        assert_eq!(on_every_entry(*case), registered, "case {name}");
    }
}

#[test]
fn the_thesis_grid_lands_on_the_nearest_integer_lattice_point() {
    // Integer steps 12, 6, 3, 1 from an integer offset: the nearest lattice
    // point (3, -2), 0.32 in from the minimum.
    let bowl = Bowl::at(MIN);
    let e = run(&*EstimatorConfig::parse("thesis-grid").unwrap().build().unwrap(), &bowl, 0);
    assert_eq!(e.position, [3.0, -2.0]);
}

fn assert_send_sync<T: Send + Sync + ?Sized>() {}

#[test]
fn estimators_and_configs_are_send_and_sync() {
    assert_send_sync::<Box<dyn Estimator>>();
    assert_send_sync::<EstimatorConfig>();
    assert_send_sync::<RegistryEntry>();
}

#[test]
fn unknown_estimators_suggest_the_closest_name() {
    match EstimatorConfig::parse("thesis-grd:sigma_scale=1") {
        Err(EstimatorError::UnknownEstimator { name, hint, valid }) => {
            assert_eq!(name, "thesis-grd");
            assert_eq!(hint, ", did you mean `thesis-grid`?");
            assert!(valid.contains("nelder-mead") && valid.contains("listing-grid"));
        }
        other => panic!("{other:?}"),
    }
    let e = EstimatorConfig::parse("nelder_mead").unwrap_err().to_string();
    assert!(e.contains("did you mean `nelder-mead`?"), "{e}");
    let table: toml::Table = "kind = \"gaus-newton\"".parse().unwrap();
    let e = EstimatorConfig::from_toml_table(table).unwrap_err().to_string();
    assert!(e.contains("did you mean `gauss-newton`?"), "{e}");
}

#[test]
fn cli_parameters_reach_the_estimator() {
    let c = EstimatorConfig::parse("particle-swarm:particles=8,max_iters=3").unwrap();
    let e = run(&*c.build().unwrap(), &Bowl::at(MIN), 1);
    // 1 start + 8 initial particles + 8 per iteration.
    assert_eq!(e.evaluations, 1 + 8 + 8 * 3);
    assert_eq!(e.iterations, 3);
    let c = EstimatorConfig::parse("lbfgs:line_search=hager-zhang").unwrap();
    assert_eq!(
        c,
        EstimatorConfig::Lbfgs(estimators::LbfgsParams {
            line_search: estimators::LineSearchKind::HagerZhang,
            ..Default::default()
        })
    );
}
