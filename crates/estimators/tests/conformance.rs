//! Every registered estimator through the same cases: it finds the minimum
//! of a quadratic bowl from inside its basin, repeats itself bit for bit for
//! one seed, crosses threads, and rejects bad parameters by name.

mod common;

use common::{distance, Bowl};
use estimators::{all_defaults, registry, Estimate, Estimator, EstimatorConfig, EstimatorError, SearchInput};

/// The bowl's minimum: not on any grid the searches use.
const MIN: [f64; 2] = [3.3, -2.1];
const START: [f64; 2] = [7.0, -5.0];
const SIGMA: f64 = 12.0;

/// How close each estimator must get to the bowl's minimum, inches; `None`
/// for one that is meant to miss (thesis-newton steps the wrong way, see
/// tests/thesis.rs). A new estimator gets 1 in until it is listed here.
fn tolerance(name: &str) -> Option<f64> {
    match name {
        "thesis-newton" => None,
        // Integer steps 12, 6, 3, 1 from an integer offset: the nearest
        // lattice point (3, -2) is 0.32 in away.
        "thesis-grid" => Some(1.0),
        // Real steps down to sigma/8 = 1.5 in.
        "grid" | "expanding-grid" => Some(1.1),
        // A 1 in window grid refined at 0.25 in.
        "exhaustive" => Some(0.2),
        "newton" | "lbfgs" | "gauss-newton" => Some(1e-3),
        "nelder-mead" => Some(0.01),
        "particle-swarm" => Some(0.1),
        "simulated-annealing" => Some(0.3),
        _ => Some(1.0),
    }
}

fn run(estimator: &dyn Estimator, criterion: &Bowl, seed: u64) -> Estimate {
    let input = SearchInput { criterion, start: START, sigma_in: SIGMA, seed };
    estimator.estimate(&input).unwrap_or_else(|e| panic!("{}: {e}", estimator.name()))
}

