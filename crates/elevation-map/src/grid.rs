//! The map's cell grid: the same rows, columns, cell size and placement as
//! a terrain, so a map cell and a terrain cell with the same index cover
//! the same ground.

use serde::{Deserialize, Serialize};
use terrain_sim::Terrain;

/// Rows x columns of square cells; column 0's west edge at `x0_in`, row 0's
/// north edge at `y0_in`, rows running toward -y (as [`Terrain`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MapGeometry {
    /// Rows (along -y).
    pub rows: usize,
    /// Columns (along +x).
    pub cols: usize,
    /// Cell edge, inches.
    pub cell_in: f64,
    /// x of the west edge of column 0, inches.
    pub x0_in: f64,
    /// y of the north edge of row 0, inches.
    pub y0_in: f64,
}

impl MapGeometry {
    /// The grid of a terrain.
    pub fn of(terrain: &Terrain) -> Self {
        MapGeometry {
            rows: terrain.rows(),
            cols: terrain.cols(),
            cell_in: terrain.cell_in(),
            x0_in: terrain.x0_in(),
            y0_in: terrain.y0_in(),
        }
    }

    /// Number of cells.
    pub fn len(&self) -> usize {
        self.rows * self.cols
    }

    /// Whether the grid has no cells.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The cell under a world point with floor rounding, exactly as
    /// [`Terrain::cell_at`] computes it; `None` off the grid.
    #[inline]
    pub fn cell_at(&self, x_in: f64, y_in: f64) -> Option<(usize, usize)> {
        let c = (x_in - self.x0_in) / self.cell_in;
        let r = (self.y0_in - y_in) / self.cell_in;
        if c >= 0.0 && r >= 0.0 && c < self.cols as f64 && r < self.rows as f64 {
            Some((r as usize, c as usize))
        } else {
            None
        }
    }

    /// The world centre `(x, y)` of cell (`row`, `col`), inches.
    #[inline]
    pub fn cell_centre(&self, row: usize, col: usize) -> (f64, f64) {
        (self.x0_in + (col as f64 + 0.5) * self.cell_in, self.y0_in - (row as f64 + 0.5) * self.cell_in)
    }

    /// Row-major index of a cell, `None` off the grid.
    #[inline]
    pub fn index(&self, row: usize, col: usize) -> Option<usize> {
        (row < self.rows && col < self.cols).then(|| row * self.cols + col)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use terrain_sim::TerrainSpec;

    #[test]
    fn cell_lookup_agrees_with_the_terrain_everywhere_it_is_probed() {
        let t = TerrainSpec::default().build().unwrap();
        let g = MapGeometry::of(&t);
        assert_eq!((g.rows, g.cols, g.cell_in), (128, 128, 6.0));
        for i in -20..800 {
            let x = i as f64 * 0.999 - 3.0;
            let y = -(i as f64) * 1.013 + 2.0;
            assert_eq!(g.cell_at(x, y), t.cell_at(x, y), "({x}, {y})");
            assert_eq!(g.cell_at(x, -300.0), t.cell_at(x, -300.0));
        }
        let (x, y) = g.cell_centre(50, 25);
        assert_eq!(g.cell_at(x, y), Some((50, 25)));
    }
}
