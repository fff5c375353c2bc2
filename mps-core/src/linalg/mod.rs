//! Linear solvers for the symmetric positive-definite pressure Poisson system.
//!
//! * [`CsrMatrix`] — assembly target (full symmetric storage, sorted columns).
//! * [`LinearSolver`] — reusable solver: sparse Cholesky (faer, AMD ordering),
//!   IC(0)- or MIC(0)-preconditioned CG ([`ichol`]), Jacobi-preconditioned CG or
//!   smoothed-aggregation AMG
//!   preconditioned CG ([`amg`], parallel and thread-count independent).
//! * [`solve_dense`] — dense nalgebra reference used by tests.
//!
//! Every path has a fixed operation order (the AMG path runs rows in parallel but each
//! row and each dot-product block is summed in a fixed order), so runs on the same input
//! are bit-identical whatever the number of threads.

pub mod amg;
mod cg;
mod cholesky;
mod csr;
mod ichol;

pub use crate::math::Real;
pub use amg::{jittered_lattice_matrix, Amg, AmgParams, AmgReuseState, AmgSmoother, AmgStats};
pub use csr::CsrMatrix;

/// Which linear solver to use.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum LinearSolverKind {
    /// By size, thresholds chosen by measurement (docs/performance.md): MIC(0)-CG below
    /// [`LinearSolverParams::auto_cholesky_above`] unknowns, sparse Cholesky from there
    /// to [`LinearSolverParams::auto_amg_above`], AMG-CG at or above (by default the
    /// Cholesky band is empty). If the iterative solver does not converge, Auto falls
    /// back to Cholesky (reported in [`SolveInfo::kind`]).
    #[default]
    Auto,
    /// Sparse direct `L Lᵀ` factorisation (faer, AMD fill-reducing ordering).
    Cholesky,
    /// Conjugate gradient preconditioned by zero-fill incomplete Cholesky.
    Ic0Cg,
    /// Conjugate gradient preconditioned by zero-fill modified incomplete Cholesky
    /// (relaxation [`LinearSolverParams::mic_relaxation`]).
    Mic0Cg,
    /// Conjugate gradient preconditioned by the diagonal.
    JacobiCg,
    /// Conjugate gradient preconditioned by one smoothed-aggregation AMG V-cycle
    /// ([`amg`]; parameters in [`LinearSolverParams::amg`]).
    AmgCg,
}

impl LinearSolverKind {
    /// Every kind, in documentation order.
    pub const ALL: [LinearSolverKind; 6] = [
        LinearSolverKind::Auto,
        LinearSolverKind::Cholesky,
        LinearSolverKind::Ic0Cg,
        LinearSolverKind::Mic0Cg,
        LinearSolverKind::JacobiCg,
        LinearSolverKind::AmgCg,
    ];

    /// Name used by the CLI (`run --ppe-solver`) and case files (`solver.ppe_solver`).
    pub fn slug(self) -> &'static str {
        match self {
            LinearSolverKind::Auto => "auto",
            LinearSolverKind::Cholesky => "cholesky",
            LinearSolverKind::Ic0Cg => "ic0-cg",
            LinearSolverKind::Mic0Cg => "mic0-cg",
            LinearSolverKind::JacobiCg => "jacobi-cg",
            LinearSolverKind::AmgCg => "amg-cg",
        }
    }

    /// Parses a [`LinearSolverKind::slug`]; `None` for an unknown name.
    pub fn from_slug(s: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|k| k.slug() == s)
    }
}

/// Solver selection and stopping criteria.
#[derive(Clone, Copy, Debug)]
pub struct LinearSolverParams {
    /// Solver to use.
    pub kind: LinearSolverKind,
    /// CG stops when the relative residual `|b - A x| / |b|` is at most this.
    pub rel_tol: Real,
    /// Maximum number of CG iterations.
    pub max_iters: usize,
    /// `Auto` uses MIC(0)-CG below this many unknowns and Cholesky at or above (up to
    /// `auto_amg_above`).
    pub auto_cholesky_above: usize,
    /// `Auto` uses AMG-CG at or above this many unknowns.
    pub auto_amg_above: usize,
    /// Relaxation `omega` of MIC(0) ([`LinearSolverKind::Mic0Cg`]): the share of each
    /// dropped fill entry moved to the diagonal (0 is IC(0), 1 keeps the row sums).
    pub mic_relaxation: Real,
    /// Solves one IC(0) or MIC(0) factor may serve in a row (1 = factorised for every
    /// matrix). A factor built for an earlier matrix of the same unknowns is still a fixed
    /// SPD preconditioner, so CG keeps its tolerance and only its iteration count can grow;
    /// a reused solve that needs more than [`LinearSolverParams::ic_reuse_growth`] times the
    /// iterations of the solve that built the factor ends the reuse, and one that does not
    /// converge is solved again with a fresh factor. Reuse requires the caller to declare the
    /// unknowns unchanged ([`LinearSolver::keep_unknowns`]); a checkpoint stores the factor
    /// ([`LinearSolver::reuse_state`]), so a resumed run stays bit-identical.
    pub ic_reuse: usize,
    /// Iteration growth (ratio to the building solve) that ends the reuse of a factor.
    pub ic_reuse_growth: Real,
    /// AMG hierarchy parameters (used by [`LinearSolverKind::AmgCg`]).
    pub amg: AmgParams,
}

