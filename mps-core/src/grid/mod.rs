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
//! a 3.4 l0 list: a third of its pairs on the lattice). [`Neighbours::index_radius`]
//! registers a radius `re`; every rebuild then also lists, per particle, the neighbours
//! closer than `re + skin` at the build positions, in the order of the full list. Between
//! rebuilds no particle moves more than `skin / 2`, so every pair closer than `re` now is on
//! that list, and [`Neighbours::pairs_within`] visits the listed pairs with `|r_ij| < re` at
//! the last refresh: exactly the pairs the filtered loop over the full list visits, in the
//! same order, with the same `r_ij` and `|r_ij|` bits, so sums over them are bit-identical
//! to the filtered ones. A refresh only takes the new positions; the lists change at
//! rebuilds alone (4 bytes per listed pair and 4 per particle). A radius whose `re + skin`
//! reaches the full list's cutoff reads the full list, filtered the same way.
//!
//! **One pass per build.** A rebuild tests each candidate of the 3 x 3 cells once: the
//! particles are split into chunks of [`CHUNK`], each chunk lists its pairs (full list and
//! every radius list, classified from the same `|r_ij|^2`) into scratch of its own in
//! parallel, and the chunks are appended in order, a block of [`BLOCK`] particles at a
//! time (the scratch holds one block, not a second copy of the lists). The candidates are
//! read from a copy of the positions in cell order. The lists are those of a count pass
//! followed by a fill pass (the two-pass twin in the tests), bit for bit.
//!
//! Order is deterministic: for particle `i`, neighbours are listed cell by cell in a fixed
//! 3 x 3 order and, inside a cell, by ascending index. Each `i`'s list depends on nothing but
//! positions, so the result is the same whatever the number of threads.
//! [`naive_neighbours`] is the brute-force twin used in tests.

mod cells;

use crate::math::{Real, Vec2};
use cells::CellGrid;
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
    /// Per-chunk scratch of the list builders (one block's worth).
    chunks: Vec<ChunkLists>,
}

/// Most radii [`Neighbours::index_radius`] indexes (the step uses two or three).
const MAX_RADII: usize = 4;

/// Particles per parallel task of the list builders.
pub const CHUNK: usize = 128;

/// Particles per block: a block's chunks are listed in parallel, then appended in order.
pub const BLOCK: usize = 32 * CHUNK;

/// The pairs of every particle closer than `re + skin` at the last rebuild, in the order of
/// the full list: particle `i`'s are `j[start[i]..start[i + 1]]`.
#[derive(Clone, Debug, Default)]
struct RadiusList {
    re: Real,
    start: Vec<u32>,
    j: Vec<u32>,
}

/// The in/out test of one radius on `|r_ij|^2`: inside when `d2 < lo`, or `d2 <= hi` and
/// `sqrt(d2) < re` (`lo`, `hi` = `re^2 (1 -+ 1e-12)`).
#[derive(Clone, Copy, Debug, Default)]
struct RadiusTest {
    re: Real,
    lo: Real,
    hi: Real,
}

impl RadiusTest {
    fn new(re: Real) -> Self {
        let re2 = re * re;
        Self {
            re,
            lo: re2 * (1.0 - 1e-12),
            hi: re2 * (1.0 + 1e-12),
        }
    }

    /// Exactly `sqrt(d2) < re`; the margins of `lo` and `hi` exceed the rounding of `re^2`
    /// and of the `sqrt` by four orders of magnitude, so the `sqrt` is taken only near `re`.
    #[inline(always)]
    fn inside(&self, d2: Real) -> bool {
        d2 < self.lo || (d2 <= self.hi && d2.sqrt() < self.re)
    }
}

/// What one chunk of particles lists: its pairs and their counts, for the full list and
/// every radius list.
#[derive(Clone, Debug, Default)]
struct ChunkLists {
    j: Vec<u32>,
    count: Vec<u32>,
    rj: [Vec<u32>; MAX_RADII],
    rcount: [Vec<u32>; MAX_RADII],
}

impl ChunkLists {
    fn clear(&mut self) {
        self.j.clear();
        self.count.clear();
        for k in 0..MAX_RADII {
            self.rj[k].clear();
            self.rcount[k].clear();
        }
    }

    /// Adds pair `j` at `|r_ij|^2 = d2` to the radius lists it is inside of (radii sorted
    /// largest first: outside one, outside the rest).
    #[inline(always)]
    fn classify(&mut self, tests: &[RadiusTest], j: u32, d2: Real) {
        for (k, t) in tests.iter().enumerate() {
            if !t.inside(d2) {
                break;
            }
            self.rj[k].push(j);
        }
    }

