//! Zero-fill incomplete Cholesky factors `A ≈ L Lᵀ` for the PCG preconditioner:
//! IC(0) and the modified (relaxed) MIC(0).
//!
//! Both keep the lower pattern of `A` (Meijerink & van der Vorst 1977, Math. Comp.
//! 31:148-162). IC(0) drops the fill outside it; MIC(0) subtracts `omega` times every
//! dropped fill entry from the diagonals of its row and its column, so that for
//! `omega = 1` the factor keeps the row sums, `L Lᵀ e = A e` (Gustafsson 1978, BIT
//! 18:142-156; the relaxed form with `0 < omega < 1`, Axelsson & Lindskog 1986, Numer. Math.
//! 48:479-498). On the MPS pressure Poisson matrix, an M-matrix with a Dirichlet surface,
//! this cuts the CG iterations of the moving cases by about a third
//! (docs/performance.md, "Modified incomplete Cholesky").
//!
//! IC(0) is computed row by row (left-looking); MIC(0) column by column
//! (right-looking), because the fill an elimination step drops lands in rows that a
//! row-by-row sweep has not reached yet. Both run in a fixed order, so a given input
//! gives the same bits on every run.

use super::csr::sparse_dot;
use super::{CsrMatrix, Real};

/// Diagonal shifts tried, in order, when IC(0) meets a non-positive pivot:
/// the factorisation is redone on `A + alpha * diag(A)`. If all fail, Jacobi is used.
pub(crate) const IC0_SHIFTS: [Real; 5] = [0.0, 1e-3, 1e-2, 1e-1, 1.0];

/// Incomplete Cholesky factor `L` (zero fill on the lower pattern of `A`, IC(0) or MIC(0)):
/// strict lower part in CSR plus the reciprocal of its diagonal.
#[derive(Default)]
pub(crate) struct IncompleteCholesky {
    ptr: Vec<usize>,
    col: Vec<u32>,
    val: Vec<Real>,
    /// `L_ii`.
    diag: Vec<Real>,
    /// `1 / L_ii`.
    inv_diag: Vec<Real>,
    /// Dense scatter row (all zeros between rows).
    work: Vec<Real>,
    /// `Lᵀ` strict upper part in CSR (row i holds `L_ji`, j > i), so the backward
    /// substitution is a gather like the forward one instead of a scatter whose
    /// stores and loads form one long dependency chain.
    ut_ptr: Vec<usize>,
    ut_col: Vec<u32>,
    ut_val: Vec<Real>,
    /// Fill cursor per row of `Lᵀ` while transposing.
    ut_next: Vec<usize>,
    /// Position in `val` of each entry of `ut_col` (MIC(0): column access to `L`).
    ut_pos: Vec<u32>,
    /// MIC(0): the place of each row in the current column (`u32::MAX` outside it).
    slot: Vec<u32>,
    /// MIC(0): the current column's values `L_jk` and, per entry, the sum of the
    /// `L_ik` whose fill `(i, j)` lies inside the pattern.
    col_val: Vec<Real>,
    matched: Vec<Real>,
}

impl IncompleteCholesky {
    /// Copies the strict lower pattern and values of `a` (diagonal into `diag`).
    /// Requires sorted columns and a present diagonal (checked by the caller).
    fn load_pattern(&mut self, a: &CsrMatrix) {
        let n = a.n;
        self.ptr.clear();
        self.col.clear();
        self.val.clear();
        self.diag.clear();
        self.diag.resize(n, 0.0);
        self.inv_diag.clear();
        self.inv_diag.resize(n, 0.0);
        self.work.clear();
        self.work.resize(n, 0.0);
        self.ptr.push(0);
        for i in 0..n {
            // Sorted columns: the strict lower part is the prefix below column i, copied as
            // one slice (element-wise pushes cost 3% of a still-water run).
            let (s, e) = (a.row_ptr[i], a.row_ptr[i + 1]);
            let cols = &a.col[s..e];
            let lower = cols.partition_point(|&c| (c as usize) < i);
            self.col.extend_from_slice(&cols[..lower]);
            self.val.extend_from_slice(&a.val[s..s + lower]);
            if cols.get(lower).is_some_and(|&c| c as usize == i) {
                self.diag[i] = a.val[s + lower];
            }
            self.ptr.push(self.col.len());
        }
    }

