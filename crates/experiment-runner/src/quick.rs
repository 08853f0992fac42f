//! `--quick`: shrink any experiment to a smoke run.
//!
//! Without claims, lock-in: 1 trial per point, at most 2 sigmas (first and
//! last), 3 offsets (first, middle, last), an offset grid at most 5 x 5
//! (coarser step), 2 directions, 2 sampled poses, 2 scans; mapping: at most
//! 4 scans.
//!
//! An experiment with `[[claims]]` keeps everything its claims select on
//! (sigmas, offsets, directions, scans) so that each claim is measured on
//! the same quantity with fewer samples: lock-in keeps at most 4 sampled
//! poses, one trial per direction and pose pair that remains (at most
//! `trials`) and at most one reference trial per direction; an offset grid
//! is kept whole (its claims are shares of the grid's points, which a
//! coarser grid would change) with one trial per point; mapping keeps at
//! most 4 sampled poses and 2 repeats.

use crate::config::{Directions, Experiment, PosesConfig};

fn ends_and_middle(v: &mut Vec<f64>, keep: usize) {
    if v.len() > keep {
        let picked: Vec<f64> = (0..keep).map(|i| v[i * (v.len() - 1) / (keep - 1).max(1)]).collect();
        *v = picked;
        v.dedup();
    }
}

fn fewer_poses(p: &mut PosesConfig, keep: usize) {
    match p {
        PosesConfig::Sample(s) => s.sample = s.sample.min(keep),
        PosesConfig::List(l) => l.truncate(keep),
        PosesConfig::Named(_) => {}
    }
}

/// Shrinks an experiment in place.
pub fn shrink(e: &mut Experiment) {
    match e {
        Experiment::LockIn(c) if !c.claims.is_empty() => {
            fewer_poses(&mut c.poses, 4);
            let n_dir = match c.directions {
                Directions::Even(n) if c.offsets_xy_in.is_empty() && c.offset_grid.is_none() => n,
                _ => 1,
            };
            let n_poses = match &c.poses {
                PosesConfig::Sample(s) => s.sample,
                PosesConfig::List(l) => l.len(),
                PosesConfig::Named(_) => 1,
            };
            c.trials = c.trials.min(n_dir * n_poses).max(1);
            c.reference_trials = c.reference_trials.min(n_dir);
            if c.offset_grid.is_some() {
                c.trials = 1;
                c.reference_trials = c.reference_trials.min(1);
            }
        }
        Experiment::LockIn(c) => {
            c.trials = 1;
            ends_and_middle(&mut c.sigmas_in, 2);
            ends_and_middle(&mut c.offsets_in, 3);
            c.offsets_xy_in.truncate(3);
            if let Some(g) = &mut c.offset_grid {
                while (g.max_in - g.min_in) / g.step_in > 4.0 + 1e-9 {
                    g.step_in *= 2.0;
                }
            }
            if let Directions::Even(n) = &mut c.directions {
                *n = (*n).min(2);
            }
            if let PosesConfig::Sample(s) = &mut c.poses {
                s.sample = s.sample.min(2);
            }
            c.reference_trials = c.reference_trials.min(1);
            c.scans = c.scans.min(2);
        }
        Experiment::Mapping(c) if !c.claims.is_empty() => {
            if let Some(p) = &mut c.poses {
                fewer_poses(p, 4);
            }
            c.repeats = c.repeats.min(2);
        }
        Experiment::Mapping(c) => c.scans = c.scans.min(4),
    }
}
