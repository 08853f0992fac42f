//! `--quick`: shrink any experiment to a smoke run. Lock-in: 1 trial per
//! point, at most 2 sigmas (first and last), 3 offsets (first, middle,
//! last), an offset grid at most 5 x 5 (coarser step), 2 directions, 2
//! sampled poses, 2 scans. Mapping: at most 4 scans.

use crate::config::{Directions, Experiment, PosesConfig};

fn ends_and_middle(v: &mut Vec<f64>, keep: usize) {
    if v.len() > keep {
        let picked: Vec<f64> = (0..keep).map(|i| v[i * (v.len() - 1) / (keep - 1).max(1)]).collect();
        *v = picked;
        v.dedup();
    }
}

/// Shrinks an experiment in place.
pub fn shrink(e: &mut Experiment) {
    match e {
        Experiment::LockIn(c) => {
            c.trials = 1;
            ends_and_middle(&mut c.sigmas_in, 2);
            ends_and_middle(&mut c.offsets_in, 3);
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
            c.scans = c.scans.min(2);
        }
        Experiment::Mapping(c) => c.scans = c.scans.min(4),
    }
}