    /// Factorises `a` in place of the loaded pattern: IC(0) for `modified = None`,
    /// MIC(0) with relaxation `omega` for `Some(omega)`. Tries the shifts in
    /// [`IC0_SHIFTS`] and returns false if all of them break down.
    pub(crate) fn factor(&mut self, a: &CsrMatrix, modified: Option<Real>) -> bool {
        for &alpha in &IC0_SHIFTS {
            if self.attempt(a, alpha, modified) {
                self.fill_transpose_values();
                return true;
            }
        }
        false
    }

    /// One factorisation of `A + alpha diag(A)`: the pattern and its column index (the
    /// pattern's transpose, read by MIC(0) and by the backward substitution), then IC(0)
    /// or MIC(0). False on a breakdown.
    fn attempt(&mut self, a: &CsrMatrix, alpha: Real, modified: Option<Real>) -> bool {
        self.load_pattern(a);
        self.build_column_index();
        match modified {
            None => self.try_factor(alpha),
            Some(omega) => self.try_factor_modified(alpha, omega),
        }
    }

    /// One factorisation attempt without a diagonal shift (tests of the shift fallback).
    #[cfg(test)]
    pub(crate) fn factor_unshifted(&mut self, a: &CsrMatrix, modified: Option<Real>) -> bool {
        self.attempt(a, 0.0, modified)
    }

    /// Fills `ut_ptr`, `ut_col` and `ut_pos`: for each column k of `L`, its rows
    /// i > k in ascending order (counting sort by column: a fixed order) and the positions
    /// of `L_ik` in `val`.
    fn build_column_index(&mut self) {
        let n = self.diag.len();
        self.ut_ptr.clear();
        self.ut_ptr.resize(n + 1, 0);
        for &j in &self.col {
            self.ut_ptr[j as usize + 1] += 1;
        }
        for i in 0..n {
            self.ut_ptr[i + 1] += self.ut_ptr[i];
        }
        let nnz = self.col.len();
        self.ut_col.clear();
        self.ut_col.resize(nnz, 0);
        self.ut_pos.clear();
        self.ut_pos.resize(nnz, 0);
        self.ut_next.clear();
        self.ut_next.extend_from_slice(&self.ut_ptr[..n]);
        for i in 0..n {
            for idx in self.ptr[i]..self.ptr[i + 1] {
                let j = self.col[idx] as usize;
                let dst = self.ut_next[j];
                self.ut_next[j] += 1;
                self.ut_col[dst] = i as u32;
                self.ut_pos[dst] = idx as u32;
            }
        }
    }

    /// Row-oriented IC(0) of `A + alpha diag(A)`:
    /// `L_ik = (a_ik - sum_{m<k} L_im L_km) / L_kk` over the pattern of row i,
    /// `L_ii = sqrt(a_ii (1+alpha) - sum_k L_ik^2)`.
    /// Row i of L is scattered into `work` so the inner sum runs over row k's
    /// pattern only; entries outside row i's pattern read 0 (the zero-fill drop).
    fn try_factor(&mut self, alpha: Real) -> bool {
        let n = self.diag.len();
        assert_eq!(self.work.len(), n, "IC(0): scatter row of the wrong length");
        for i in 0..n {
            let (s, e) = (self.ptr[i], self.ptr[i + 1]);
            for idx in s..e {
                let k = self.col[idx] as usize;
                let mut acc = self.val[idx];
                let (ks, ke) = (self.ptr[k], self.ptr[k + 1]);
                for (&c, &v) in self.col[ks..ke].iter().zip(&self.val[ks..ke]) {
                    // SAFETY: the columns of L are `< n` (`load_pattern` keeps `j < i < n`)
                    // and `work` has length n (asserted above). Unchecked, a still-water run
                    // takes 3.6% fewer instructions in all (docs/performance.md).
                    acc -= unsafe { *self.work.get_unchecked(c as usize) } * v;
                }
                let lik = acc * self.inv_diag[k];
                self.val[idx] = lik;
                self.work[k] = lik;
            }
            let a_ii = self.diag[i] * (1.0 + alpha);
            let mut d = a_ii;
            for idx in s..e {
                d -= self.val[idx] * self.val[idx];
                self.work[self.col[idx] as usize] = 0.0;
            }
            // A tiny pivot relative to a_ii would make the preconditioner
            // explode; treat it as a breakdown too. NaN fails this test as well.
            if !d.is_finite() || d <= 1e-12 * a_ii {
                // Leave `work` zeroed (done above) for the next attempt.
                return false;
            }
            let l = d.sqrt();
            self.diag[i] = l;
            self.inv_diag[i] = 1.0 / l;
        }
        true
    }

