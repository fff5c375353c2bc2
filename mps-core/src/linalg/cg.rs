//! Preconditioned conjugate gradient with IC(0), MIC(0) ([`super::ichol`]) or Jacobi
//! preconditioning.
//!
//! Everything here is sequential with a fixed summation order, so a given
//! input produces bit-identical output on every run.

use super::ichol::IncompleteCholesky;
use super::{CsrMatrix, LinearSolveError, Real};

/// Which preconditioner the CG actually ran with.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Precond {
    /// Incomplete Cholesky with zero fill.
    Ic0,
    /// Modified incomplete Cholesky with zero fill, relaxation `omega`.
    Mic0 { omega: Real },
    /// Diagonal scaling.
    Jacobi,
}

/// Outcome of a CG run (converged or not).
#[derive(Clone, Copy, Debug)]
pub(crate) struct CgOutcome {
    pub(crate) precond: Precond,
    pub(crate) iterations: usize,
    pub(crate) rel_residual: Real,
    pub(crate) converged: bool,
}

/// Scratch and preconditioner storage for PCG, reused across solves.
#[derive(Default)]
pub(crate) struct Pcg {
    ic: IncompleteCholesky,
    /// The incomplete factor `ic` holds, and the size it was built for (`None`: none).
    held: Option<(Precond, usize)>,
    inv_diag: Vec<Real>,
    r: Vec<Real>,
    z: Vec<Real>,
    p: Vec<Real>,
    q: Vec<Real>,
}

/// Dot product with a fixed summation order (4 interleaved partial sums,
/// combined in a fixed tree) — deterministic and reasonably fast.
#[inline]
pub(crate) fn dot(a: &[Real], b: &[Real]) -> Real {
    debug_assert_eq!(a.len(), b.len());
    let mut s = [0.0; 4];
    let ca = a.chunks_exact(4);
    let cb = b.chunks_exact(4);
    let (ra, rb) = (ca.remainder(), cb.remainder());
    for (x, y) in ca.zip(cb) {
        s[0] += x[0] * y[0];
        s[1] += x[1] * y[1];
        s[2] += x[2] * y[2];
        s[3] += x[3] * y[3];
    }
    for (x, y) in ra.iter().zip(rb) {
        s[0] += x * y;
    }
    (s[0] + s[1]) + (s[2] + s[3])
}

/// `x += alpha p`, `r -= alpha q`, and returns `|r|^2` of the updated `r`, summed in
/// exactly the order of [`dot`] (so the result has the bits of `dot(r, r)`): one pass over
/// the vectors instead of two.
#[inline]
fn update_and_norm2(x: &mut [Real], r: &mut [Real], p: &[Real], q: &[Real], alpha: Real) -> Real {
    let n = r.len();
    debug_assert!(x.len() == n && p.len() == n && q.len() == n);
    let mut s = [0.0; 4];
    let split = n - n % 4;
    let (xc, xr) = x.split_at_mut(split);
    let (rc, rr) = r.split_at_mut(split);
    for (((x4, r4), p4), q4) in xc
        .chunks_exact_mut(4)
        .zip(rc.chunks_exact_mut(4))
        .zip(p.chunks_exact(4))
        .zip(q.chunks_exact(4))
    {
        for l in 0..4 {
            x4[l] += alpha * p4[l];
            r4[l] -= alpha * q4[l];
            s[l] += r4[l] * r4[l];
        }
    }
    for (((xi, ri), &pi), &qi) in xr.iter_mut().zip(rr).zip(&p[split..]).zip(&q[split..]) {
        *xi += alpha * pi;
        *ri -= alpha * qi;
        s[0] += *ri * *ri;
    }
    (s[0] + s[1]) + (s[2] + s[3])
}

/// Euclidean norm via [`dot`].
#[inline]
pub(crate) fn norm(a: &[Real]) -> Real {
    dot(a, a).sqrt()
}