impl Default for LinearSolverParams {
    fn default() -> Self {
        Self {
            kind: LinearSolverKind::Auto,
            // Measured (docs/performance.md, "The PPE tolerance"): from 1e-8 to 1e-7 the
            // slope run-up moves by at most 2.7e-4 relative, less than from 1e-8 to 1e-9
            // (6.7e-4), and the wall run-up and still-water metrics by less than 1e-6; 1e-6
            // moves the slope run-up by 8e-3. Still water then needs half the iterations.
            rel_tol: 1e-7,
            max_iters: 2000,
            // Measured crossover of MIC(0)-CG (factor reused) and AMG-CG (hierarchy reused)
            // on the PPE (r_e = 3.1 l0, warm start, 1e-7; docs/performance.md, "Reusing the
            // incomplete factor"): MIC(0) needs 17% fewer instructions at 4.6k unknowns (the
            // flume) and less CPU at 6.2k (landslide at resolution 1.5), at one thread and
            // at two; at 10.8k (still water at resolution 2) AMG is as fast on one thread and
            // faster on two, and at 26k clearly faster. Cholesky is never faster than the
            // better of the two at any size measured, so its band is empty.
            auto_cholesky_above: 8_000,
            auto_amg_above: 8_000,
            // Measured on the PPE of still water, the dam break and the landslide at paper
            // resolution (docs/performance.md, "Modified incomplete Cholesky"): 0.95-0.99
            // give the fewest iterations, 1 a few more, 0.9 clearly more.
            mic_relaxation: 0.97,
            // Measured (docs/performance.md, "Reusing the incomplete factor"): the MIC(0)
            // factorisation costs about five CG iterations at paper resolution, and a factor
            // a few steps old costs well under one extra iteration per solve.
            ic_reuse: 8,
            ic_reuse_growth: 1.5,
            amg: AmgParams::default(),
        }
    }
}

impl LinearSolverParams {
    /// The solver `kind` stands for with `n` unknowns (`Auto` resolved by size).
    pub fn resolved_kind(&self, n: usize) -> LinearSolverKind {
        match self.kind {
            LinearSolverKind::Auto if n < self.auto_cholesky_above => LinearSolverKind::Mic0Cg,
            LinearSolverKind::Auto if n < self.auto_amg_above => LinearSolverKind::Cholesky,
            LinearSolverKind::Auto => LinearSolverKind::AmgCg,
            k => k,
        }
    }
}

/// What a successful solve did.
#[derive(Clone, Copy, Debug, Default)]
pub struct SolveInfo {
    /// The solver actually used (never `Auto`; `JacobiCg` if IC(0) or MIC(0) could not be
    /// built even with diagonal shifts).
    pub kind: LinearSolverKind,
    /// CG iterations (0 for Cholesky).
    pub iterations: usize,
    /// True relative residual `|b - A x| / |b|` of the returned `x` (0 if `b = 0`).
    pub rel_residual: Real,
    /// Part of the solve spent building the AMG hierarchy (s; 0 for the other solvers).
    pub setup_s: Real,
}

/// Failure of [`LinearSolver::solve`].
#[derive(thiserror::Error, Debug, Clone)]
pub enum LinearSolveError {
    /// Cholesky met a non-positive pivot, the diagonal has a non-positive
    /// entry, or CG found a direction with `pᵀ A p <= 0`.
    #[error("matrix is not positive definite")]
    NotPositiveDefinite,
    /// CG hit `max_iters` before reaching `rel_tol`.
    #[error(
        "conjugate gradient did not converge in {iterations} iterations (relative residual {rel_residual:.3e})"
    )]
    NoConvergence {
        /// Iterations performed.
        iterations: usize,
        /// Relative residual reached.
        rel_residual: Real,
    },
    /// `b` or the matrix values contain NaN/inf (or the iteration produced one).
    #[error("non-finite value in the linear system")]
    NonFinite,
    /// The matrix breaks a structural invariant of [`CsrMatrix`] (what is wrong).
    #[error("malformed matrix: {0}")]
    Malformed(&'static str),
}

