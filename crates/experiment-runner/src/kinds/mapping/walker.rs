//! The walker of a mapping experiment (and of `driftlock map`): set up from
//! the spec, optionally correcting its pose with a tracker before each
//! fusion, and its runs (the first pose, then the sampled or listed ones,
//! each repeated).

use super::spec::{CorrectionSpec, MappingSpec};
use crate::seeds::mix_seed;
use crate::world::{map_params, walker_config};
use anyhow::{anyhow, bail, Context, Result};
use elevation_map::{
    run_walker, try_run_walker_with, TrackedCell, UnmodelledVariance, VarianceModel, WalkerConfig, WalkerResult,
};
use estimators::{Estimator, FrameInput};
use terrain_sim::{Pose, RangeNoise, Scanner, Terrain};

/// The estimator that corrects a walker's pose before each fusion.
pub struct Correction {
    /// What the experiment asked for.
    pub spec: CorrectionSpec,
    /// The built estimator.
    pub estimator: Box<dyn Estimator>,
}

/// A walker, fully built.
pub struct MappingSetup {
    /// The terrain scanned (and the pre-stored map a correction matches against).
    pub truth: Terrain,
    /// The walker of the first run.
    pub walker: WalkerConfig,
    /// Pose correction before fusion, if any.
    pub correction: Option<Correction>,
    /// The variance model.
    pub variance: VarianceModel,
    /// The gate in sigmas (`None` = off).
    pub gate: Option<f64>,
    /// The first run's unmodelled-variance term.
    pub unmodelled: UnmodelledVariance,
}

impl MappingSetup {
    /// A walker from its parts, checked.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        truth: Terrain,
        scanner: &Scanner,
        noise: RangeNoise,
        pose: Pose,
        scans: usize,
        variance: VarianceModel,
        gate: Option<f64>,
        unmodelled: UnmodelledVariance,
        cells: &[TrackedCell],
        seed: u64,
    ) -> Result<Self> {
        // The `floor` term needs the ranging's quantum; without it the quantum changes nothing.
        let map = map_params(variance, gate)?.unmodelled(unmodelled).range_quantum_in(scanner.ranging.quantum_in());
        let gate = map.check_ref().map_err(|e| anyhow!("{e}"))?.gate_sigma();
        let walker = walker_config(scanner, noise, pose, scans, map, cells, seed)?;
        Ok(MappingSetup { truth, walker, correction: None, variance, gate, unmodelled })
    }

    /// A mapping experiment's walker; the tracked cells and the pose are
    /// checked against the terrain (a one-scan dry run) before anything is written.
    pub fn from_spec(c: &MappingSpec) -> Result<Self> {
        let truth = c.terrain.value.build()?;
        let scanner = c.world.scanner();
        let mut setup = MappingSetup::new(
            truth,
            &scanner,
            c.world.noise(),
            c.pose,
            c.scans as usize,
            c.variance,
            c.gate,
            c.unmodelled[0],
            &c.tracked(),
            c.header.seed,
        )?;
        setup.walker.step_in = c.step_in;
        setup.walker.ins_offset_in = c.ins_offset_in;
        if let Some(k) = &c.correction {
            let estimator = k.estimator.build().map_err(|e| anyhow!("`correction.estimator`: {e}"))?;
            setup.correction = Some(Correction { spec: k.clone(), estimator });
        }
        setup.check_first_scan()?;
        Ok(setup)
    }

    /// A one-scan dry run: the tracked cells and the pose must suit the
    /// terrain, and some measurement must land on the map from the believed
    /// pose (else every map value would be missing: an INS offset or a
    /// pose that puts it off the map is refused before anything runs).
    pub fn check_first_scan(&self) -> Result<()> {
        let dry = WalkerConfig { scans: 1, ..self.walker.clone() };
        let p = self.walker.true_pose;
        let r = self.run_walker(&dry).with_context(|| format!("pose ({}, {}, {})", p.x_in, p.y_in, p.z_in))?;
        if r.map_error.count == 0 {
            let (t, o) = (self.walker.true_pose, self.walker.ins_offset_in);
            let (x0, x1, y0, y1) = self.truth.extent_in();
            bail!(
                "no measurement of the first scan lands on the map (x {x0}..{x1}, y {y0}..{y1} in) from the believed pose ({}, {}) = the true pose ({}, {}, {}) plus the INS offset ({}, {}): every map value would be missing",
                t.x_in + o[0],
                t.y_in + o[1],
                t.x_in,
                t.y_in,
                t.z_in,
                o[0],
                o[1]
            );
        }
        Ok(())
    }

    /// Runs the first run's walker.
    pub fn run(&self) -> Result<WalkerResult> {
        self.run_walker(&self.walker)
    }

    /// Runs this setup's walker from another true pose with another seed
    /// and the given unmodelled-variance term.
    pub fn run_at(&self, pose: Pose, seed: u64, unmodelled: UnmodelledVariance) -> Result<WalkerResult> {
        let map = self.walker.map.unmodelled(unmodelled);
        let walker = WalkerConfig { true_pose: pose, seed, map, ..self.walker.clone() };
        self.run_walker(&walker)
    }

    /// Believing the INS pose, or the correction's estimate: a tracker
    /// started at the first INS position, each frame's motion the true step
    /// per scan, frame k's seed `mix_seed(walker seed, k)`.
    fn run_walker(&self, walker: &WalkerConfig) -> Result<WalkerResult> {
        let result = match &self.correction {
            None => run_walker(walker, &self.truth),
            Some(corr) => {
                let mut tracker = None;
                let step = walker.step_in;
                let seed = walker.seed;
                try_run_walker_with(walker, &self.truth, |ctx| {
                    let tracker = tracker.get_or_insert_with(|| {
                        corr.estimator.tracker([ctx.ins_pose.x_in, ctx.ins_pose.y_in], corr.spec.sigma_in)
                    });
                    let motion_in = if ctx.frame_index == 0 { [0.0, 0.0] } else { step };
                    // The attitude is known; rays are relative to the position.
                    let prepared = ctx.scanner.prepare(&ctx.ins_pose);
                    let criterion = corr.spec.criterion.build(
                        &self.truth,
                        &prepared,
                        ctx.ranges,
                        ctx.ins_pose.z_in,
                        corr.spec.dropouts,
                    );
                    let frame =
                        FrameInput { criterion: criterion.as_ref(), motion_in, seed: mix_seed(seed, ctx.frame_index) };
                    tracker.update(&frame)?;
                    let p = tracker.position();
                    Ok::<_, estimators::EstimatorError>(ctx.ins_pose.with_xy(p[0], p[1]))
                })
            }
        };
        result.map_err(|e| anyhow!("{e}"))
    }
}

