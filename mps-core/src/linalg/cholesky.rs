//! Sparse direct solve through faer's supernodal/simplicial `L Lᵀ` factorisation.
//!
//! The CSR matrix is stored in full (both triangles) and is symmetric, so its
//! `row_ptr`/`col`/`val` arrays are, verbatim, the CSC description of the same
//! matrix. We therefore hand `col` to faer as the CSC row indices without any
//! copy; only `row_ptr` has to be narrowed to `u32` because faer wants one index
//! type for both arrays.

use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::sparse::linalg::cholesky::{
    factorize_symbolic_cholesky, CholeskySymbolicParams, SymbolicCholesky, SymmetricOrdering,
};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
use faer::{Conj, MatMut, Par, Side};

use super::{CsrMatrix, LinearSolveError, Real};

/// Reusable faer Cholesky state. Everything except the symbolic analysis
/// (which depends on the sparsity pattern, new every time step) is kept and
/// only grown, so steady-state solves do not reallocate these buffers.
#[derive(Default)]
pub(crate) struct FaerCholesky {
    /// `row_ptr` narrowed to u32 (faer needs the same index type as `col`).
    col_ptr: Vec<u32>,
    /// Numerical values of the factor, length `symbolic.len_val()`.
    l_values: Vec<Real>,
    /// Scratch memory for numeric factorisation and solve.
    scratch: Scratch,
}

/// Grow-only faer scratch buffer.
#[derive(Default)]
struct Scratch {
    mem: Option<MemBuffer>,
    size: usize,
    align: usize,
}

impl Scratch {
    /// Returns a buffer that fits `req`, reallocating only if it does not fit
    /// (with 25 % headroom so that the slowly drifting pattern of successive
    /// steps rarely reallocates).
    fn get(&mut self, req: StackReq) -> &mut MemBuffer {
        let size = req.size_bytes();
        let align = req.align_bytes();
        if self.mem.is_none() || size > self.size || align > self.align {
            let new_size = size.max(self.size) + size / 4;
            let new_align = align.max(self.align);
            // StackReq::new_aligned::<u8> takes a byte count.
            self.mem = Some(MemBuffer::new(StackReq::new_aligned::<u8>(
                new_size, new_align,
            )));
            self.size = new_size;
            self.align = new_align;
        }
        self.mem.as_mut().expect("allocated above")
    }
}

