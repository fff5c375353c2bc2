//! Neighbour search: a cell-linked list producing a compressed (CSR) neighbour list.
//!
//! The list is a Verlet list: it holds every pair closer than `cutoff = re_max + skin` at the
//! time it was built, and a refresh takes a snapshot of the current positions, from which the
//! pair geometry (`r_ij = r_j - r_i`, `|r_ij|`) is computed on demand
//! ([`Neighbours::r_ij`], [`Neighbours::dist`]). It is rebuilt only when some particle has
//! moved more than `skin / 2` since the last build, which guarantees that no pair within
//! `re_max` is ever missing.
//!
//! **Memory.** Only the neighbour index is stored per pair (4 bytes), plus two position
//! arrays per particle (the build and the refresh snapshot). Caching `r_ij` and `|r_ij|` per
//! pair (24 more bytes, about 0.9 KB per particle at `r_e = 3.1 l0`) cost more memory traffic
//! than recomputing them; the on-demand values are the same bits as the cached ones were
//! (same subtraction, `sqrt` of the same `x^2 + y^2`).
//!
//! **Radius lists.** Most operators read only the pairs within their own radius (2.1 l0 of
//! a 3.4 l0 list: a third of its pairs on the lattice), and testing `|r_ij| < re` pair by
//! pair is a branch that the processor cannot predict. [`Neighbours::index_radius`]
//! registers a radius; every update then also lists, per particle, the neighbours closer
//! than it, in the order of the full list, so [`Neighbours::pairs_within`] visits exactly the
//! pairs the filtered loop would, in the same order, with the same `r_ij` and `|r_ij|` bits:
//! sums over them are bit-identical to the filtered ones (4 more bytes per pair of the full
//! list and radius).
//!
//! Order is deterministic: for particle `i`, neighbours are listed cell by cell in a fixed
//! 3 x 3 order and, inside a cell, by ascending index. Each `i`'s list depends on nothing but
//! positions, so the result is the same whatever the number of threads.
//! [`naive_neighbours`] is the brute-force twin used in tests.

use crate::math::{Real, Vec2};
use rayon::prelude::*;

/// CSR neighbour list; the pair geometry is computed from the positions of the last refresh.
#[derive(Clone, Debug, Default)]
pub struct Neighbours {
    /// `offsets[i]..offsets[i + 1]` indexes the pairs of particle `i`.
    pub offsets: Vec<u32>,
    /// Neighbour index `j` of each pair.
    pub j: Vec<u32>,
    /// Positions at the last refresh or rebuild (m): the pair geometry is taken from these.
    pos: Vec<Vec2>,
    /// The radius up to which the pair list is complete (m): the largest effective radius.
    pub re_max: Real,
    /// Extra list radius beyond `re_max` (m).
    pub skin: Real,
    /// Number of full rebuilds so far.
    pub rebuilds: usize,
    build_pos: Vec<Vec2>,
    grid: CellGrid,
    /// Pairs within each registered radius ([`Neighbours::index_radius`]).
    radius_lists: Vec<RadiusList>,
}

/// Most radii [`Neighbours::index_radius`] indexes (the step uses two or three).
const MAX_RADII: usize = 4;

/// The pairs of every particle closer than `re` at the last refresh, in the order of the
/// full list. Particle `i`'s neighbours are `j[offsets[i]..offsets[i] + len[i]]` (the full
/// list's offsets: a particle has no more pairs within `re` than in the list).
#[derive(Clone, Debug, Default)]
struct RadiusList {
    re: Real,
    len: Vec<u32>,
    j: Vec<u32>,
}

/// The pairs of one radius: an indexed [`RadiusList`] or the full list filtered pair by
/// pair (same pairs, same order, same bits).
#[derive(Clone, Copy)]
pub struct PairsWithin<'a> {
    nb: &'a Neighbours,
    list: Option<&'a RadiusList>,
    re: Real,
}