/// One walker run of a mapping experiment.
#[derive(Debug, Clone)]
pub struct MappingRun {
    /// `reference` (the experiment's `pose`) or `sampled` (from `poses`).
    pub pose_set: &'static str,
    /// Index within its set.
    pub pose_index: usize,
    /// The true pose.
    pub pose: Pose,
    /// Repeat at this pose.
    pub repeat: usize,
    /// The run's seed (run 0 of each unmodelled term keeps the experiment
    /// seed: every term sees the same scans).
    pub seed: u64,
    /// The unmodelled-variance term of the run's filter.
    pub unmodelled: UnmodelledVariance,
}

/// The runs: `pose` x `repeats`, then each of `poses` x `repeats`, all of
/// that once per unmodelled-variance term (the same seeds each time).
pub fn mapping_runs(c: &MappingSpec, setup: &MappingSetup) -> Result<Vec<MappingRun>> {
    let scanner = c.world.scanner();
    let mut sets: Vec<(&'static str, Vec<Pose>)> = vec![("reference", vec![setup.walker.true_pose])];
    if let Some(p) = &c.poses {
        sets.push(("sampled", p.on(&setup.truth, &scanner, 0)?));
    }
    let mut runs = Vec::new();
    for &unmodelled in &c.unmodelled {
        let mut i = 0u64;
        for (set, poses) in &sets {
            for (pi, pose) in poses.iter().enumerate() {
                for repeat in 0..c.repeats {
                    let seed = if i == 0 { c.header.seed } else { mix_seed(c.header.seed, i) };
                    runs.push(MappingRun { pose_set: set, pose_index: pi, pose: *pose, repeat, seed, unmodelled });
                    i += 1;
                }
            }
        }
    }
    Ok(runs)
}