#[test]
fn every_estimator_finds_the_bowl_minimum_from_inside_its_basin() {
    let mut failures = Vec::new();
    for config in all_defaults() {
        let Some(tol) = tolerance(config.name()) else { continue };
        let bowl = Bowl::at(MIN);
        let e = run(&*config.build().unwrap(), &bowl, 3);
        let d = distance(e.position, MIN);
        if d > tol {
            failures.push(format!(
                "{}: {:?} is {d:.4} in from the minimum (tolerance {tol})",
                config.name(),
                e.position
            ));
        }
        // The reported Phi and evaluation count are the criterion's own.
        assert_eq!(e.phi, bowl.phi(e.position), "{}", config.name());
        assert_eq!(e.evaluations, bowl.evaluations.get(), "{}", config.name());
        assert_eq!(e.trajectory.first().map(|p| p.position), Some(START), "{}", config.name());
        assert_eq!(e.trajectory.last().map(|p| p.position), Some(e.position), "{}", config.name());
        assert!(e.phi <= bowl.phi(START), "{}: ended above the start", config.name());
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn the_thesis_grid_lands_on_the_nearest_integer_lattice_point() {
    let bowl = Bowl::at(MIN);
    let e = run(&*EstimatorConfig::parse("thesis-grid").unwrap().build().unwrap(), &bowl, 0);
    assert_eq!(e.position, [3.0, -2.0]);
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
}

#[test]
fn the_same_seed_gives_the_same_estimate_bit_for_bit() {
    for entry in registry() {
        let estimator = (entry.default)().build().unwrap();
        let a = run(&*estimator, &Bowl::at(MIN), 11);
        let b = run(&*estimator, &Bowl::at(MIN), 11);
        assert!(same_bits(&a, &b), "{}: {a:?}\nvs\n{b:?}", entry.name);
    }
}

#[test]
fn stochastic_estimators_depend_on_the_seed() {
    for name in ["particle-swarm", "simulated-annealing"] {
        let estimator = EstimatorConfig::parse(name).unwrap().build().unwrap();
        let a = run(&*estimator, &Bowl::at(MIN), 1);
        let b = run(&*estimator, &Bowl::at(MIN), 2);
        assert!(!same_bits(&a, &b), "{name}: seeds 1 and 2 gave the same search");
    }
}

fn assert_send_sync<T: Send + Sync + ?Sized>() {}

#[test]
fn estimators_and_configs_cross_threads() {
    assert_send_sync::<Box<dyn Estimator>>();
    assert_send_sync::<EstimatorConfig>();
    assert_send_sync::<estimators::ThesisGrid>();
    assert_send_sync::<estimators::ListingGrid>();
    assert_send_sync::<estimators::Grid>();
    assert_send_sync::<estimators::ExpandingGrid>();
    assert_send_sync::<estimators::ThesisNewton>();
    assert_send_sync::<estimators::Newton>();
    assert_send_sync::<estimators::Exhaustive>();
    assert_send_sync::<estimators::NelderMeadEstimator>();
    assert_send_sync::<estimators::LbfgsEstimator>();
    assert_send_sync::<estimators::GaussNewtonEstimator>();
    assert_send_sync::<estimators::ParticleSwarmEstimator>();
    assert_send_sync::<estimators::SimulatedAnnealingEstimator>();
    // One built estimator used from several threads at once.
    let estimator = EstimatorConfig::parse("nelder-mead").unwrap().build().unwrap();
    let results: Vec<Estimate> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..2).map(|_| s.spawn(|| run(&*estimator, &Bowl::at(MIN), 5))).collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    assert!(same_bits(&results[0], &results[1]));
}

#[test]
fn bad_parameter_values_are_rejected_naming_the_parameter() {
    for entry in registry() {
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
        assert!(!rejected_by_check.is_empty(), "{}: no parameter value rejected by check()", entry.name);
    }
}

#[test]
fn unknown_toml_fields_are_rejected_naming_the_field() {
    for entry in registry() {
        let text = format!("kind = \"{}\"\nstepm = 1", entry.name);
        let table: toml::Table = text.parse().unwrap();
        let e = EstimatorConfig::from_toml_table(&table).unwrap_err().to_string();
        assert!(e.contains("`stepm`") && e.contains(entry.name), "{e}");
        // serde's own path: deny_unknown_fields inside the internally tagged enum.
        let e = toml::from_str::<EstimatorConfig>(&text).unwrap_err().to_string();
        assert!(e.contains("stepm"), "{e}");
        // And the defaults read back through both paths.
        let mut table = entry.defaults();
        table.insert("kind".into(), entry.name.into());
        let config = EstimatorConfig::from_toml_table(&table).unwrap();
        assert_eq!(config, (entry.default)());
        assert_eq!(toml::from_str::<EstimatorConfig>(&toml::to_string(&config).unwrap()).unwrap(), config);
    }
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

#[test]
fn describe_lists_every_name_with_its_defaults() {
    let described = estimators::describe();
    assert_eq!(described.iter().map(|(n, _)| *n).collect::<Vec<_>>(), estimators::names());
    for ((name, text), entry) in described.iter().zip(registry()) {
        assert!(text.starts_with(entry.description), "{name}");
        for key in entry.defaults().keys() {
            assert!(text.contains(&format!("{key}=")), "{name}: {text}");
        }
        assert_eq!(text.contains("(not in all)"), !entry.in_all, "{name}");
    }
}

#[test]
fn every_estimator_locks_in_on_the_smooth_height_criterion_at_the_reference_pose() {
    use estimators::{CriterionKind, DropoutPolicy};
    use terrain_sim::{Pose, Ranging, ScanPattern, Scanner, TerrainSpec};
    let map = TerrainSpec::default().build().unwrap();
    let pose = Pose::reference();
    let scan = Scanner::new(ScanPattern::thesis(), Ranging::ExactBilinear).prepare(&pose);
    let measured = scan.ranges(&map, pose.position());
    let truth = [pose.x_in, pose.y_in];
    let start = [truth[0] + 4.0, truth[1] - 3.0];
    let mut failures = Vec::new();
    for config in all_defaults() {
        if tolerance(config.name()).is_none() {
            continue;
        }
        let criterion = CriterionKind::Height.build(&map, &scan, &measured, pose.z_in, DropoutPolicy::MeanScaled);
        let input = SearchInput { criterion: &*criterion, start, sigma_in: SIGMA, seed: 9 };
        let e = config.build().unwrap().estimate(&input).unwrap();
        assert_eq!(e.evaluations, criterion.evaluations(), "{}", config.name());
        let error = [e.position[0] - truth[0], e.position[1] - truth[1]];
        // SPEC 8's "locked in": within half a cell on each axis.
        if error[0].abs() > 3.0 || error[1].abs() > 3.0 {
            failures.push(format!("{}: error {error:?}", config.name()));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