    /// Closes the radius lists of the particle whose pairs were classified since the radius
    /// lists held `before[k]` pairs.
    #[inline(always)]
    fn close_radius(&mut self, nl: usize, before: &[usize; MAX_RADII]) {
        for k in 0..nl {
            self.rcount[k].push((self.rj[k].len() - before[k]) as u32);
        }
    }

    fn radius_lens(&self) -> [usize; MAX_RADII] {
        std::array::from_fn(|k| self.rj[k].len())
    }
}

/// Runs `fill(i, chunk)` for every particle `i < n`, chunk by chunk in parallel, and
/// `append(chunk)` for every chunk in index order, a block at a time.
fn for_chunks(
    n: usize,
    chunks: &mut Vec<ChunkLists>,
    fill: impl Fn(usize, &mut ChunkLists) + Sync,
    mut append: impl FnMut(&ChunkLists),
) {
    let per_block = BLOCK / CHUNK;
    let need = per_block.min(n.div_ceil(CHUNK));
    if chunks.len() < need {
        chunks.resize_with(need, Default::default);
    }
    let mut start = 0;
    while start < n {
        let end = (start + BLOCK).min(n);
        let nc = (end - start).div_ceil(CHUNK);
        chunks[..nc].par_iter_mut().enumerate().for_each(|(c, ch)| {
            ch.clear();
            let a = start + c * CHUNK;
            for i in a..(a + CHUNK).min(end) {
                fill(i, ch);
            }
        });
        for ch in &chunks[..nc] {
            append(ch);
        }
        start = end;
    }
}

