//! Compressed-sparse-row storage for the (symmetric) pressure Poisson matrix.

use super::Real;

/// Square sparse matrix in compressed sparse row form, full storage (both
/// triangles), columns sorted ascending within each row, diagonal present.
///
/// Because storage is full and the matrix is symmetric, the same three arrays
/// are also a valid compressed-sparse-*column* description of the matrix; the
/// Cholesky path relies on that to hand the data to faer without a transpose.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct CsrMatrix {
    /// Number of rows (= number of columns).
    pub n: usize,
    /// Row start offsets into `col`/`val`; length `n + 1` once all rows are pushed.
    pub row_ptr: Vec<usize>,
    /// Column index of each stored entry.
    pub col: Vec<u32>,
    /// Value of each stored entry.
    pub val: Vec<Real>,
}

/// `sum_k vals[k] * x[cols[k]]` with four interleaved partial sums combined in a fixed
/// tree: the fixed order keeps results bit-reproducible, and the four independent
/// chains hide the latency of the multiply-adds (a PPE row has ~30 entries, so a single
/// accumulator makes the sum latency-bound; measured in docs/performance.md).
///
/// `x` is read without bounds checks: the checks cost 12% of the instructions of a whole
/// still-water step (the PCG products are half of it; docs/performance.md), and the callers
/// prove the bound once per matrix instead of once per entry.
///
/// # Safety
/// Every entry of `cols` is `< x.len()`.
#[inline]
pub(crate) unsafe fn sparse_dot(cols: &[u32], vals: &[Real], x: &[Real]) -> Real {
    debug_assert!(cols.iter().all(|&c| (c as usize) < x.len()));
    // SAFETY: the caller guarantees every column is in range.
    let g = |c: u32| unsafe { *x.get_unchecked(c as usize) };
    let mut s = [0.0; 4];
    let cc = cols.chunks_exact(4);
    let cv = vals.chunks_exact(4);
    let (rc, rv) = (cc.remainder(), cv.remainder());
    for (c, v) in cc.zip(cv) {
        s[0] += v[0] * g(c[0]);
        s[1] += v[1] * g(c[1]);
        s[2] += v[2] * g(c[2]);
        s[3] += v[3] * g(c[3]);
    }
    for (&c, &v) in rc.iter().zip(rv) {
        s[0] += v * g(c);
    }
    (s[0] + s[1]) + (s[2] + s[3])
}

impl CsrMatrix {
    /// Empties the matrix and sets its size to `n` (keeps capacity; `row_ptr = [0]`).
    pub fn clear(&mut self, n: usize) {
        self.n = n;
        self.row_ptr.clear();
        self.row_ptr.push(0);
        self.col.clear();
        self.val.clear();
    }

    /// Appends one row; `entries` must have strictly ascending columns `< n`.
    pub fn push_row(&mut self, entries: &[(u32, Real)]) {
        if self.row_ptr.is_empty() {
            // `Default` leaves `row_ptr` empty; make push_row usable right away.
            self.row_ptr.push(0);
        }
        debug_assert!(
            self.row_ptr.len() <= self.n,
            "push_row: more than n = {} rows",
            self.n
        );
        debug_assert!(
            entries.windows(2).all(|w| w[0].0 < w[1].0),
            "push_row: columns must be strictly ascending"
        );
        debug_assert!(
            entries.iter().all(|&(c, _)| (c as usize) < self.n),
            "push_row: column index out of range"
        );
        for &(c, v) in entries {
            self.col.push(c);
            self.val.push(v);
        }
        self.row_ptr.push(self.col.len());
    }

    /// Number of stored entries.
    #[inline]
    pub fn nnz(&self) -> usize {
        self.col.len()
    }

    /// Checks the structural invariants (row count, monotone `row_ptr`, sorted
    /// in-range columns, diagonal present). Intended for debug assertions/tests.
    pub fn is_well_formed(&self) -> bool {
        if self.row_ptr.len() != self.n + 1 && !(self.n == 0 && self.row_ptr.is_empty()) {
            return false;
        }
        if self.n == 0 {
            return self.col.is_empty() && self.val.is_empty();
        }
        if self.row_ptr[0] != 0
            || self.row_ptr[self.n] != self.col.len()
            || self.col.len() != self.val.len()
        {
            return false;
        }
        for i in 0..self.n {
            let (s, e) = (self.row_ptr[i], self.row_ptr[i + 1]);
            if s > e {
                return false;
            }
            let cols = &self.col[s..e];
            if !cols.windows(2).all(|w| w[0] < w[1]) {
                return false;
            }
            if cols.last().is_some_and(|&c| c as usize >= self.n) {
                return false;
            }
            if cols.binary_search(&(i as u32)).is_err() {
                return false;
            }
        }
        true
    }

    /// Whether every stored column index is `< n`: the bound the unchecked products rely on.
    pub fn columns_in_range(&self) -> bool {
        self.col.iter().all(|&c| (c as usize) < self.n)
    }

    /// `y = A x`. Sequential, fixed summation order (bit-reproducible).
    ///
    /// # Panics
    /// If `x` or `y` does not have length `n`, or a column index is `>= n`.
    pub fn mul_vec_into(&self, x: &[Real], y: &mut [Real]) {
        assert!(
            self.columns_in_range(),
            "mul_vec_into: column index out of range"
        );
        // SAFETY: the columns were just checked.
        unsafe { self.mul_vec_unchecked(x, y) }
    }

