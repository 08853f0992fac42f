//! A synthetic criterion shared by the integration tests.
#![allow(dead_code)]

use estimators::{Criterion, Evaluation};
use std::cell::Cell;

/// A quadratic bowl with its minimum at `min`: residuals
/// `r = [dx + 0.3 dy, 1.2 dy]`, `Phi = |r|^2` (a tilted, anisotropic
/// bowl), analytic gradient `2 J^T r`. Every call is counted.
pub struct Bowl {
    pub min: [f64; 2],
    pub evaluations: Cell<u64>,
}

impl Bowl {
    pub fn at(min: [f64; 2]) -> Self {
        Bowl { min, evaluations: Cell::new(0) }
    }

    fn r(&self, xy: [f64; 2]) -> [f64; 2] {
        let (dx, dy) = (xy[0] - self.min[0], xy[1] - self.min[1]);
        [dx + 0.3 * dy, 1.2 * dy]
    }

    fn count(&self) {
        self.evaluations.set(self.evaluations.get() + 1);
    }

    /// Phi without counting.
    pub fn phi(&self, xy: [f64; 2]) -> f64 {
        let r = self.r(xy);
        r[0] * r[0] + r[1] * r[1]
    }
}

impl Criterion for Bowl {
    fn name(&self) -> &'static str {
        "bowl"
    }

    fn value(&self, xy: [f64; 2]) -> Evaluation {
        self.count();
        Evaluation { phi: self.phi(xy), beams: 2 }
    }

    fn gradient(&self, xy: [f64; 2]) -> Option<[f64; 2]> {
        self.count();
        let r = self.r(xy);
        // J = [[1, 0.3], [0, 1.2]], grad = 2 J^T r.
        Some([2.0 * r[0], 2.0 * (0.3 * r[0] + 1.2 * r[1])])
    }

    fn residuals(&self, xy: [f64; 2]) -> Vec<f64> {
        self.count();
        self.r(xy).to_vec()
    }

    fn evaluations(&self) -> u64 {
        self.evaluations.get()
    }

    fn is_piecewise_constant(&self) -> bool {
        false
    }
}

/// Distance between two points.
pub fn distance(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}
