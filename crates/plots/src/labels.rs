//! Placement of point labels that never hide a marker: each label tries
//! positions around its point, nearest first, and takes the first that
//! overlaps no marker, no other label and stays inside the plot; lines
//! under a label only count against a position. A label that has to move
//! away from its point gets a thin leader line.

/// An axis-aligned box in plot pixels: left, top, right, bottom.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Bx {
    pub l: f64,
    pub t: f64,
    pub r: f64,
    pub b: f64,
}

impl Bx {
    pub fn around(c: (f64, f64), half: f64) -> Self {
        Bx { l: c.0 - half, t: c.1 - half, r: c.0 + half, b: c.1 + half }
    }
    pub fn overlaps(&self, o: &Bx) -> bool {
        self.l < o.r && o.l < self.r && self.t < o.b && o.t < self.b
    }
    pub fn contains(&self, p: (f64, f64)) -> bool {
        p.0 >= self.l && p.0 <= self.r && p.1 >= self.t && p.1 <= self.b
    }
}

/// A label to place: the point it belongs to, the radius of that point's
/// marker, and the label box size.
#[derive(Debug, Clone, Copy)]
pub(crate) struct LabelReq {
    pub at: (f64, f64),
    pub radius: f64,
    pub size: (f64, f64),
}

/// Where a label went: its box and whether it needs a leader line.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Placed {
    pub bx: Bx,
    pub leader: bool,
}

/// Place `labels` in a plot of `dim` pixels. `markers` are the boxes of
/// every marker drawn (labels avoid them absolutely), `soft` are points of
/// lines (avoided when possible).
pub(crate) fn place_labels(labels: &[LabelReq], markers: &[Bx], soft: &[(f64, f64)], dim: (f64, f64)) -> Vec<Placed> {
    let mut placed: Vec<Placed> = Vec::with_capacity(labels.len());
    // Unit directions, preferred first: right, upper right, above, lower
    // right, left, upper left, below, lower left.
    const DIRS: [(f64, f64); 8] =
        [(1.0, 0.0), (0.8, -0.8), (0.0, -1.0), (0.8, 0.8), (-1.0, 0.0), (-0.8, -0.8), (0.0, 1.0), (-0.8, 0.8)];
    for req in labels {
        let (w, h) = req.size;
        let mut best: Option<(f64, Placed)> = None;
        for (ring, extra) in [4.0, 16.0, 32.0, 52.0, 80.0].iter().enumerate() {
            let d = req.radius + extra;
            for (k, &(ux, uy)) in DIRS.iter().enumerate() {
                // Anchor the box so its nearest edge/corner is `d` from the point.
                let cx = req.at.0 + ux * d + sgn(ux) * w / 2.0;
                let cy = req.at.1 + uy * d + sgn(uy) * h / 2.0;
                let bx = Bx { l: cx - w / 2.0, t: cy - h / 2.0, r: cx + w / 2.0, b: cy + h / 2.0 };
                let mut cost = ring as f64 * 8.0 + k as f64;
                if bx.l < 1.0 || bx.t < 1.0 || bx.r > dim.0 - 1.0 || bx.b > dim.1 - 1.0 {
                    cost += 10_000.0;
                }
                cost += 1000.0 * markers.iter().filter(|m| m.overlaps(&bx)).count() as f64;
                cost += 1000.0 * placed.iter().filter(|p| p.bx.overlaps(&bx)).count() as f64;
                cost += 3.0 * soft.iter().filter(|p| bx.contains(**p)).count() as f64;
                if best.as_ref().is_none_or(|(c, _)| cost < *c) {
                    best = Some((cost, Placed { bx, leader: ring >= 2 }));
                }
            }
            // A clean spot on this ring beats anything further out.
            if best.as_ref().is_some_and(|(c, _)| *c < 1000.0) {
                break;
            }
        }
        if let Some((_, p)) = best {
            placed.push(p);
        }
    }
    placed
}

fn sgn(v: f64) -> f64 {
    if v > 0.0 {
        1.0
    } else if v < 0.0 {
        -1.0
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crowded_labels_hide_no_marker_and_no_label() {
        // A tight cluster of eleven markers, as on a cost-benefit plot
        // where several estimators have similar cost and rate.
        let pts: Vec<(f64, f64)> = (0..11)
            .map(|i| {
                let a = f64::from(i) * 0.9;
                (300.0 + 40.0 * a.cos() + 7.0 * f64::from(i % 3), 200.0 + 25.0 * a.sin())
            })
            .collect();
        let r = 8.0;
        let markers: Vec<Bx> = pts.iter().map(|&p| Bx::around(p, r + 2.0)).collect();
        let reqs: Vec<LabelReq> = pts.iter().map(|&at| LabelReq { at, radius: r, size: (110.0, 24.0) }).collect();
        let placed = place_labels(&reqs, &markers, &[], (900.0, 600.0));
        assert_eq!(placed.len(), pts.len());
        for (i, p) in placed.iter().enumerate() {
            for (j, m) in markers.iter().enumerate() {
                assert!(!p.bx.overlaps(m), "label {i} hides marker {j}: {:?} vs {:?}", p.bx, m);
            }
            for (j, q) in placed.iter().enumerate().skip(i + 1) {
                assert!(!p.bx.overlaps(&q.bx), "labels {i} and {j} overlap");
            }
            assert!(p.bx.l >= 0.0 && p.bx.r <= 900.0 && p.bx.t >= 0.0 && p.bx.b <= 600.0);
        }
    }

    #[test]
    fn a_lone_label_sits_right_of_its_point() {
        let p =
            place_labels(&[LabelReq { at: (100.0, 100.0), radius: 8.0, size: (50.0, 20.0) }], &[], &[], (500.0, 500.0));
        assert!(p[0].bx.l > 100.0 && p[0].bx.t < 100.0 && p[0].bx.b > 100.0 && !p[0].leader);
    }
}