    /// [`CsrMatrix::mul_vec_into`] without the column check, for callers that made it once
    /// for many products (the PCG loop).
    ///
    /// # Panics
    /// If `x` or `y` does not have length `n`.
    ///
    /// # Safety
    /// [`CsrMatrix::columns_in_range`] holds.
    pub(crate) unsafe fn mul_vec_unchecked(&self, x: &[Real], y: &mut [Real]) {
        assert_eq!(x.len(), self.n, "mul_vec_into: x has wrong length");
        assert_eq!(y.len(), self.n, "mul_vec_into: y has wrong length");
        for (i, yi) in y.iter_mut().enumerate() {
            let (s, e) = (self.row_ptr[i], self.row_ptr[i + 1]);
            // SAFETY: columns < n = x.len() (the caller's contract and the assert above).
            *yi = unsafe { sparse_dot(&self.col[s..e], &self.val[s..e], x) };
        }
    }

    /// Writes the diagonal into `d` (0 where a diagonal entry is missing).
    ///
    /// # Panics
    /// If `d` does not have length `n`.
    pub fn diagonal_into(&self, d: &mut [Real]) {
        assert_eq!(d.len(), self.n, "diagonal_into: d has wrong length");
        for (i, di) in d.iter_mut().enumerate() {
            *di = self.get(i, i);
        }
    }

    /// Entry `(i, j)`, 0 if not stored (binary search in row `i`).
    pub fn get(&self, i: usize, j: usize) -> Real {
        let (s, e) = (self.row_ptr[i], self.row_ptr[i + 1]);
        match self.col[s..e].binary_search(&(j as u32)) {
            Ok(k) => self.val[s + k],
            Err(_) => 0.0,
        }
    }

    /// Dense copy of the matrix (for tests and debugging of small systems).
    pub fn to_dense(&self) -> nalgebra::DMatrix<Real> {
        let mut m = nalgebra::DMatrix::<Real>::zeros(self.n, self.n);
        for i in 0..self.n {
            for k in self.row_ptr[i]..self.row_ptr[i + 1] {
                m[(i, self.col[k] as usize)] += self.val[k];
            }
        }
        m
    }

    /// True if every stored `a_ij` has a partner `a_ji` with
    /// `|a_ij - a_ji| <= tol * max(|a_ij|, |a_ji|)` (a missing partner counts as 0,
    /// so the pattern must be symmetric unless the lone entry is exactly 0).
    /// The tolerance is relative because Poisson matrices scale like `1/dx^2`.
    pub fn is_symmetric(&self, tol: Real) -> bool {
        for i in 0..self.n {
            for k in self.row_ptr[i]..self.row_ptr[i + 1] {
                let j = self.col[k] as usize;
                if j <= i {
                    continue; // each pair is checked once, from its upper entry
                }
                let a = self.val[k];
                let b = self.get(j, i);
                // Written so that a NaN anywhere makes the pair fail.
                let close = (a - b).abs() <= tol * a.abs().max(b.abs());
                if !close {
                    return false;
                }
            }
            // Lower entries without an upper partner are caught here.
            for k in self.row_ptr[i]..self.row_ptr[i + 1] {
                let j = self.col[k] as usize;
                if j < i && self.val[k] != 0.0 {
                    let (s, e) = (self.row_ptr[j], self.row_ptr[j + 1]);
                    if self.col[s..e].binary_search(&(i as u32)).is_err() {
                        return false;
                    }
                }
            }
        }
        true
    }
}

#[cfg(test)]
mod tests {
    use super::super::testing::*;
    use super::*;

    #[test]
    fn linalg_csr_push_clear_and_structure() {
        let mut a = CsrMatrix::default();
        a.clear(3);
        a.push_row(&[(0, 2.0), (1, -1.0)]);
        a.push_row(&[(0, -1.0), (1, 2.0), (2, -1.0)]);
        a.push_row(&[(1, -1.0), (2, 2.0)]);
        assert!(a.is_well_formed());
        assert_eq!(a.row_ptr, vec![0, 2, 5, 7]);
        assert_eq!(a.nnz(), 7);
        assert!(a.is_symmetric(0.0));
        let mut d = vec![0.0; 3];
        a.diagonal_into(&mut d);
        assert_eq!(d, vec![2.0, 2.0, 2.0]);
        let cap = a.col.capacity();
        a.clear(2);
        assert_eq!(a.row_ptr, vec![0]);
        assert!(a.col.is_empty() && a.col.capacity() == cap);
    }

    #[test]
    fn linalg_csr_mul_vec_matches_dense() {
        for a in [five_point(7, 5), nine_point(6, 6), jittered(8, 7, 3)] {
            assert!(a.is_well_formed());
            let mut rng = Lcg(11);
            let x: Vec<Real> = (0..a.n).map(|_| rng.next_f64() - 0.5).collect();
            let mut y = vec![0.0; a.n];
            a.mul_vec_into(&x, &mut y);
            let yd = a.to_dense() * nalgebra::DVector::from_column_slice(&x);
            for i in 0..a.n {
                assert!((y[i] - yd[i]).abs() <= 1e-12 * (1.0 + yd[i].abs()));
            }
        }
    }

    #[test]
    fn linalg_csr_is_symmetric_detects_asymmetry() {
        let mut a = jittered(6, 6, 5);
        assert!(a.is_symmetric(1e-14));
        // Perturb one off-diagonal value.
        let k = a.row_ptr[3] + 1;
        a.val[k] *= 1.001;
        assert!(!a.is_symmetric(1e-6));
        assert!(a.is_symmetric(1e-2));
        // Structurally asymmetric matrix.
        let mut b = CsrMatrix::default();
        b.clear(2);
        b.push_row(&[(0, 1.0), (1, 0.5)]);
        b.push_row(&[(1, 1.0)]);
        assert!(!b.is_symmetric(1e-3));
        let mut c = CsrMatrix::default();
        c.clear(2);
        c.push_row(&[(0, 1.0)]);
        c.push_row(&[(0, 0.5), (1, 1.0)]);
        assert!(!c.is_symmetric(1e-3));
    }
}