impl Pcg {
    /// Runs PCG on `A x = b` from the initial guess in `x` with the preconditioner
    /// `want` (IC(0) and MIC(0) fall back to Jacobi if they cannot be built). With `reuse`,
    /// an incomplete factor of the same kind and size built for an earlier matrix is kept
    /// instead of factorising `a`: still a fixed SPD preconditioner, so CG reaches the same
    /// tolerance (the caller decides when the unknowns are the same).
    /// The caller has checked sizes, finiteness, a positive diagonal and `|b| > 0`.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn solve(
        &mut self,
        a: &CsrMatrix,
        b: &[Real],
        x: &mut [Real],
        want: Precond,
        rel_tol: Real,
        max_iters: usize,
        reuse: bool,
    ) -> Result<CgOutcome, LinearSolveError> {
        let n = a.n;
        if !a.columns_in_range() {
            return Err(LinearSolveError::Malformed(
                "a column index is not below the matrix size",
            ));
        }
        let modified = match want {
            Precond::Ic0 => Some(None),
            Precond::Mic0 { omega } => Some(Some(omega)),
            Precond::Jacobi => None,
        };
        let precond = if reuse && self.held == Some((want, n)) {
            want
        } else if let Some(m) = modified.filter(|&m| self.ic.factor(a, m)) {
            let p = match m {
                None => Precond::Ic0,
                Some(omega) => Precond::Mic0 { omega },
            };
            self.held = Some((p, n));
            p
        } else {
            self.held = None;
            self.inv_diag.clear();
            self.inv_diag.resize(n, 0.0);
            a.diagonal_into(&mut self.inv_diag);
            for d in &mut self.inv_diag {
                *d = 1.0 / *d;
            }
            Precond::Jacobi
        };
        for v in [&mut self.r, &mut self.z, &mut self.p, &mut self.q] {
            v.clear();
            v.resize(n, 0.0);
        }
        let b_norm = norm(b);

        // r = b - A x
        self.true_residual(a, b, x);
        let mut rel = norm(&self.r) / b_norm;
        let mut iterations = 0;
        let mut converged = rel <= rel_tol;

        // Outer loop restarts CG from the true residual if the recursively
        // updated one claims convergence but the true one disagrees (drift).
        while !converged && iterations < max_iters {
            self.precondition(precond);
            self.p.copy_from_slice(&self.z);
            let mut rz = dot(&self.r, &self.z);
            while iterations < max_iters {
                // SAFETY: the columns were checked on entry.
                unsafe { a.mul_vec_unchecked(&self.p, &mut self.q) };
                let pq = dot(&self.p, &self.q);
                if !pq.is_finite() || !rz.is_finite() {
                    return Err(LinearSolveError::NonFinite);
                }
                if pq <= 0.0 {
                    // pᵀAp <= 0 for p != 0: A is not positive definite.
                    return Err(LinearSolveError::NotPositiveDefinite);
                }
                let alpha = rz / pq;
                let rr = update_and_norm2(x, &mut self.r, &self.p, &self.q, alpha);
                iterations += 1;
                rel = rr.sqrt() / b_norm;
                if rel <= rel_tol {
                    break;
                }
                self.precondition(precond);
                let rz_new = dot(&self.r, &self.z);
                let beta = rz_new / rz;
                rz = rz_new;
                for (p, &z) in self.p.iter_mut().zip(&self.z) {
                    *p = z + beta * *p;
                }
            }
            self.true_residual(a, b, x);
            rel = norm(&self.r) / b_norm;
            if !rel.is_finite() {
                return Err(LinearSolveError::NonFinite);
            }
            converged = rel <= rel_tol;
        }
        Ok(CgOutcome {
            precond,
            iterations,
            rel_residual: rel,
            converged,
        })
    }

    /// The incomplete factor held for reuse, as a lower-triangular matrix (see
    /// [`IncompleteCholesky::to_csr`]).
    pub(crate) fn held_factor(&self) -> Option<(Precond, CsrMatrix)> {
        self.held.map(|(p, _)| (p, self.ic.to_csr()))
    }

    /// Holds the factor `l` (from [`Pcg::held_factor`]) as the `want` preconditioner of the
    /// next reusing solve. False if `l` is not a valid factor.
    pub(crate) fn hold_factor(&mut self, want: Precond, l: &CsrMatrix) -> bool {
        self.held = None;
        if want == Precond::Jacobi || !self.ic.load_csr(l) {
            return false;
        }
        self.held = Some((want, l.n));
        true
    }

    /// `r = b - A x` (uses `q` as scratch for `A x`).
    fn true_residual(&mut self, a: &CsrMatrix, b: &[Real], x: &[Real]) {
        a.mul_vec_into(x, &mut self.q);
        for ((ri, &bi), &qi) in self.r.iter_mut().zip(b).zip(&self.q) {
            *ri = bi - qi;
        }
    }

    /// `z = M⁻¹ r`.
    fn precondition(&mut self, precond: Precond) {
        match precond {
            Precond::Ic0 | Precond::Mic0 { .. } => self.ic.apply(&self.r, &mut self.z),
            Precond::Jacobi => {
                for i in 0..self.r.len() {
                    self.z[i] = self.r[i] * self.inv_diag[i];
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::testing::*;
    use super::super::*;
    use super::*;

    fn params(kind: LinearSolverKind) -> LinearSolverParams {
        LinearSolverParams {
            kind,
            // Tight tolerance so the *solution* (not just the residual) matches
            // the dense reference to 1e-8 despite cond(A) ~ 1e2..1e3.
            rel_tol: 1e-13,
            ..Default::default()
        }
    }

    #[test]
    fn linalg_cg_ic0_and_jacobi_match_dense() {
        let mut solver = LinearSolver::new();
        for (name, a) in test_matrices() {
            let b = rhs(a.n, 5);
            let xd = solve_dense(&a, &b).unwrap();
            for kind in [
                LinearSolverKind::Ic0Cg,
                LinearSolverKind::Mic0Cg,
                LinearSolverKind::JacobiCg,
            ] {
                let mut x = vec![0.0; a.n];
                let info = solver.solve(&a, &b, &mut x, &params(kind)).unwrap();
                assert_eq!(info.kind, kind, "{name}");
                assert!(info.iterations > 0);
                assert!(info.rel_residual <= 1e-13);
                let e = rel_diff(&x, &xd);
                assert!(e < 1e-8, "{name} {kind:?}: rel diff {e:e}");
            }
        }
    }

    #[test]
    fn linalg_cg_refuses_a_column_out_of_range() {
        // The PCG products read x without bounds checks once the columns are proven < n:
        // a matrix that breaks the invariant is an error, never an out-of-bounds read.
        let (_, mut a) = test_matrices().remove(0);
        // The last entry of row 0 is an off-diagonal (columns ascend from the diagonal 0):
        // moving it past the end keeps the row sorted and the diagonal present.
        let last = a.row_ptr[1] - 1;
        assert!(a.col[last] > 0);
        a.col[last] = a.n as u32;
        let b = rhs(a.n, 5);
        let mut x = vec![0.0; a.n];
        let e = LinearSolver::new().solve(&a, &b, &mut x, &params(LinearSolverKind::Ic0Cg));
        assert!(matches!(e, Err(LinearSolveError::Malformed(_))), "{e:?}");
        let r = std::panic::catch_unwind(|| {
            let mut y = vec![0.0; a.n];
            a.mul_vec_into(&x, &mut y);
        });
        assert!(r.is_err(), "mul_vec_into checks the columns");
    }

    #[test]
    fn linalg_cg_agrees_with_cholesky() {
        let mut solver = LinearSolver::new();
        for (name, a) in test_matrices() {
            let b = rhs(a.n, 8);
            let mut xc = vec![0.0; a.n];
            let mut xi = vec![0.0; a.n];
            solver
                .solve(&a, &b, &mut xc, &params(LinearSolverKind::Cholesky))
                .unwrap();
            solver
                .solve(&a, &b, &mut xi, &params(LinearSolverKind::Ic0Cg))
                .unwrap();
            let e = rel_diff(&xi, &xc);
            assert!(e < 1e-8, "{name}: IC0-CG vs Cholesky {e:e}");
        }
    }

    #[test]
    fn linalg_cg_ic0_beats_jacobi() {
        let a = five_point(40, 40);
        let b = rhs(a.n, 2);
        let mut s = LinearSolver::new();
        let mut x = vec![0.0; a.n];
        let ic = s
            .solve(&a, &b, &mut x, &params(LinearSolverKind::Ic0Cg))
            .unwrap();
        x.fill(0.0);
        let ja = s
            .solve(&a, &b, &mut x, &params(LinearSolverKind::JacobiCg))
            .unwrap();
        assert!(ic.iterations * 3 / 2 < ja.iterations, "{ic:?} vs {ja:?}");
    }

    #[test]
    fn linalg_cg_warm_start_from_exact_solution() {
        let mut solver = LinearSolver::new();
        for (name, a) in test_matrices() {
            let b = rhs(a.n, 6);
            let xd = solve_dense(&a, &b).unwrap();
            for kind in [
                LinearSolverKind::Ic0Cg,
                LinearSolverKind::Mic0Cg,
                LinearSolverKind::JacobiCg,
            ] {
                let mut x = xd.clone();
                let p = LinearSolverParams {
                    kind,
                    ..Default::default()
                };
                let info = solver.solve(&a, &b, &mut x, &p).unwrap();
                assert!(info.iterations <= 1, "{name} {kind:?}: {info:?}");
                assert!(rel_diff(&x, &xd) < 1e-10);
            }
        }
    }

    #[test]
    fn linalg_cg_no_convergence() {
        let a = five_point(50, 50);
        let b = rhs(a.n, 1);
        for kind in [
            LinearSolverKind::Ic0Cg,
            LinearSolverKind::Mic0Cg,
            LinearSolverKind::JacobiCg,
        ] {
            let mut x = vec![0.0; a.n];
            let p = LinearSolverParams {
                kind,
                max_iters: 2,
                ..Default::default()
            };
            match LinearSolver::new().solve(&a, &b, &mut x, &p) {
                Err(LinearSolveError::NoConvergence {
                    iterations,
                    rel_residual,
                }) => {
                    assert_eq!(iterations, 2);
                    assert!(rel_residual > 1e-8 && rel_residual.is_finite());
                }
                other => panic!("{kind:?}: expected NoConvergence, got {other:?}"),
            }
        }
    }

    #[test]
    fn linalg_cg_zero_rhs() {
        let a = five_point(10, 10);
        let b = vec![0.0; a.n];
        let mut x = vec![3.0; a.n];
        let info = LinearSolver::new()
            .solve(&a, &b, &mut x, &params(LinearSolverKind::Ic0Cg))
            .unwrap();
        assert_eq!(info.iterations, 0);
        assert_eq!(info.rel_residual, 0.0);
        assert!(x.iter().all(|&v| v == 0.0));
    }

    #[test]
    fn linalg_cg_deterministic() {
        let a = jittered(30, 30, 4);
        let b = rhs(a.n, 9);
        let run = |s: &mut LinearSolver| {
            let mut x = vec![0.0; a.n];
            s.solve(&a, &b, &mut x, &params(LinearSolverKind::Ic0Cg))
                .unwrap();
            x
        };
        let x1 = run(&mut LinearSolver::new());
        let mut s = LinearSolver::new();
        let _ = run(&mut s);
        let x2 = run(&mut s);
        assert!(x1.iter().zip(&x2).all(|(p, q)| p.to_bits() == q.to_bits()));
    }

    #[test]
    fn linalg_cg_not_positive_definite() {
        let mut a = five_point(6, 6);
        let k = a.row_ptr[5] + a.col[a.row_ptr[5]..a.row_ptr[6]].binary_search(&5).unwrap();
        a.val[k] = -1.0;
        let b = rhs(a.n, 1);
        for kind in [
            LinearSolverKind::Ic0Cg,
            LinearSolverKind::Mic0Cg,
            LinearSolverKind::JacobiCg,
        ] {
            let err = LinearSolver::new()
                .solve(&a, &b, &mut vec![0.0; a.n], &params(kind))
                .unwrap_err();
            assert!(matches!(err, LinearSolveError::NotPositiveDefinite));
        }
    }

    /// SPD but not an M-matrix: plain IC(0) breaks down (negative pivot), so
    /// the shifted retry must kick in and CG must still converge.
    #[test]
    fn linalg_cg_ic0_breakdown_uses_shift() {
        let a = ic0_breakdown_matrix();
        // Sanity: SPD (dense Cholesky works) but IC(0) without shift fails.
        assert!(nalgebra::Cholesky::new(a.to_dense()).is_some());
        let mut ic = IncompleteCholesky::default();
        assert!(
            !ic.factor_unshifted(&a, None),
            "matrix should break unshifted IC(0)"
        );
        assert!(ic.factor(&a, None));

        let b = rhs(a.n, 3);
        let mut x = vec![0.0; a.n];
        let info = LinearSolver::new()
            .solve(&a, &b, &mut x, &params(LinearSolverKind::Ic0Cg))
            .unwrap();
        assert_eq!(info.kind, LinearSolverKind::Ic0Cg);
        assert!(rel_diff(&x, &solve_dense(&a, &b).unwrap()) < 1e-8);
    }

    #[test]
    fn linalg_cg_ic0_exact_on_tridiagonal() {
        // No fill for a tridiagonal matrix: IC(0) is the exact Cholesky, so
        // PCG converges in one iteration.
        let mut a = CsrMatrix::default();
        let n = 50;
        a.clear(n);
        for i in 0..n {
            let mut row = Vec::new();
            if i > 0 {
                row.push(((i - 1) as u32, -1.0));
            }
            row.push((i as u32, 2.5));
            if i + 1 < n {
                row.push(((i + 1) as u32, -1.0));
            }
            a.push_row(&row);
        }
        let b = rhs(n, 2);
        let mut x = vec![0.0; n];
        let info = LinearSolver::new()
            .solve(&a, &b, &mut x, &params(LinearSolverKind::Ic0Cg))
            .unwrap();
        assert_eq!(info.iterations, 1, "{info:?}");
    }

    /// A sequence of nearby systems with the same unknowns (a jittered lattice whose values
    /// drift a little from solve to solve, like the PPE of successive steps).
    fn drifting_systems(count: usize) -> Vec<(CsrMatrix, Vec<Real>)> {
        let base = jittered_lattice_matrix(40, 40, 3.1, 4);
        (0..count)
            .map(|k| {
                let mut a = base.clone();
                for v in a.val.iter_mut() {
                    // Symmetric drift (a function of the value, so (i, j) and (j, i) move
                    // alike), at most 0.1% per solve: SPD throughout.
                    *v *= 1.0 + 1e-3 * (k as Real) * (7.0 * v.abs()).sin();
                }
                (a, rhs(base.n, 3 + k as u64))
            })
            .collect()
    }

    fn run_sequence(
        solver: &mut LinearSolver,
        systems: &[(CsrMatrix, Vec<Real>)],
        p: &LinearSolverParams,
        x: &mut Vec<Real>,
    ) -> Vec<SolveInfo> {
        systems
            .iter()
            .map(|(a, b)| {
                solver.keep_unknowns();
                solver.solve(a, b, x, p).unwrap()
            })
            .collect()
    }

    #[test]
    fn linalg_cg_reused_factor_keeps_the_tolerance() {
        // A factor built for an earlier matrix is still an SPD preconditioner: every
        // reused solve reaches the tolerance (checked against the dense solution), and
        // only the iteration count may grow, by less than the growth bound that ends a
        // reuse. ic_reuse = 1 factorises every matrix.
        let systems = drifting_systems(6);
        for kind in [LinearSolverKind::Ic0Cg, LinearSolverKind::Mic0Cg] {
            let mut fresh = params(kind);
            fresh.rel_tol = 1e-10;
            fresh.ic_reuse = 1;
            let reusing = LinearSolverParams {
                ic_reuse: 8,
                ..fresh
            };
            let (mut xf, mut xr) = (vec![0.0; systems[0].0.n], vec![0.0; systems[0].0.n]);
            let f = run_sequence(&mut LinearSolver::new(), &systems, &fresh, &mut xf);
            let r = run_sequence(&mut LinearSolver::new(), &systems, &reusing, &mut xr);
            let (a, b) = systems.last().unwrap();
            // cond(A) ~ 1e3: a 1e-10 residual bounds the error near 1e-7.
            let e = rel_diff(&xr, &solve_dense(a, b).unwrap());
            assert!(
                e < 1e-6,
                "{kind:?}: last reused solve off the dense one by {e:e}"
            );
            for k in 0..systems.len() {
                assert!(r[k].rel_residual <= 1e-10, "{kind:?} solve {k}: {:?}", r[k]);
                assert!(
                    r[k].iterations as Real <= 1.5 * f[0].iterations as Real,
                    "{kind:?} solve {k}: reused {} fresh {}",
                    r[k].iterations,
                    f[k].iterations
                );
            }
            // The first solve builds the same factor either way: the same bits.
            assert_eq!(f[0].iterations, r[0].iterations);
            // Later ones differ (a stale factor), so the reuse did happen.
            assert!(
                (1..systems.len()).any(|k| f[k].iterations != r[k].iterations) || xf != xr,
                "{kind:?}: the factor was never reused"
            );
        }
    }

    #[test]
    fn linalg_cg_restored_factor_gives_the_same_bits() {
        // A checkpoint stores the factor that may serve the next solve; a solver restored
        // from it continues exactly as the uninterrupted one.
        let systems = drifting_systems(5);
        let p = params(LinearSolverKind::Mic0Cg);
        let mut whole = LinearSolver::new();
        let mut x = vec![0.0; systems[0].0.n];
        run_sequence(&mut whole, &systems[..2], &p, &mut x);
        let state = whole.reuse_state().expect("a factor that may be reused");
        assert!(state.age > 0);
        let mut resumed = LinearSolver::new();
        resumed.restore_reuse_state(&state, &p).unwrap();
        let mut x2 = x.clone();
        let a = run_sequence(&mut whole, &systems[2..], &p, &mut x);
        let b = run_sequence(&mut resumed, &systems[2..], &p, &mut x2);
        assert_eq!(x, x2);
        for (u, v) in a.iter().zip(&b) {
            assert_eq!(u.iterations, v.iterations);
            assert_eq!(u.rel_residual.to_bits(), v.rel_residual.to_bits());
        }
        // A damaged factor (a zero pivot) is refused with an error, never used.
        let mut bad = state.clone();
        let last = bad.level0.row_ptr[1] - 1;
        bad.level0.val[last] = 0.0;
        assert!(LinearSolver::new().restore_reuse_state(&bad, &p).is_err());
    }
}