/// How long a preconditioner built for one matrix has served later ones of the same
/// unknowns: the reuse rule shared by the AMG hierarchy ([`AmgParams::reuse`]) and the
/// incomplete factor ([`LinearSolverParams::ic_reuse`]).
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct ReuseAge {
    /// Solves served by the current preconditioner (0 = none built, or invalidated).
    pub(crate) age: usize,
    /// Iterations of the solve that built it.
    pub(crate) fresh_iterations: usize,
}

impl ReuseAge {
    /// True when the preconditioner may serve one more solve of at most `limit` in a row.
    pub(crate) fn reusable(&self, limit: usize) -> bool {
        self.age > 0 && self.age < limit
    }

    /// Forgets the preconditioner: the next solve builds one.
    pub(crate) fn invalidate(&mut self) {
        self.age = 0;
    }

    /// Books a finished solve (`fresh`: it built the preconditioner): a reused solve that
    /// needs more than `growth` times the building solve's iterations ends the reuse.
    pub(crate) fn record(&mut self, iterations: usize, fresh: bool, growth: Real) {
        if fresh {
            self.age = 1;
            self.fresh_iterations = iterations;
        } else if iterations as Real > growth * self.fresh_iterations.max(1) as Real {
            self.age = 0;
        } else {
            self.age += 1;
        }
    }
}

/// Reusable solver: owns all scratch buffers so repeated solves of same-size
/// systems allocate nothing after warm-up (except faer's symbolic
/// factorisation, which must be redone because the sparsity pattern changes
/// every step).
#[derive(Default)]
pub struct LinearSolver {
    chol: cholesky::FaerCholesky,
    pcg: cg::Pcg,
    amg: amg::Amg,
    /// Scratch for the Cholesky residual check.
    ax: Vec<Real>,
    /// Set by [`LinearSolver::keep_unknowns`] for the next solve only.
    keep_unknowns: bool,
    /// Initial guess of a solve with a reused preconditioner (for its retry).
    guess: Vec<Real>,
    /// Reuse of the incomplete factor the PCG holds.
    ic: ReuseAge,
}

impl LinearSolver {
    /// Creates a solver with empty buffers.
    pub fn new() -> Self {
        Self::default()
    }