    /// Column-oriented MIC(0) of `A + alpha diag(A)` with relaxation `omega`. Column k:
    /// `L_kk = sqrt(d_k)`, `L_ik = a_ik / L_kk` for the rows i > k of its pattern; then
    /// every pair j < i of those rows updates `a_ij -= L_ik L_jk` if `(i, j)` is in the
    /// pattern, else the fill is dropped and `d_i, d_j -= omega L_ik L_jk`; and
    /// `d_i -= L_ik^2`. The dropped fill of row i is summed as `L_ik (sum_j L_jk - sum of
    /// the matched L_jk)`, so the pass over the pattern of row i touches only its entries
    /// right of column k.
    fn try_factor_modified(&mut self, alpha: Real, omega: Real) -> bool {
        const OUTSIDE: u32 = u32::MAX;
        let n = self.diag.len();
        let longest = (0..n)
            .map(|k| self.ut_ptr[k + 1] - self.ut_ptr[k])
            .max()
            .unwrap_or(0);
        self.slot.clear();
        self.slot.resize(n, OUTSIDE);
        self.col_val.clear();
        self.col_val.resize(longest, 0.0);
        self.matched.clear();
        self.matched.resize(longest, 0.0);
        // `inv_diag` holds a_ii (1 + alpha) for the pivot test until row i is pivoted;
        // `diag` accumulates d_i.
        for (w, d) in self.inv_diag.iter_mut().zip(self.diag.iter_mut()) {
            *d *= 1.0 + alpha;
            *w = *d;
        }
        let (ptr, col, val) = (&self.ptr[..], &self.col[..], &mut self.val[..]);
        let (ut_ptr, ut_col, ut_pos) = (&self.ut_ptr[..], &self.ut_col[..], &self.ut_pos[..]);
        let (diag, inv_diag, slot) = (
            &mut self.diag[..],
            &mut self.inv_diag[..],
            &mut self.slot[..],
        );
        for k in 0..n {
            let d = diag[k];
            // A tiny pivot relative to a_kk would make the preconditioner explode; treat
            // it as a breakdown too. NaN fails this test as well.
            if !d.is_finite() || d <= 1e-12 * inv_diag[k] {
                return false;
            }
            let l = d.sqrt();
            let inv = 1.0 / l;
            diag[k] = l;
            inv_diag[k] = inv;
            let (cs, ce) = (ut_ptr[k], ut_ptr[k + 1]);
            let len = ce - cs;
            let (rows, pos) = (&ut_col[cs..ce], &ut_pos[cs..ce]);
            let (ljk, matched) = (&mut self.col_val[..len], &mut self.matched[..len]);
            for u in 0..len {
                let p = pos[u] as usize;
                val[p] *= inv;
                ljk[u] = val[p];
                matched[u] = 0.0;
                slot[rows[u] as usize] = u as u32;
            }
            // Sum of L_jk over the rows j of column k above the current row.
            let mut above = 0.0;
            for t in 0..len {
                let i = rows[t] as usize;
                let lik = ljk[t];
                // Entries (i, j) of row i right of column k (k < j < i): the fill of this
                // column that lands inside the pattern.
                let mut found = 0.0;
                let (ms, me) = (pos[t] as usize + 1, ptr[i + 1]);
                for (c, v) in col[ms..me].iter().zip(&mut val[ms..me]) {
                    // SAFETY: the columns of L are < n = slot.len() (`load_pattern` keeps
                    // j < i < n); a slot other than OUTSIDE is a place u < len.
                    let u = unsafe { *slot.get_unchecked(*c as usize) };
                    if u != OUTSIDE {
                        let u = u as usize;
                        let l_jk = unsafe { *ljk.get_unchecked(u) };
                        *v -= lik * l_jk;
                        found += l_jk;
                        unsafe { *matched.get_unchecked_mut(u) += lik };
                    }
                }
                diag[i] -= lik * lik + omega * lik * (above - found);
                above += lik;
            }
            // Row j's share of the dropped fill: L_jk times the L_ik of the rows below it
            // whose (i, j) is not in the pattern.
            let mut below = above;
            for u in 0..len {
                below -= ljk[u];
                let j = rows[u] as usize;
                diag[j] -= omega * ljk[u] * (below - matched[u]);
                slot[j] = OUTSIDE;
            }
        }
        true
    }