impl PairsWithin<'_> {
    /// Calls `f(j, r_ij, |r_ij|)` for every neighbour `j` of `i` with `|r_ij| < re`, in the
    /// order of the full list (`r_ij = r_j - r_i` at the last refresh).
    #[inline(always)]
    pub fn for_each(&self, i: usize, mut f: impl FnMut(usize, Vec2, Real)) {
        let nb = self.nb;
        let pi = nb.pos[i];
        match self.list {
            Some(l) => {
                let s = nb.offsets[i] as usize;
                for &j in &l.j[s..s + l.len[i] as usize] {
                    let r = nb.pos[j as usize] - pi;
                    f(j as usize, r, r.norm_squared().sqrt());
                }
            }
            None => {
                for k in nb.range(i) {
                    if let Some((r, d)) = nb.within(i, k, self.re) {
                        if d < self.re {
                            f(nb.j[k] as usize, r, d);
                        }
                    }
                }
            }
        }
    }

    /// An upper bound of the number of pairs [`PairsWithin::for_each`] visits for `i`: the
    /// exact count for an indexed radius, the full list's count otherwise.
    #[inline]
    pub fn bound(&self, i: usize) -> usize {
        match self.list {
            Some(l) => l.len[i] as usize,
            None => self.nb.range(i).len(),
        }
    }
}

#[derive(Clone, Debug, Default)]
struct CellGrid {
    origin: Vec2,
    cell: Real,
    nx: usize,
    ny: usize,
    cell_start: Vec<u32>,
    sorted: Vec<u32>,
    cell_of: Vec<u32>,
}

/// Raw pointer that may be shared across threads; every thread writes a disjoint range.
#[derive(Clone, Copy)]
struct SharedMut<T>(*mut T);
unsafe impl<T> Send for SharedMut<T> {}
unsafe impl<T> Sync for SharedMut<T> {}