    /// Solve A x = b for symmetric positive-definite A. `x` holds the initial
    /// guess on entry (warm start for CG; ignored by Cholesky) and the solution
    /// on exit.
    ///
    /// A non-finite initial guess is replaced by zero. If `|b| = 0` the result
    /// is `x = 0` with 0 iterations, whatever the solver. On error `x` holds
    /// unspecified (partial) values.
    ///
    /// # Panics
    /// If `b`/`x` lengths differ from `a.n` or `a.row_ptr` does not have
    /// length `a.n + 1` (for `a.n > 0`).
    pub fn solve(
        &mut self,
        a: &CsrMatrix,
        b: &[Real],
        x: &mut [Real],
        params: &LinearSolverParams,
    ) -> Result<SolveInfo, LinearSolveError> {
        let n = a.n;
        assert_eq!(b.len(), n, "solve: b has wrong length");
        assert_eq!(x.len(), n, "solve: x has wrong length");
        // The hierarchy may be reused only for the system right after the one it served.
        let keep = std::mem::take(&mut self.keep_unknowns);
        if !keep {
            self.amg.invalidate();
            self.ic.invalidate();
        }
        let kind = params.resolved_kind(n);
        if n == 0 {
            return Ok(SolveInfo {
                kind,
                iterations: 0,
                rel_residual: 0.0,
                setup_s: 0.0,
            });
        }
        assert_eq!(
            a.row_ptr.len(),
            n + 1,
            "solve: row_ptr must have n + 1 entries"
        );
        debug_assert!(a.is_well_formed(), "solve: malformed CsrMatrix");

        if !b.iter().all(|v| v.is_finite()) || !a.val.iter().all(|v| v.is_finite()) {
            return Err(LinearSolveError::NonFinite);
        }
        // SPD requires a strictly positive diagonal; checking it up front gives
        // every solver the same, cheap answer for the commonest failure.
        for i in 0..n {
            if a.get(i, i) <= 0.0 {
                return Err(LinearSolveError::NotPositiveDefinite);
            }
        }
        let b_norm = cg::norm(b);
        if b_norm == 0.0 {
            x.fill(0.0);
            return Ok(SolveInfo {
                kind,
                iterations: 0,
                rel_residual: 0.0,
                setup_s: 0.0,
            });
        }

        match kind {
            LinearSolverKind::Cholesky => self.solve_cholesky(a, b, x, b_norm),
            LinearSolverKind::AmgCg => {
                if !x.iter().all(|v| v.is_finite()) {
                    x.fill(0.0);
                }
                let mut reused = keep && self.amg.reusable(n, &params.amg);
                let mut setup_s = 0.0;
                if !reused {
                    let t0 = std::time::Instant::now();
                    self.amg.setup(a, &params.amg)?;
                    setup_s = t0.elapsed().as_secs_f64();
                }
                if reused {
                    self.guess.clear();
                    self.guess.extend_from_slice(x);
                }
                let mut out = self.amg.pcg(a, b, x, params.rel_tol, params.max_iters);
                if reused && !matches!(out, Ok(o) if o.converged) {
                    // A stale hierarchy is no excuse for a failure: rebuild and solve again
                    // from the same guess.
                    x.copy_from_slice(&self.guess);
                    let t0 = std::time::Instant::now();
                    self.amg.setup(a, &params.amg)?;
                    setup_s = t0.elapsed().as_secs_f64();
                    reused = false;
                    out = self.amg.pcg(a, b, x, params.rel_tol, params.max_iters);
                }
                let out = out?;
                self.amg.record(out.iterations, !reused, &params.amg);
                if out.converged {
                    Ok(SolveInfo {
                        kind,
                        iterations: out.iterations,
                        rel_residual: out.rel_residual,
                        setup_s,
                    })
                } else if params.kind == LinearSolverKind::Auto {
                    self.solve_cholesky(a, b, x, b_norm)
                } else {
                    Err(LinearSolveError::NoConvergence {
                        iterations: out.iterations,
                        rel_residual: out.rel_residual,
                    })
                }
            }
            LinearSolverKind::Ic0Cg | LinearSolverKind::Mic0Cg | LinearSolverKind::JacobiCg => {
                if !x.iter().all(|v| v.is_finite()) {
                    x.fill(0.0);
                }
                let want = match kind {
                    LinearSolverKind::Ic0Cg => cg::Precond::Ic0,
                    LinearSolverKind::Mic0Cg => cg::Precond::Mic0 {
                        omega: params.mic_relaxation,
                    },
                    _ => cg::Precond::Jacobi,
                };
                let mut reused =
                    keep && want != cg::Precond::Jacobi && self.ic.reusable(params.ic_reuse);
                if reused {
                    self.guess.clear();
                    self.guess.extend_from_slice(x);
                }
                let (tol, max) = (params.rel_tol, params.max_iters);
                let mut out = self.pcg.solve(a, b, x, want, tol, max, reused)?;
                if reused && !out.converged {
                    // A stale factor is no excuse for a failure: factorise and solve again
                    // from the same guess.
                    x.copy_from_slice(&self.guess);
                    reused = false;
                    out = self.pcg.solve(a, b, x, want, tol, max, false)?;
                }
                self.record_ic(&out, reused, params);
                if out.converged {
                    Ok(SolveInfo {
                        kind: match out.precond {
                            cg::Precond::Ic0 => LinearSolverKind::Ic0Cg,
                            cg::Precond::Mic0 { .. } => LinearSolverKind::Mic0Cg,
                            cg::Precond::Jacobi => LinearSolverKind::JacobiCg,
                        },
                        iterations: out.iterations,
                        rel_residual: out.rel_residual,
                        setup_s: 0.0,
                    })
                } else if params.kind == LinearSolverKind::Auto {
                    // Auto promises an answer: the direct solver is the safety net.
                    self.solve_cholesky(a, b, x, b_norm)
                } else {
                    Err(LinearSolveError::NoConvergence {
                        iterations: out.iterations,
                        rel_residual: out.rel_residual,
                    })
                }
            }
            LinearSolverKind::Auto => unreachable!("Auto resolved above"),
        }
    }

    /// Declares that the next system has the same unknowns, in the same order, as the last
    /// one (only its values changed), which lets `AmgCg` reuse its hierarchy
    /// ([`AmgParams::reuse`]). Applies to the next [`LinearSolver::solve`] only.
    pub fn keep_unknowns(&mut self) {
        self.keep_unknowns = true;
    }