impl FaerCholesky {
    /// Solves `A x = b` (the caller has already checked finiteness, sizes and
    /// `n > 0`). Overwrites `x` with the solution.
    pub(crate) fn solve(
        &mut self,
        a: &CsrMatrix,
        b: &[Real],
        x: &mut [Real],
    ) -> Result<(), LinearSolveError> {
        let n = a.n;
        let nnz = a.col.len();
        // u32 indices: 4e9 stored entries is far beyond any 2-D MPS run.
        assert!(
            nnz <= u32::MAX as usize && n <= u32::MAX as usize,
            "matrix too large for u32 indices"
        );
        self.col_ptr.clear();
        self.col_ptr.extend(a.row_ptr.iter().map(|&p| p as u32));

        // `new_checked` validates the pattern (sorted, in-range); O(nnz), cheap
        // next to the factorisation, and turns a malformed matrix into a clear panic.
        let sym = SymbolicSparseColMatRef::new_checked(n, n, &self.col_ptr, None, &a.col);
        let mat = SparseColMatRef::new(sym, &a.val);

        // Only the lower triangle (row >= col in CSC terms) is read.
        let side = Side::Lower;
        let symbolic: SymbolicCholesky<u32> = factorize_symbolic_cholesky(
            sym,
            side,
            SymmetricOrdering::Amd,
            CholeskySymbolicParams::default(),
        )
        // The error enum has no "out of memory"/"index overflow" variant; the
        // brief maps every faer failure to NotPositiveDefinite.
        .map_err(|_| LinearSolveError::NotPositiveDefinite)?;

        let par = Par::Seq;
        let req = StackReq::or(
            symbolic.factorize_numeric_llt_scratch::<Real>(par, Default::default()),
            symbolic.solve_in_place_scratch::<Real>(1, par),
        );
        let mem = self.scratch.get(req);

        self.l_values.clear();
        self.l_values.resize(symbolic.len_val(), 0.0);
        let llt = symbolic
            .factorize_numeric_llt::<Real>(
                &mut self.l_values,
                mat,
                side,
                // Zero regularisation: a non-positive pivot is reported, not patched.
                Default::default(),
                par,
                MemStack::new(mem),
                Default::default(),
            )
            .map_err(|_| LinearSolveError::NotPositiveDefinite)?;

        x.copy_from_slice(b);
        let rhs = MatMut::from_column_major_slice_mut(x, n, 1);
        llt.solve_in_place_with_conj(Conj::No, rhs, par, MemStack::new(mem));
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::super::testing::*;
    use super::super::*;

    fn params() -> LinearSolverParams {
        LinearSolverParams {
            kind: LinearSolverKind::Cholesky,
            ..Default::default()
        }
    }

    #[test]
    fn linalg_cholesky_matches_dense() {
        let mut solver = LinearSolver::new();
        for (name, a) in test_matrices() {
            let b = rhs(a.n, 7);
            let xd = solve_dense(&a, &b).expect("dense reference must succeed");
            let mut x = vec![0.0; a.n];
            let info = solver.solve(&a, &b, &mut x, &params()).unwrap();
            assert_eq!(info.kind, LinearSolverKind::Cholesky);
            assert_eq!(info.iterations, 0);
            assert!(
                info.rel_residual < 1e-12,
                "{name}: residual {}",
                info.rel_residual
            );
            let e = rel_diff(&x, &xd);
            assert!(e < 1e-8, "{name}: rel diff to dense {e:e}");
        }
    }

    #[test]
    fn linalg_cholesky_reuse_across_sizes() {
        // Buffers shrink/grow correctly when the system size changes.
        let mut solver = LinearSolver::new();
        for &(nx, ny) in &[(20, 20), (30, 25), (5, 4), (20, 20)] {
            let a = jittered(nx, ny, nx as u64);
            let b = rhs(a.n, 3);
            let mut x = vec![0.0; a.n];
            let info = solver.solve(&a, &b, &mut x, &params()).unwrap();
            assert!(info.rel_residual < 1e-12);
            assert!(rel_diff(&x, &solve_dense(&a, &b).unwrap()) < 1e-8);
        }
    }

    #[test]
    fn linalg_cholesky_not_positive_definite() {
        let mut a = five_point(6, 6);
        // Negative diagonal entry deep inside the matrix.
        let i = 17;
        let k = a.row_ptr[i]
            + a.col[a.row_ptr[i]..a.row_ptr[i + 1]]
                .binary_search(&(i as u32))
                .unwrap();
        a.val[k] = -4.0;
        let b = rhs(a.n, 1);
        let mut x = vec![0.0; a.n];
        let err = LinearSolver::new()
            .solve(&a, &b, &mut x, &params())
            .unwrap_err();
        assert!(
            matches!(err, LinearSolveError::NotPositiveDefinite),
            "{err:?}"
        );

        // Indefinite with a positive diagonal: only the factorisation can tell.
        let mut a = CsrMatrix::default();
        a.clear(2);
        a.push_row(&[(0, 1.0), (1, 2.0)]);
        a.push_row(&[(0, 2.0), (1, 1.0)]);
        let err = LinearSolver::new()
            .solve(&a, &[1.0, 1.0], &mut [0.0; 2], &params())
            .unwrap_err();
        assert!(
            matches!(err, LinearSolveError::NotPositiveDefinite),
            "{err:?}"
        );
    }

    #[test]
    fn linalg_cholesky_deterministic() {
        let a = jittered(25, 25, 9);
        let b = rhs(a.n, 4);
        let mut x1 = vec![0.0; a.n];
        let mut x2 = vec![1.0; a.n];
        LinearSolver::new()
            .solve(&a, &b, &mut x1, &params())
            .unwrap();
        let mut s = LinearSolver::new();
        s.solve(&a, &b, &mut x2, &params()).unwrap();
        s.solve(&a, &b, &mut x2, &params()).unwrap();
        assert!(x1.iter().zip(&x2).all(|(p, q)| p.to_bits() == q.to_bits()));
    }
}