impl CellGrid {
    fn build(&mut self, pos: &[Vec2], cell: Real) {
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
        // Counting sort; particles enter their cell in ascending index order.
        let mut fill: Vec<u32> = self.cell_start[..ncell].to_vec();
        for (i, &c) in self.cell_of.iter().enumerate() {
            self.sorted[fill[c as usize] as usize] = i as u32;
            fill[c as usize] += 1;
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

    /// Calls `f(j)` for every particle in the 3 x 3 block of cells around `p`, in fixed order.
    #[inline]
    fn for_each_candidate(&self, p: &Vec2, mut f: impl FnMut(u32)) {
        let (cx, cy) = self.cell_xy(p);
        let y0 = cy.saturating_sub(1);
        let y1 = (cy + 1).min(self.ny - 1);
        let x0 = cx.saturating_sub(1);
        let x1 = (cx + 1).min(self.nx - 1);
        for y in y0..=y1 {
            // Cells of one row are contiguous, so the row is one slice of `sorted`.
            let a = self.cell_start[y * self.nx + x0] as usize;
            let b = self.cell_start[y * self.nx + x1 + 1] as usize;
            for &j in &self.sorted[a..b] {
                f(j);
            }
        }
    }
}

impl Neighbours {
    /// An empty list for effective radius `re_max` and Verlet skin `skin` (both m).
    pub fn new(re_max: Real, skin: Real) -> Self {
        Self {
            re_max,
            skin,
            ..Default::default()
        }
    }

    /// Number of particles the list was built for.
    #[inline]
    pub fn len(&self) -> usize {
        self.offsets.len().saturating_sub(1)
    }

    /// True before the first build.
    #[inline]
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Pair range of particle `i`.
    #[inline]
    pub fn range(&self, i: usize) -> std::ops::Range<usize> {
        self.offsets[i] as usize..self.offsets[i + 1] as usize
    }

    /// `r_ij = r_j - r_i` (m) of pair `k` of particle `i` (`k` in [`Neighbours::range`]`(i)`),
    /// at the positions of the last refresh.
    #[inline]
    pub fn r_ij(&self, i: usize, k: usize) -> Vec2 {
        self.pos[self.j[k] as usize] - self.pos[i]
    }

    /// `|r_ij|` (m) of pair `k` of particle `i`, at the positions of the last refresh.
    #[inline]
    pub fn dist(&self, i: usize, k: usize) -> Real {
        self.r_ij(i, k).norm()
    }

    /// `(r_ij, |r_ij|)` of pair `k` of particle `i`, or `None` when `|r_ij|^2` alone proves
    /// `|r_ij| >= re` (the `sqrt` is then skipped). Exact: whenever `Some` is returned the
    /// distance is the bits of [`Neighbours::dist`], and `None` is returned only for pairs
    /// whose rounded distance is above `re` (the threshold `re^2 (1 + 1e-12)` exceeds every
    /// rounding of `re^2` by far more than the `sqrt` rounding), so a caller that keeps
    /// `|r_ij| < re` finds the same pairs.
    #[inline]
    pub fn within(&self, i: usize, k: usize, re: Real) -> Option<(Vec2, Real)> {
        let r = self.r_ij(i, k);
        let d2 = r.norm_squared();
        if d2 > re * re * (1.0 + 1e-12) {
            None
        } else {
            Some((r, d2.sqrt()))
        }
    }

    /// Registers `re` (m, at most `re_max`) as a radius whose pairs are listed at every
    /// rebuild and refresh from now on (and lists them now if the list is built).
    pub fn index_radius(&mut self, re: Real) {
        assert!(
            re <= self.re_max,
            "radius {re} beyond the list's re_max {}",
            self.re_max
        );
        if self.radius_lists.iter().any(|l| l.re == re) {
            return;
        }
        assert!(
            self.radius_lists.len() < MAX_RADII,
            "at most {MAX_RADII} indexed radii"
        );
        self.radius_lists.push(RadiusList {
            re,
            ..Default::default()
        });
        // Largest first: `index_all` stops testing a pair at the first radius it is outside.
        self.radius_lists.sort_by(|a, b| b.re.total_cmp(&a.re));
        if !self.is_empty() {
            self.index_all();
        }
    }

    /// The pairs within `re` (m): indexed if `re` was registered, else filtered.
    #[inline]
    pub fn pairs_within(&self, re: Real) -> PairsWithin<'_> {
        PairsWithin {
            nb: self,
            list: self.radius_lists.iter().find(|l| l.re == re),
            re,
        }
    }

    /// Rebuilds every registered radius list at the current snapshot, in one pass over the
    /// full list. A pair is inside radius `re` exactly when `sqrt(|r_ij|^2) < re`, the test
    /// of the filtered loops; `|r_ij|^2` below `re^2 (1 - 1e-12)` or above `re^2 (1 + 1e-12)`
    /// decides it without the `sqrt` (the margins exceed the rounding of `re^2` and of the
    /// `sqrt` by four orders of magnitude).
    fn index_all(&mut self) {
        let n = self.len();
        let nl = self.radius_lists.len();
        if nl == 0 || n == 0 {
            return;
        }
        let npairs = self.j.len();
        let null = SharedMut(std::ptr::null_mut());
        let mut out = [(null, null); MAX_RADII];
        let mut bounds = [(0.0, 0.0, 0.0); MAX_RADII];
        for (k, l) in self.radius_lists.iter_mut().enumerate() {
            l.len.resize(n, 0);
            l.j.resize(npairs, 0);
            out[k] = (SharedMut(l.j.as_mut_ptr()), SharedMut(l.len.as_mut_ptr()));
            let re2 = l.re * l.re;
            bounds[k] = (l.re, re2 * (1.0 - 1e-12), re2 * (1.0 + 1e-12));
        }
        let (out, bounds) = (&out[..nl], &bounds[..nl]);
        let (pos, jn) = (&self.pos, &self.j);
        let offsets = &self.offsets;
        (0..n).into_par_iter().for_each(|i| {
            let pi = pos[i];
            let s = offsets[i] as usize;
            let mut m = [0usize; MAX_RADII];
            for &j in &jn[s..offsets[i + 1] as usize] {
                let d2 = (pos[j as usize] - pi).norm_squared();
                // Radii are sorted largest first: outside one, outside the rest.
                for (k, &(re, lo, hi)) in bounds.iter().enumerate() {
                    if !(d2 < lo || (d2 <= hi && d2.sqrt() < re)) {
                        break;
                    }
                    // SAFETY: s + m[k] stays inside particle i's own range of the full list
                    // (m[k] counts a subset of its pairs); every list has the full list's
                    // length, and no other task writes that range or entry i of `len`.
                    unsafe {
                        *out[k].0 .0.add(s + m[k]) = j;
                    }
                    m[k] += 1;
                }
            }
            for (k, o) in out.iter().enumerate() {
                // SAFETY: entry i of list k's `len` (length n) is written by this task only.
                unsafe {
                    *o.1 .0.add(i) = m[k] as u32;
                }
            }
        });
    }

    /// Positions of the last refresh or rebuild (m), the ones the pair geometry refers to.
    pub fn positions(&self) -> &[Vec2] {
        &self.pos
    }

    /// Brings the list up to date with `pos`: a full rebuild when needed (first call, particle
    /// count changed, or a displacement beyond `skin / 2`), otherwise a geometry refresh.
    /// Returns true when it rebuilt.
    pub fn update(&mut self, pos: &[Vec2]) -> bool {
        let need = self.build_pos.len() != pos.len() || {
            let lim2 = (0.5 * self.skin).powi(2);
            pos.par_iter()
                .zip(self.build_pos.par_iter())
                .any(|(a, b)| (a - b).norm_squared() > lim2)
        };
        if need {
            self.rebuild(pos);
        } else {
            self.refresh(pos);
        }
        need
    }

    /// Full rebuild from the cell list.
    pub fn rebuild(&mut self, pos: &[Vec2]) {
        let n = pos.len();
        let cutoff = self.re_max + self.skin;
        let cut2 = cutoff * cutoff;
        self.rebuilds += 1;
        self.build_pos.clear();
        self.build_pos.extend_from_slice(pos);
        self.pos.clear();
        self.pos.extend_from_slice(pos);
        self.offsets.clear();
        self.offsets.resize(n + 1, 0);
        if n == 0 {
            self.j.clear();
            return;
        }
        self.grid.build(pos, cutoff);
        let grid = &self.grid;
        // Pass 1: count neighbours of each particle (in parallel, order-independent).
        self.offsets[1..]
            .par_iter_mut()
            .enumerate()
            .for_each(|(i, c)| {
                let pi = pos[i];
                let mut k = 0u32;
                grid.for_each_candidate(&pi, |j| {
                    if j as usize != i && (pos[j as usize] - pi).norm_squared() < cut2 {
                        k += 1;
                    }
                });
                *c = k;
            });
        for i in 0..n {
            self.offsets[i + 1] += self.offsets[i];
        }
        let total = self.offsets[n] as usize;
        self.j.resize(total, 0);
        // Pass 2: each particle writes its own disjoint range [offsets[i], offsets[i+1]).
        let jp = SharedMut(self.j.as_mut_ptr());
        let offsets = &self.offsets;
        (0..n).into_par_iter().for_each(|i| {
            let jp = jp;
            let pi = pos[i];
            let mut k = offsets[i] as usize;
            grid.for_each_candidate(&pi, |j| {
                let d2 = (pos[j as usize] - pi).norm_squared();
                if j as usize != i && d2 < cut2 {
                    // SAFETY: k stays inside this particle's own range, which no other
                    // thread touches; the buffer was resized to `total` above.
                    unsafe {
                        *jp.0.add(k) = j;
                    }
                    k += 1;
                }
            });
            debug_assert_eq!(k, offsets[i + 1] as usize);
        });
        self.index_all();
    }

    /// Positions at the last full rebuild (m): the Verlet reference that decides the next
    /// rebuild and fixes the pair order until then (stored by checkpoints).
    pub fn build_positions(&self) -> &[Vec2] {
        &self.build_pos
    }

    /// Restores a list from a checkpoint: rebuilds it at the stored build positions
    /// `build_pos` (which reproduces the pairs and their order exactly, the build being a
    /// deterministic function of the positions), refreshes the geometry at `pos`, and sets
    /// the rebuild counter.
    pub fn restore(&mut self, build_pos: &[Vec2], pos: &[Vec2], rebuilds: usize) {
        self.rebuild(build_pos);
        self.refresh(pos);
        self.rebuilds = rebuilds;
    }

    /// Takes `pos` as the positions of the pair geometry for the existing pairs.
    pub fn refresh(&mut self, pos: &[Vec2]) {
        debug_assert_eq!(pos.len(), self.len());
        self.pos.clear();
        self.pos.extend_from_slice(pos);
        self.index_all();
    }
}

/// Brute-force neighbour lists (all `j != i` with `|r_ij| < radius`), sorted by index.
/// The naive twin of [`Neighbours`], used in tests.
pub fn naive_neighbours(pos: &[Vec2], radius: Real) -> Vec<Vec<u32>> {
    (0..pos.len())
        .map(|i| {
            (0..pos.len())
                .filter(|&j| j != i && (pos[j] - pos[i]).norm() < radius)
                .map(|j| j as u32)
                .collect()
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lcg(state: &mut u64) -> Real {
        let mut g = crate::math::Lcg(*state);
        let v = g.next_f64();
        *state = g.0;
        v
    }

    fn jittered(nx: usize, ny: usize, amp: Real, seed: u64) -> Vec<Vec2> {
        let mut s = seed;
        let mut v = Vec::new();
        for iy in 0..ny {
            for ix in 0..nx {
                v.push(Vec2::new(
                    ix as Real + amp * (lcg(&mut s) - 0.5),
                    iy as Real + amp * (lcg(&mut s) - 0.5),
                ));
            }
        }
        v
    }

    fn within(nb: &Neighbours, i: usize, radius: Real) -> Vec<u32> {
        let mut v: Vec<u32> = nb
            .range(i)
            .filter(|&k| nb.dist(i, k) < radius)
            .map(|k| nb.j[k])
            .collect();
        v.sort_unstable();
        v
    }

    #[test]
    fn grid_equals_brute_force_on_jittered_particles() {
        let pos = jittered(23, 17, 0.6, 7);
        let mut nb = Neighbours::new(3.1, 0.3);
        nb.update(&pos);
        let naive = naive_neighbours(&pos, 3.4);
        for i in 0..pos.len() {
            assert_eq!(within(&nb, i, 3.4), naive[i], "particle {i}");
        }
    }

    #[test]
    fn verlet_refresh_keeps_every_pair_within_re() {
        let mut pos = jittered(15, 15, 0.3, 3);
        let mut nb = Neighbours::new(2.1, 0.4);
        nb.update(&pos);
        let mut s = 11u64;
        let mut rebuilt = 0;
        for _ in 0..20 {
            for p in pos.iter_mut() {
                p.x += 0.06 * (lcg(&mut s) - 0.5);
                p.y += 0.06 * (lcg(&mut s) - 0.5);
            }
            if nb.update(&pos) {
                rebuilt += 1;
            }
            let naive = naive_neighbours(&pos, 2.1);
            for i in 0..pos.len() {
                assert_eq!(within(&nb, i, 2.1), naive[i]);
                for k in nb.range(i) {
                    let r = pos[nb.j[k] as usize] - pos[i];
                    assert_eq!(nb.r_ij(i, k), r);
                }
            }
        }
        assert!(rebuilt >= 1, "moves of up to 0.6 must trigger a rebuild");
    }

    #[test]
    fn pair_geometry_is_the_snapshot_of_the_last_refresh() {
        // The step moves particles (collision, correction) and then still reads the geometry
        // at the positions of the last refresh: the list must not see later moves.
        let mut pos = jittered(8, 8, 0.3, 5);
        let mut nb = Neighbours::new(2.1, 0.4);
        nb.update(&pos);
        let before: Vec<(Vec2, Real)> = (0..pos.len())
            .flat_map(|i| nb.range(i).map(move |k| (i, k)))
            .map(|(i, k)| (nb.r_ij(i, k), nb.dist(i, k)))
            .collect();
        for p in pos.iter_mut() {
            p.x += 0.05;
            p.y *= 1.01;
        }
        let after: Vec<(Vec2, Real)> = (0..pos.len())
            .flat_map(|i| nb.range(i).map(move |k| (i, k)))
            .map(|(i, k)| (nb.r_ij(i, k), nb.dist(i, k)))
            .collect();
        assert_eq!(before, after);
        nb.refresh(&pos);
        let i = 20;
        let k = nb.range(i).start;
        let r = pos[nb.j[k] as usize] - pos[i];
        assert_eq!(nb.r_ij(i, k), r);
        // The stored distance is sqrt(x^2 + y^2) of that same vector, bit for bit.
        assert_eq!(
            nb.dist(i, k).to_bits(),
            (r.x * r.x + r.y * r.y).sqrt().to_bits()
        );
        assert_ne!(
            nb.r_ij(i, k),
            before[k].0,
            "the y-stretch changes every pair vector"
        );
    }

    #[test]
    fn indexed_radius_pairs_are_the_filtered_pairs_bit_for_bit() {
        // The naive twin of a radius list is the filtered loop over the full list: same
        // neighbours, same order, same r_ij and |r_ij| bits, through rebuilds and refreshes.
        let mut pos = jittered(17, 13, 0.4, 9);
        let mut nb = Neighbours::new(3.1, 0.3);
        nb.update(&pos);
        nb.index_radius(2.1);
        nb.index_radius(3.1);
        nb.index_radius(2.1);
        assert_eq!(nb.radius_lists.len(), 2, "a radius is registered once");
        let collect = |p: PairsWithin, i: usize| {
            let mut v = Vec::new();
            p.for_each(i, |j, r, d| {
                v.push((j, r.x.to_bits(), r.y.to_bits(), d.to_bits()))
            });
            v
        };
        let mut s = 5u64;
        for step in 0..12 {
            for re in [2.1, 3.1] {
                let indexed = nb.pairs_within(re);
                assert!(indexed.list.is_some());
                let filtered = PairsWithin {
                    list: None,
                    ..indexed
                };
                for i in 0..pos.len() {
                    let a = collect(indexed, i);
                    assert_eq!(a, collect(filtered, i), "step {step} re {re} particle {i}");
                    assert!(a.iter().all(|&(_, _, _, d)| Real::from_bits(d) < re));
                }
            }
            for p in pos.iter_mut() {
                p.x += 0.05 * (lcg(&mut s) - 0.5);
                p.y += 0.05 * (lcg(&mut s) - 0.5);
            }
            nb.update(&pos);
        }
        // An unregistered radius is filtered.
        assert!(nb.pairs_within(1.5).list.is_none());
    }

    #[test]
    fn boundary_distances_exactly_at_radius_are_excluded() {
        // Pairs at 0.9999 r, r and 1.0001 r (splashsurf-style hand-built case).
        let pos = vec![
            Vec2::new(0.0, 0.0),
            Vec2::new(0.9999, 0.0),
            Vec2::new(0.0, 1.0),
            Vec2::new(-1.0001, 0.0),
        ];
        let mut nb = Neighbours::new(1.0, 0.0);
        nb.rebuild(&pos);
        assert_eq!(within(&nb, 0, 1.0), vec![1]);
    }

    #[test]
    fn neighbour_counts_on_the_lattice() {
        let pos = jittered(15, 15, 0.0, 1);
        let mut nb = Neighbours::new(4.0, 0.0);
        nb.rebuild(&pos);
        let centre = 7 * 15 + 7;
        for (re, count) in [(2.1, 12), (3.1, 28), (4.0, 44)] {
            assert_eq!(within(&nb, centre, re).len(), count, "re={re}");
        }
    }
}