    /// Books a finished IC(0)/MIC(0) solve: its iteration count decides whether the factor
    /// may serve the next one.
    fn record_ic(&mut self, out: &cg::CgOutcome, reused: bool, params: &LinearSolverParams) {
        if !out.converged || out.precond == cg::Precond::Jacobi {
            self.ic.invalidate();
        } else {
            self.ic
                .record(out.iterations, !reused, params.ic_reuse_growth);
        }
    }

    /// The preconditioner state that may serve the next solve, for a checkpoint: what the
    /// AMG hierarchy is rebuilt from ([`Amg::reuse_state`]) or the IC(0)/MIC(0) factor
    /// itself (`level0` then holds `L` as a lower-triangular matrix). `None` when the next
    /// solve builds its preconditioner anyway.
    pub fn reuse_state(&self) -> Option<AmgReuseState> {
        if self.ic.age > 0 {
            let (_, l) = self.pcg.held_factor()?;
            return Some(AmgReuseState {
                age: self.ic.age,
                fresh_iterations: self.ic.fresh_iterations,
                level0: l,
            });
        }
        self.amg.reuse_state()
    }

    /// Restores a [`LinearSolver::reuse_state`] for the solver `params` resolve to at its
    /// size: the IC(0)/MIC(0) factor, or the AMG hierarchy rebuilt from its source.
    pub fn restore_reuse_state(
        &mut self,
        s: &AmgReuseState,
        params: &LinearSolverParams,
    ) -> Result<(), LinearSolveError> {
        self.ic.invalidate();
        let want = match params.resolved_kind(s.level0.n) {
            LinearSolverKind::Ic0Cg => cg::Precond::Ic0,
            LinearSolverKind::Mic0Cg => cg::Precond::Mic0 {
                omega: params.mic_relaxation,
            },
            _ => return self.amg.restore_reuse_state(s, &params.amg),
        };
        if s.age == 0 || !self.pcg.hold_factor(want, &s.level0) {
            return Err(LinearSolveError::Malformed(
                "the stored incomplete factor is not lower triangular with a positive diagonal",
            ));
        }
        self.ic = ReuseAge {
            age: s.age,
            fresh_iterations: s.fresh_iterations,
        };
        Ok(())
    }

    /// Shape of the AMG hierarchy built by the last `AmgCg` solve of `a`.
    pub fn amg_stats(&self, a: &CsrMatrix) -> AmgStats {
        self.amg.stats(a)
    }

    fn solve_cholesky(
        &mut self,
        a: &CsrMatrix,
        b: &[Real],
        x: &mut [Real],
        b_norm: Real,
    ) -> Result<SolveInfo, LinearSolveError> {
        self.chol.solve(a, b, x)?;
        // True residual, so callers can compare solvers on equal terms.
        self.ax.clear();
        self.ax.resize(a.n, 0.0);
        a.mul_vec_into(x, &mut self.ax);
        for (r, &bi) in self.ax.iter_mut().zip(b) {
            *r = bi - *r;
        }
        let rel_residual = cg::norm(&self.ax) / b_norm;
        if !rel_residual.is_finite() {
            return Err(LinearSolveError::NonFinite);
        }
        Ok(SolveInfo {
            kind: LinearSolverKind::Cholesky,
            iterations: 0,
            rel_residual,
            setup_s: 0.0,
        })
    }
}

/// Dense reference solve (nalgebra Cholesky) — the naive twin used in tests.
/// Returns `None` if the matrix is not (numerically) positive definite.
pub fn solve_dense(a: &CsrMatrix, b: &[Real]) -> Option<Vec<Real>> {
    assert_eq!(b.len(), a.n, "solve_dense: b has wrong length");
    let chol = nalgebra::Cholesky::new(a.to_dense())?;
    let x = chol.solve(&nalgebra::DVector::from_column_slice(b));
    Some(x.iter().copied().collect())
}

/// Test matrices and helpers shared by the unit tests of this module.
#[cfg(test)]
pub(crate) mod testing {
    use super::{CsrMatrix, Real};

    pub(crate) use crate::math::Lcg;

    /// Builds a CSR matrix from per-row maps (sorted by BTreeMap).
    fn from_rows(rows: Vec<std::collections::BTreeMap<u32, Real>>) -> CsrMatrix {
        let mut a = CsrMatrix::default();
        a.clear(rows.len());
        let mut buf = Vec::new();
        for r in rows {
            buf.clear();
            buf.extend(r);
            a.push_row(&buf);
        }
        a
    }