/// Appends `counts` to a CSR offset array as running sums.
fn push_offsets(offsets: &mut Vec<u32>, counts: &[u32]) {
    let mut acc = *offsets.last().expect("offsets start with 0");
    for &c in counts {
        acc += c;
        offsets.push(acc);
    }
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
    ///
    /// The listed pairs (the radius list, or the full list for an unindexed radius) are
    /// filtered with the test of [`Neighbours::within`] followed by `|r_ij| < re`. `f` has
    /// one call site, so the compiler inlines it into the loop (with a call site per list
    /// kind it kept the operators' pair bodies as calls).
    #[inline(always)]
    pub fn for_each(&self, i: usize, mut f: impl FnMut(usize, Vec2, Real)) {
        let nb = self.nb;
        let pi = nb.pos[i];
        let js = match self.list {
            Some(l) => &l.j[l.start[i] as usize..l.start[i + 1] as usize],
            None => &nb.j[nb.range(i)],
        };
        let (re, hi) = (self.re, self.re * self.re * (1.0 + 1e-12));
        for &j in js {
            let r = nb.pos[j as usize] - pi;
            let d2 = r.norm_squared();
            if d2 > hi {
                continue;
            }
            let d = d2.sqrt();
            if d >= re {
                continue;
            }
            f(j as usize, r, d);
        }
    }

    /// An upper bound of the number of pairs [`PairsWithin::for_each`] visits for `i`: the
    /// number of listed pairs.
    #[inline]
    pub fn bound(&self, i: usize) -> usize {
        match self.list {
            Some(l) => (l.start[i + 1] - l.start[i]) as usize,
            None => self.nb.range(i).len(),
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
    /// rebuild from now on (and lists them now if the list is built).
    pub fn index_radius(&mut self, re: Real) {
        assert!(
            re <= self.re_max,
            "radius {re} beyond the list's re_max {}",
            self.re_max
        );
        if re >= self.re_max || self.radius_lists.iter().any(|l| l.re == re) {
            // The full list is the list of `re_max`.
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
        // Largest first: a pair outside one radius is outside the rest.
        self.radius_lists.sort_by(|a, b| b.re.total_cmp(&a.re));
        if !self.is_empty() {
            self.index_all();
        }
    }

    /// The pairs within `re` (m), read from the smallest list that holds them: the list of
    /// the smallest registered radius `>= re` (a list of a larger radius holds every pair
    /// within a smaller one, in the same order), else the full list; filtered to `|r_ij| < re`.
    #[inline]
    pub fn pairs_within(&self, re: Real) -> PairsWithin<'_> {
        PairsWithin {
            nb: self,
            // Largest first: the last list whose radius covers `re` is the smallest.
            list: self.radius_lists.iter().rfind(|l| l.re >= re),
            re,
        }
    }

    /// The in/out tests of the registered radii plus the skin, largest first.
    fn radius_tests(&self) -> ([RadiusTest; MAX_RADII], usize) {
        let mut tests = [RadiusTest::default(); MAX_RADII];
        for (t, l) in tests.iter_mut().zip(&self.radius_lists) {
            *t = RadiusTest::new(l.re + self.skin);
        }
        (tests, self.radius_lists.len())
    }

    /// Empties every radius list for a new listing.
    fn reset_radius_lists(&mut self) {
        for l in &mut self.radius_lists {
            l.start.clear();
            l.start.push(0);
            l.j.clear();
        }
    }

    /// Appends one chunk's radius lists.
    fn append_radius(lists: &mut [RadiusList], ch: &ChunkLists) {
        for (k, l) in lists.iter_mut().enumerate() {
            l.j.extend_from_slice(&ch.rj[k]);
            push_offsets(&mut l.start, &ch.rcount[k]);
        }
    }

    /// Lists every registered radius at the build positions, in one pass over the full list
    /// (the same classification as [`Neighbours::rebuild`]'s).
    fn index_all(&mut self) {
        let n = self.len();
        let (tests, nl) = self.radius_tests();
        if nl == 0 || n == 0 {
            return;
        }
        self.reset_radius_lists();
        let tests = &tests[..nl];
        let Self {
            offsets,
            j: jn,
            build_pos: pos,
            radius_lists,
            chunks,
            ..
        } = self;
        let (offsets, jn, pos) = (&*offsets, &*jn, &*pos);
        for_chunks(
            n,
            chunks,
            |i, ch| {
                let pi = pos[i];
                let before = ch.radius_lens();
                for &j in &jn[offsets[i] as usize..offsets[i + 1] as usize] {
                    ch.classify(tests, j, (pos[j as usize] - pi).norm_squared());
                }
                ch.close_radius(nl, &before);
            },
            |ch| Self::append_radius(radius_lists, ch),
        );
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

    /// Whether the full list holds every pair closer than `r` (m) at the positions `pos`
    /// (for instance those after the step's last move, beyond the last refresh): true when
    /// the list is built for `pos.len()` particles and no particle has moved more than
    /// `(re_max + skin - r) / 2` since the build, so a pair closer than `r` now was closer
    /// than the list's cutoff then.
    pub fn complete_within(&self, pos: &[Vec2], r: Real) -> bool {
        let slack = 0.5 * (self.re_max + self.skin - r);
        if self.build_pos.len() != pos.len() || !(slack > 0.0) {
            return false;
        }
        let lim2 = slack * slack * (1.0 - 1e-9);
        pos.iter()
            .zip(&self.build_pos)
            .all(|(a, b)| (a - b).norm_squared() < lim2)
    }

    /// Full rebuild from the cell list: the full list and every radius list in one pass
    /// over the candidates (module header, one pass per build).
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
        self.offsets.push(0);
        self.j.clear();
        self.reset_radius_lists();
        if n == 0 {
            return;
        }
        self.grid.build(pos, cutoff);
        let (tests, nl) = self.radius_tests();
        let tests = &tests[..nl];
        let Self {
            offsets,
            j: jn,
            grid,
            radius_lists,
            chunks,
            ..
        } = self;
        let grid = &*grid;
        for_chunks(
            n,
            chunks,
            |i, ch| {
                let pi = pos[i];
                let (s, before) = (ch.j.len(), ch.radius_lens());
                grid.for_each_candidate(&pi, |j, pj| {
                    let d2 = (pj - pi).norm_squared();
                    if j as usize != i && d2 < cut2 {
                        ch.j.push(j);
                        ch.classify(tests, j, d2);
                    }
                });
                ch.count.push((ch.j.len() - s) as u32);
                ch.close_radius(nl, &before);
            },
            |ch| {
                jn.extend_from_slice(&ch.j);
                push_offsets(offsets, &ch.count);
                Self::append_radius(radius_lists, ch);
            },
        );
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

    /// Takes `pos` as the positions of the pair geometry for the existing pairs (the lists
    /// stay those of the last rebuild).
    pub fn refresh(&mut self, pos: &[Vec2]) {
        debug_assert_eq!(pos.len(), self.len());
        self.pos.clear();
        self.pos.extend_from_slice(pos);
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
mod tests;
