//! The cell grid of the neighbour search: particles sorted by cell (counting sort), with a
//! copy of their positions in cell order so that a candidate scan reads memory in sequence.

use crate::math::{Real, Vec2};

/// Square cells of side `cell` over the bounding box of the particles, row-major.
#[derive(Clone, Debug, Default)]
pub(super) struct CellGrid {
    origin: Vec2,
    cell: Real,
    nx: usize,
    ny: usize,
    /// `cell_start[c]..cell_start[c + 1]` indexes cell `c`'s particles in `sorted`.
    cell_start: Vec<u32>,
    /// Particle indices in cell order, ascending inside a cell.
    sorted: Vec<u32>,
    /// `sorted_pos[q] = pos[sorted[q]]`, the same bits.
    sorted_pos: Vec<Vec2>,
    cell_of: Vec<u32>,
    /// Fill cursor per cell of the counting sort.
    fill: Vec<u32>,
}

impl CellGrid {
    /// Sorts `pos` into cells of side `cell` (m).
    pub(super) fn build(&mut self, pos: &[Vec2], cell: Real) {
        let (mut lo, mut hi) = (
            Vec2::repeat(Real::INFINITY),
            Vec2::repeat(Real::NEG_INFINITY),
        );
        for p in pos {
            lo = lo.inf(p);
            hi = hi.sup(p);
        }
        self.origin = lo;
        self.cell = cell;
        self.nx = (((hi.x - lo.x) / cell).floor() as usize) + 1;
        self.ny = (((hi.y - lo.y) / cell).floor() as usize) + 1;
        let ncell = self.nx * self.ny;
        self.cell_start.clear();
        self.cell_start.resize(ncell + 1, 0);
        self.cell_of.clear();
        for p in pos {
            let c = self.cell_index(p);
            self.cell_of.push(c as u32);
            self.cell_start[c + 1] += 1;
        }
        for c in 0..ncell {
            self.cell_start[c + 1] += self.cell_start[c];
        }
        self.sorted.clear();
        self.sorted.resize(pos.len(), 0);
        self.sorted_pos.clear();
        self.sorted_pos.resize(pos.len(), Vec2::zeros());
        // Counting sort; particles enter their cell in ascending index order.
        self.fill.clear();
        self.fill.extend_from_slice(&self.cell_start[..ncell]);
        for (i, &c) in self.cell_of.iter().enumerate() {
            let q = self.fill[c as usize] as usize;
            self.sorted[q] = i as u32;
            self.sorted_pos[q] = pos[i];
            self.fill[c as usize] += 1;
        }
    }

    #[inline]
    fn cell_xy(&self, p: &Vec2) -> (usize, usize) {
        let cx = (((p.x - self.origin.x) / self.cell).floor() as usize).min(self.nx - 1);
        let cy = (((p.y - self.origin.y) / self.cell).floor() as usize).min(self.ny - 1);
        (cx, cy)
    }

    #[inline]
    fn cell_index(&self, p: &Vec2) -> usize {
        let (cx, cy) = self.cell_xy(p);
        cy * self.nx + cx
    }

    /// Calls `f(j, r_j)` for every particle in the 3 x 3 block of cells around `p`, in fixed
    /// order: rows of cells bottom to top, each row's cells left to right, a cell's particles
    /// by ascending index.
    #[inline]
    pub(super) fn for_each_candidate(&self, p: &Vec2, mut f: impl FnMut(u32, Vec2)) {
        let (cx, cy) = self.cell_xy(p);
        let y0 = cy.saturating_sub(1);
        let y1 = (cy + 1).min(self.ny - 1);
        let x0 = cx.saturating_sub(1);
        let x1 = (cx + 1).min(self.nx - 1);
        for y in y0..=y1 {
            // Cells of one row are contiguous, so the row is one slice of `sorted`.
            let a = self.cell_start[y * self.nx + x0] as usize;
            let b = self.cell_start[y * self.nx + x1 + 1] as usize;
            for (&j, &pj) in self.sorted[a..b].iter().zip(&self.sorted_pos[a..b]) {
                f(j, pj);
            }
        }
    }
}