    /// Graph Laplacian plus Dirichlet coupling on an `nx × ny` grid.
    /// `weight(i, j, di, dj)` gives the (symmetric) weight of the link from
    /// node (i, j) to (i+di, j+dj); links leaving the grid go to eliminated
    /// Dirichlet nodes and only add to the diagonal, which makes A SPD.
    fn grid_laplacian(
        nx: usize,
        ny: usize,
        offsets: &[(i64, i64)],
        mut weight: impl FnMut(i64, i64, i64, i64) -> Real,
    ) -> CsrMatrix {
        let idx = |i: i64, j: i64| (j as usize * nx + i as usize) as u32;
        let mut rows = vec![std::collections::BTreeMap::new(); nx * ny];
        for j in 0..ny as i64 {
            for i in 0..nx as i64 {
                let me = idx(i, j);
                for &(di, dj) in offsets {
                    // Visit each undirected link once (from its "lower" end).
                    if (dj, di) <= (0, 0) {
                        continue;
                    }
                    let (ni, nj) = (i + di, j + dj);
                    let w = weight(i, j, di, dj);
                    *rows[me as usize].entry(me).or_insert(0.0) += w;
                    if ni >= 0 && nj >= 0 && ni < nx as i64 && nj < ny as i64 {
                        let other = idx(ni, nj);
                        *rows[other as usize].entry(other).or_insert(0.0) += w;
                        *rows[me as usize].entry(other).or_insert(0.0) -= w;
                        *rows[other as usize].entry(me).or_insert(0.0) -= w;
                    }
                }
                // Links from out-of-grid nodes *into* this node (the mirror
                // half of the offsets) also touch the diagonal.
                for &(di, dj) in offsets {
                    if (dj, di) <= (0, 0) {
                        let (ni, nj) = (i + di, j + dj);
                        if ni < 0 || nj < 0 || ni >= nx as i64 || nj >= ny as i64 {
                            *rows[me as usize].entry(me).or_insert(0.0) += weight(ni, nj, -di, -dj);
                        }
                    }
                }
            }
        }
        from_rows(rows)
    }

    const FIVE: [(i64, i64); 4] = [(1, 0), (-1, 0), (0, 1), (0, -1)];

    /// Standard 2-D five-point Laplacian (Dirichlet-eliminated boundaries).
    pub fn five_point(nx: usize, ny: usize) -> CsrMatrix {
        grid_laplacian(nx, ny, &FIVE, |_, _, _, _| 1.0)
    }

    /// Nine-point stencil: weight 1 on edges, 1/2 on diagonals.
    pub fn nine_point(nx: usize, ny: usize) -> CsrMatrix {
        let mut off = Vec::new();
        for dj in -1..=1 {
            for di in -1..=1 {
                if (di, dj) != (0, 0) {
                    off.push((di, dj));
                }
            }
        }
        grid_laplacian(
            nx,
            ny,
            &off,
            |_, _, di, dj| if di != 0 && dj != 0 { 0.5 } else { 1.0 },
        )
    }

    /// MPS-like matrix: neighbours within radius 2.1 (≈ 12 per node), weight
    /// `re/r - 1` computed from randomly jittered node positions.
    pub fn jittered(nx: usize, ny: usize, seed: u64) -> CsrMatrix {
        let re = 2.1;
        let mut off = Vec::new();
        for dj in -2i64..=2 {
            for di in -2i64..=2 {
                let r2 = (di * di + dj * dj) as Real;
                if (di, dj) != (0, 0) && r2.sqrt() < re {
                    off.push((di, dj));
                }
            }
        }
        // Jittered positions on a padded grid (the pad holds Dirichlet nodes).
        let pad = 2i64;
        let (px, py) = (nx as i64 + 2 * pad, ny as i64 + 2 * pad);
        let mut rng = Lcg(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ 0xABCD);
        let pos: Vec<(Real, Real)> = (0..px * py)
            .map(|k| {
                let (i, j) = ((k % px) as Real, (k / px) as Real);
                (
                    i + 0.3 * (rng.next_f64() - 0.5),
                    j + 0.3 * (rng.next_f64() - 0.5),
                )
            })
            .collect();
        let at = |i: i64, j: i64| pos[((j + pad) * px + (i + pad)) as usize];
        grid_laplacian(nx, ny, &off, |i, j, di, dj| {
            let (a, b) = (at(i, j), at(i + di, j + dj));
            let r = ((a.0 - b.0).powi(2) + (a.1 - b.1).powi(2)).sqrt();
            (re / r - 1.0).max(0.0)
        })
    }