    /// The factor as a lower-triangular CSR matrix (each row: the strict lower entries, then
    /// `L_ii`), for a checkpoint of a preconditioner that may still be reused.
    pub(crate) fn to_csr(&self) -> CsrMatrix {
        let n = self.diag.len();
        let mut m = CsrMatrix {
            n,
            row_ptr: Vec::with_capacity(n + 1),
            col: Vec::with_capacity(self.col.len() + n),
            val: Vec::with_capacity(self.col.len() + n),
        };
        m.row_ptr.push(0);
        for i in 0..n {
            let (s, e) = (self.ptr[i], self.ptr[i + 1]);
            m.col.extend_from_slice(&self.col[s..e]);
            m.val.extend_from_slice(&self.val[s..e]);
            m.col.push(i as u32);
            m.val.push(self.diag[i]);
            m.row_ptr.push(m.col.len());
        }
        m
    }

    /// Loads a factor written by [`IncompleteCholesky::to_csr`]; the same bits as the factor
    /// it was taken from (`1 / L_ii` is recomputed as the factorisation computes it). False
    /// for a matrix that is not lower triangular with a finite positive diagonal.
    pub(crate) fn load_csr(&mut self, m: &CsrMatrix) -> bool {
        let n = m.n;
        if m.row_ptr.len() != n + 1 || !m.is_well_formed() {
            return false;
        }
        self.ptr.clear();
        self.col.clear();
        self.val.clear();
        self.diag.clear();
        self.inv_diag.clear();
        self.ptr.push(0);
        for i in 0..n {
            let (s, e) = (m.row_ptr[i], m.row_ptr[i + 1]);
            let d = m.val[e - 1];
            if m.col[e - 1] as usize != i || !(d.is_finite() && d > 0.0) {
                return false;
            }
            self.col.extend_from_slice(&m.col[s..e - 1]);
            self.val.extend_from_slice(&m.val[s..e - 1]);
            self.ptr.push(self.col.len());
            self.diag.push(d);
            self.inv_diag.push(1.0 / d);
        }
        self.work.clear();
        self.work.resize(n, 0.0);
        self.build_column_index();
        self.fill_transpose_values();
        true
    }

    /// `Lᵀ` by rows: the values of L in the column order of the index.
    fn fill_transpose_values(&mut self) {
        self.ut_val.clear();
        self.ut_val
            .extend(self.ut_pos.iter().map(|&p| self.val[p as usize]));
    }