    /// Kershaw's 4×4 SPD matrix, on which unshifted IC(0) hits a negative pivot.
    pub fn ic0_breakdown_matrix() -> CsrMatrix {
        let mut a = CsrMatrix::default();
        a.clear(4);
        a.push_row(&[(0, 3.0), (1, -2.0), (3, 2.0)]);
        a.push_row(&[(0, -2.0), (1, 3.0), (2, -2.0)]);
        a.push_row(&[(1, -2.0), (2, 3.0), (3, -2.0)]);
        a.push_row(&[(0, 2.0), (2, -2.0), (3, 3.0)]);
        a
    }

    /// The matrices used by the accuracy tests.
    pub fn test_matrices() -> Vec<(&'static str, CsrMatrix)> {
        vec![
            ("five_point_20x20", five_point(20, 20)),
            ("nine_point_20x20", nine_point(20, 20)),
            ("jittered_20x20", jittered(20, 20, 1)),
            ("five_point_17x23", five_point(17, 23)),
        ]
    }

    /// Deterministic right-hand side, entries in [-0.3, 0.7).
    pub fn rhs(n: usize, seed: u64) -> Vec<Real> {
        let mut rng = Lcg(seed);
        (0..n).map(|_| rng.next_f64() - 0.3).collect()
    }

    /// `|x - y| / |y|`.
    pub fn rel_diff(x: &[Real], y: &[Real]) -> Real {
        let num: Real = x.iter().zip(y).map(|(a, b)| (a - b).powi(2)).sum();
        let den: Real = y.iter().map(|b| b * b).sum();
        (num / den).sqrt()
    }
}

#[cfg(test)]
mod tests {
    use super::testing::*;
    use super::*;

    #[test]
    fn linalg_test_matrices_are_spd() {
        for (name, a) in test_matrices() {
            assert!(a.is_well_formed(), "{name}");
            assert!(a.is_symmetric(1e-14), "{name}");
            assert!(nalgebra::Cholesky::new(a.to_dense()).is_some(), "{name}");
        }
        let a = jittered(20, 20, 1);
        let per_row = a.nnz() as Real / a.n as Real;
        assert!(
            per_row > 10.0,
            "jittered should be MPS-like dense, got {per_row}"
        );
        assert!(a.is_symmetric(0.0));
        assert!(nalgebra::Cholesky::new(ic0_breakdown_matrix().to_dense()).is_some());
    }

    #[test]
    fn linalg_auto_selects_by_size() {
        let a = five_point(20, 20); // n = 400
        let b = rhs(a.n, 1);
        let mut s = LinearSolver::new();
        let mut x = vec![0.0; a.n];
        let below = LinearSolverParams {
            auto_cholesky_above: 401,
            ..Default::default()
        };
        assert_eq!(
            s.solve(&a, &b, &mut x, &below).unwrap().kind,
            LinearSolverKind::Mic0Cg
        );
        let at = LinearSolverParams {
            auto_cholesky_above: 400,
            ..Default::default()
        };
        x.fill(0.0);
        let info = s.solve(&a, &b, &mut x, &at).unwrap();
        assert_eq!(info.kind, LinearSolverKind::Cholesky);
        assert_eq!(info.iterations, 0);
        let amg = LinearSolverParams {
            auto_cholesky_above: 100,
            auto_amg_above: 400,
            ..Default::default()
        };
        x.fill(0.0);
        let info = s.solve(&a, &b, &mut x, &amg).unwrap();
        assert_eq!(info.kind, LinearSolverKind::AmgCg);
        // Converged means the true relative residual is within the tolerance asked for.
        assert!(info.rel_residual <= amg.rel_tol);
        // Default thresholds → MIC(0)-CG for this small system.
        x.fill(0.0);
        let info = s
            .solve(&a, &b, &mut x, &LinearSolverParams::default())
            .unwrap();
        assert_eq!(info.kind, LinearSolverKind::Mic0Cg);
        assert!(info.rel_residual <= LinearSolverParams::default().rel_tol);
    }

    #[test]
    fn linalg_auto_falls_back_to_cholesky_on_no_convergence() {
        let a = five_point(30, 30);
        let b = rhs(a.n, 2);
        let mut x = vec![0.0; a.n];
        let p = LinearSolverParams {
            max_iters: 2,
            ..Default::default()
        };
        let info = LinearSolver::new().solve(&a, &b, &mut x, &p).unwrap();
        assert_eq!(info.kind, LinearSolverKind::Cholesky);
        assert!(info.rel_residual < 1e-12);
    }

    #[test]
    fn linalg_nonfinite_inputs() {
        let a = five_point(8, 8);
        let mut b = rhs(a.n, 1);
        b[10] = Real::NAN;
        for kind in [
            LinearSolverKind::Auto,
            LinearSolverKind::Cholesky,
            LinearSolverKind::Ic0Cg,
            LinearSolverKind::JacobiCg,
        ] {
            let p = LinearSolverParams {
                kind,
                ..Default::default()
            };
            let mut x = vec![0.0; a.n];
            let err = LinearSolver::new().solve(&a, &b, &mut x, &p).unwrap_err();
            assert!(
                matches!(err, LinearSolveError::NonFinite),
                "{kind:?}: {err:?}"
            );

            let mut a2 = a.clone();
            a2.val[7] = Real::INFINITY;
            let b2 = rhs(a.n, 1);
            let err = LinearSolver::new().solve(&a2, &b2, &mut x, &p).unwrap_err();
            assert!(
                matches!(err, LinearSolveError::NonFinite),
                "{kind:?}: {err:?}"
            );
        }
        // A NaN initial guess is just discarded.
        let b = rhs(a.n, 1);
        let mut x = vec![Real::NAN; a.n];
        let p = LinearSolverParams {
            kind: LinearSolverKind::Ic0Cg,
            ..Default::default()
        };
        assert!(LinearSolver::new().solve(&a, &b, &mut x, &p).is_ok());
        assert!(x.iter().all(|v| v.is_finite()));
    }

    #[test]
    fn linalg_solve_dense_and_error_messages() {
        let a = five_point(5, 5);
        let b = rhs(a.n, 3);
        let x = solve_dense(&a, &b).unwrap();
        let mut ax = vec![0.0; a.n];
        a.mul_vec_into(&x, &mut ax);
        assert!(rel_diff(&ax, &b) < 1e-13);
        let e = LinearSolveError::NoConvergence {
            iterations: 2,
            rel_residual: 0.5,
        };
        assert_eq!(
            e.to_string(),
            "conjugate gradient did not converge in 2 iterations (relative residual 5.000e-1)"
        );
        let empty = CsrMatrix::default();
        let info = LinearSolver::new()
            .solve(&empty, &[], &mut [], &LinearSolverParams::default())
            .unwrap();
        assert_eq!(info.kind, LinearSolverKind::Mic0Cg);
    }

    /// Timing on a 100×100 five-point system (run with `--ignored --nocapture`).
    #[test]
    #[ignore]
    fn linalg_timing_100x100() {
        let a = five_point(100, 100);
        let b = rhs(a.n, 1);
        let mut s = LinearSolver::new();
        for kind in [
            LinearSolverKind::Cholesky,
            LinearSolverKind::Ic0Cg,
            LinearSolverKind::JacobiCg,
        ] {
            let p = LinearSolverParams {
                kind,
                ..Default::default()
            };
            let mut x = vec![0.0; a.n];
            s.solve(&a, &b, &mut x, &p).unwrap(); // warm-up
            let reps = 20;
            let t = std::time::Instant::now();
            let mut info = SolveInfo::default();
            for _ in 0..reps {
                x.fill(0.0);
                info = s.solve(&a, &b, &mut x, &p).unwrap();
            }
            let dt = t.elapsed().as_secs_f64() / reps as Real;
            println!(
                "100x100 five-point {kind:?}: {:.3} ms/solve, {} iters, rel res {:.2e}",
                dt * 1e3,
                info.iterations,
                info.rel_residual
            );
        }
        let a = jittered(100, 100, 1);
        let b = rhs(a.n, 1);
        for kind in [
            LinearSolverKind::Cholesky,
            LinearSolverKind::Ic0Cg,
            LinearSolverKind::JacobiCg,
        ] {
            let p = LinearSolverParams {
                kind,
                ..Default::default()
            };
            let mut x = vec![0.0; a.n];
            s.solve(&a, &b, &mut x, &p).unwrap();
            let reps = 10;
            let t = std::time::Instant::now();
            let mut info = SolveInfo::default();
            for _ in 0..reps {
                x.fill(0.0);
                info = s.solve(&a, &b, &mut x, &p).unwrap();
            }
            let dt = t.elapsed().as_secs_f64() / reps as Real;
            println!(
                "100x100 jittered (r_e=2.1) {kind:?}: {:.3} ms/solve, {} iters, rel res {:.2e}",
                dt * 1e3,
                info.iterations,
                info.rel_residual
            );
        }
    }
}