    /// `z = (L Lᵀ)⁻¹ r`: forward substitution by rows of L, then backward
    /// substitution by columns of Lᵀ (i.e. rows of L, scattering).
    pub(crate) fn apply(&self, r: &[Real], z: &mut [Real]) {
        let n = self.diag.len();
        assert!(
            r.len() == n && z.len() == n,
            "IC(0) apply: wrong vector length"
        );
        // SAFETY (both loops): the columns of L are `j < i < n` (`load_pattern` keeps only
        // those) and those of Lᵀ are the row indices of L, `< n`; `z` has length n.
        for i in 0..n {
            let (s, e) = (self.ptr[i], self.ptr[i + 1]);
            let acc = r[i] - unsafe { sparse_dot(&self.col[s..e], &self.val[s..e], z) };
            z[i] = acc * self.inv_diag[i];
        }
        for i in (0..n).rev() {
            let (s, e) = (self.ut_ptr[i], self.ut_ptr[i + 1]);
            let acc = z[i] - unsafe { sparse_dot(&self.ut_col[s..e], &self.ut_val[s..e], z) };
            z[i] = acc * self.inv_diag[i];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::testing::*;
    use super::super::*;
    use super::*;

    /// `(L Lᵀ) x` from the stored factor (strict lower part plus diagonal).
    fn llt_times(ic: &IncompleteCholesky, x: &[Real]) -> Vec<Real> {
        let n = ic.diag.len();
        // y = Lᵀ x, then L y.
        let mut y: Vec<Real> = (0..n).map(|i| ic.diag[i] * x[i]).collect();
        for i in 0..n {
            for idx in ic.ptr[i]..ic.ptr[i + 1] {
                y[ic.col[idx] as usize] += ic.val[idx] * x[i];
            }
        }
        let mut z: Vec<Real> = (0..n).map(|i| ic.diag[i] * y[i]).collect();
        for i in 0..n {
            for idx in ic.ptr[i]..ic.ptr[i + 1] {
                z[i] += ic.val[idx] * y[ic.col[idx] as usize];
            }
        }
        z
    }

    /// The column-oriented factorisation with `omega = 0` is IC(0) by a different
    /// summation order: the naive twin of the row-oriented one. Agreement to 1e-12
    /// relative (the rounding of sums of about 10 terms of one sign).
    #[test]
    fn modified_factor_with_zero_relaxation_is_ic0() {
        for (name, a) in test_matrices() {
            let mut ic = IncompleteCholesky::default();
            assert!(ic.factor_unshifted(&a, None), "{name}");
            let (val, diag) = (ic.val.clone(), ic.diag.clone());
            let mut mic = IncompleteCholesky::default();
            assert!(mic.factor_unshifted(&a, Some(0.0)), "{name}");
            let scale = diag.iter().fold(0.0, |m: Real, d| m.max(d.abs()));
            for (p, q) in val.iter().zip(&mic.val).chain(diag.iter().zip(&mic.diag)) {
                assert!((p - q).abs() <= 1e-12 * scale, "{name}: {p} vs {q}");
            }
        }
    }

    /// With `omega = 1` every dropped fill entry goes to the diagonal, so the factor
    /// keeps the row sums: `L Lᵀ e = A e` up to rounding. IC(0) does not (the nine-point
    /// and jittered matrices drop fill), which shows the test can fail.
    #[test]
    fn modified_factor_with_unit_relaxation_keeps_row_sums() {
        for (name, a) in test_matrices() {
            let n = a.n;
            let e = vec![1.0; n];
            let mut ae = vec![0.0; n];
            a.mul_vec_into(&e, &mut ae);
            let scale = (0..n).fold(0.0, |m: Real, i| m.max(a.get(i, i)));
            let mut mic = IncompleteCholesky::default();
            assert!(mic.factor_unshifted(&a, Some(1.0)), "{name}");
            let got = llt_times(&mic, &e);
            for i in 0..n {
                assert!(
                    (got[i] - ae[i]).abs() <= 1e-12 * scale,
                    "{name} row {i}: {} vs {}",
                    got[i],
                    ae[i]
                );
            }
            let mut ic = IncompleteCholesky::default();
            assert!(ic.factor_unshifted(&a, None));
            let got = llt_times(&ic, &e);
            let worst = (0..n).fold(0.0, |m: Real, i| m.max((got[i] - ae[i]).abs()));
            // Every test matrix is a 2-D stencil in natural order, where IC(0) drops fill
            // (for the five-point one the (i+1, i+nx-1) entries), so its row sums differ.
            assert!(worst > 1e-3 * scale, "{name}: {worst}");
        }
    }

    /// MIC(0) needs fewer CG iterations than IC(0) on a 2-D Laplacian (condition number
    /// O(h^-1) against O(h^-2), Gustafsson 1978): on 60 x 60 nodes well below.
    #[test]
    fn modified_factor_needs_fewer_iterations_than_ic0() {
        let a = five_point(60, 60);
        let b = rhs(a.n, 7);
        let iters = |kind| {
            let p = LinearSolverParams {
                kind,
                rel_tol: 1e-8,
                ..Default::default()
            };
            let mut x = vec![0.0; a.n];
            let info = LinearSolver::new().solve(&a, &b, &mut x, &p).unwrap();
            assert_eq!(info.kind, kind);
            info.iterations
        };
        let (ic, mic) = (
            iters(LinearSolverKind::Ic0Cg),
            iters(LinearSolverKind::Mic0Cg),
        );
        assert!(4 * mic <= 3 * ic, "MIC(0) {mic} iterations, IC(0) {ic}");
    }

    /// Kershaw's matrix (SPD, not an M-matrix) breaks IC(0) without a shift; MIC(0)
    /// factors it and CG converges to the dense answer.
    #[test]
    fn modified_factor_on_kershaw_matrix() {
        let a = ic0_breakdown_matrix();
        let mut mic = IncompleteCholesky::default();
        assert!(mic.factor(&a, Some(0.97)));
        let b = rhs(a.n, 3);
        let mut x = vec![0.0; a.n];
        let p = LinearSolverParams {
            kind: LinearSolverKind::Mic0Cg,
            rel_tol: 1e-13,
            ..Default::default()
        };
        let info = LinearSolver::new().solve(&a, &b, &mut x, &p).unwrap();
        assert_eq!(info.kind, LinearSolverKind::Mic0Cg);
        assert!(rel_diff(&x, &solve_dense(&a, &b).unwrap()) < 1e-8);
    }
}
