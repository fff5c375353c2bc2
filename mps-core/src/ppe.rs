//! Pressure Poisson equation (paper Eqs. 3 and 24; numerics guide 1.5 and 1.6).
//!
//! Written as `A P = b` with `A = -<lap>/rho (+ alpha/dt^2 I)`, which is symmetric positive
//! definite once the free-surface (Dirichlet, P = 0) particles are eliminated (guide F8):
//! * unknowns are fluid and wall particles that are not on the free surface;
//! * surface particles contribute to the diagonal only (their P = 0 is known);
//! * dummy particles are not unknowns; with `dummy_hydrostatic` their pressure difference to
//!   the row particle is taken as hydrostatic, `P_d - P_i = rho (g - a_d) . (r_d - r_i)`,
//!   and moved to the right-hand side (PolyMPS `solvePressurePoissonPnd`), otherwise they
//!   are left out of the sum as in the textbook code.
//! * wall particles that fail the free-surface test (Eq. 28: the rows next to the water line
//!   and dry wall above it, whose number density lacks the fluid side) are by default *not*
//!   Dirichlet points: a wall is not a free surface. They are coupled like dummies
//!   (`WallSurface::Neumann`), so the fluid next to them sees the wall's hydrostatic Neumann
//!   condition, and their pressure is extrapolated from the fluid after the solve
//!   (`boundary`). With P = 0 there (`WallSurface::Dirichlet`, the textbook treatment), the
//!   fluid column next to a side wall is sucked toward the wall near the water line: measured
//!   in the still-water tank, this started the residual motion there.
//! * `surface_virtual`: an unknown with a free-surface neighbour counts the neighbours missing
//!   from its Laplacian sum (against the full lattice) as virtual particles at P = 0 (added to
//!   the diagonal). Without them the truncated sum acts as if the missing neighbours carried
//!   the row's own pressure, and the whole pressure field is lifted by a constant: measured
//!   0.39 rho g l0 after one step from hydrostatic rest, 0.15 rho g l0 with them
//!   (tests/surface_pressure.rs).
//! * a cluster of unknowns with no Dirichlet neighbour gets its diagonal doubled (textbook
//!   `increaseDiagonalTerm`), so the matrix is never singular.
//!
//! **Sign.** The paper's Eq. 24 is printed as `lap P = +rho/dt^2 (n* - n0)/n0`, which gives
//! compressed regions negative pressure. We use the sign of Koshizuka & Oka (1996):
//! `lap P = -gamma rho/dt^2 (n* - n0)/n0` (numerics guide flag F1).
//!
//! Source terms ([`SourceTerm`]):
//! * `NumberDensity`: Koshizuka & Oka (1996) with relaxation gamma (textbook 0.2).
//! * `Mixed`: divergence of the predicted velocity plus a small number-density term
//!   (Tanaka & Masunaga 2010; Kondo & Koshizuka 2011; PolyMPS form
//!   `lap P = (1 - gamma) rho/dt div u* - gamma rho/dt^2 (n* - n0)/n0`).
//! * `HigherOrder`: Khayyer & Gotoh (2009) HS source with the normalised HS divergence,
//!   optionally the error-compensating source ECS (Khayyer & Gotoh 2011) and a small
//!   number-density restoring term.

use crate::error::MpsError;
use crate::grid::Neighbours;
use crate::linalg::{
    AmgReuseState, CsrMatrix, LinearSolveError, LinearSolver, LinearSolverKind, LinearSolverParams,
};
use crate::math::{Real, Vec2, D};
use crate::operators::divergence_into;
use crate::particles::ParticleKind;
use crate::weight::{Reference, Standard, WeightFn};
use rayon::prelude::*;
use std::time::Instant;

/// Discrete Laplacian of the PPE matrix.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum LaplacianForm {
    /// Eq. 8, `2d/(n0 lambda) sum w_ij (P_j - P_i)`.
    Standard,
    /// Khayyer & Gotoh (2010) HL, normalised to be exact on the lattice:
    /// `2d/s_f sum (re/r^3)(P_j - P_i)` (numerics guide 1.3).
    #[default]
    HigherOrder,
}

/// Right-hand side of the PPE.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SourceTerm {
    /// Koshizuka & Oka (1996): `lap P = -gamma rho/dt^2 (n* - n0)/n0`.
    NumberDensity {
        /// Relaxation coefficient gamma of the whole source (textbook 0.2).
        gamma: Real,
    },
    /// Divergence + number density (Tanaka & Masunaga 2010, PolyMPS form).
    Mixed {
        /// Weight gamma of the number-density term (0.01-0.02 in PolyMPS/TinyMPS).
        gamma: Real,
    },
    /// Khayyer & Gotoh (2009) HS source, optional ECS (2011) and number-density term.
    HigherOrder {
        /// Weight of the number-density restoring term (0 = pure HS).
        gamma: Real,
        /// Add the error-compensating source ECS.
        ecs: bool,
    },
}

impl SourceTerm {
    /// This source with the weight `gamma` of its number-density term replaced.
    pub fn with_gamma(self, g: Real) -> Self {
        match self {
            SourceTerm::NumberDensity { .. } => SourceTerm::NumberDensity { gamma: g },
            SourceTerm::Mixed { .. } => SourceTerm::Mixed { gamma: g },
            SourceTerm::HigherOrder { ecs, .. } => SourceTerm::HigherOrder { gamma: g, ecs },
        }
    }
}

impl Default for SourceTerm {
    fn default() -> Self {
        SourceTerm::HigherOrder {
            gamma: 0.01,
            ecs: true,
        }
    }
}

/// Weight function of the number density in the density-invariance term of the source
/// (`gamma (n* - n0)/n0`, and the ECS term's `(n^k - n0)/n0`). The free-surface test (Eq. 28)
/// and every operator keep Eq. 4 whatever this says.
///
/// The higher-order variant uses [`DensityKernel::WendlandC2`] (a deviation from the paper,
/// listed in the report): with the Eq. 4 weight the landslide's water area grows by
/// 1.2-1.4% at paper resolution and still 0.97% at resolution 2, with C2 by 0.36-0.56% and
/// 0.21-0.47% (docs/still-water.md, "Density kernel of the source term"). The standard
/// variant keeps Eq. 4.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum DensityKernel {
    /// Eq. 4, `w = re/r - 1` (the paper; the standard variant).
    Standard,
    /// Wendland C2 ([`crate::weight::WendlandC2`]) over the same radius, normalised by its
    /// own lattice sum. Chosen by measurement (water-area conservation, above); why it
    /// conserves better is not established (docs/still-water.md, "Density kernel of the
    /// source term").
    #[default]
    WendlandC2,
}

impl DensityKernel {
    /// Every kernel, in CLI order.
    pub const ALL: [DensityKernel; 2] = [DensityKernel::Standard, DensityKernel::WendlandC2];

    /// CLI / case-file name.
    pub fn slug(self) -> &'static str {
        match self {
            DensityKernel::Standard => "standard",
            DensityKernel::WendlandC2 => "wendland-c2",
        }
    }

    /// Parses [`DensityKernel::slug`].
    pub fn from_slug(s: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|k| k.slug() == s)
    }
}

/// Treatment of wall particles flagged by the free-surface test (see the module header).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum WallSurface {
    /// P = 0, like a fluid surface particle (textbook MPS).
    Dirichlet,
    /// Not an unknown: coupled hydrostatically like a dummy particle (its pressure is then
    /// extrapolated from the fluid after the solve).
    #[default]
    Neumann,
}

impl WallSurface {
    /// Whether particle `i` takes part in the PPE like a dummy particle (hydrostatic
    /// coupling, not an unknown, not Dirichlet).
    #[inline]
    pub fn is_dummy_like(self, kind: ParticleKind, surface: bool) -> bool {
        match kind {
            ParticleKind::Dummy => true,
            ParticleKind::Wall => match self {
                WallSurface::Dirichlet => false,
                WallSurface::Neumann => surface,
            },
            ParticleKind::Fluid => false,
        }
    }
}

/// Parameters of the PPE.
#[derive(Clone, Copy, Debug)]
pub struct PpeParams {
    /// Discrete Laplacian of the matrix.
    pub laplacian: LaplacianForm,
    /// Source term.
    pub source: SourceTerm,
    /// Weight of the number density in the source's density-invariance terms.
    pub density_kernel: DensityKernel,
    /// Compressibility alpha (1/Pa) added as `alpha/dt^2` to the diagonal (Ikeda et al.
    /// 2001; textbook 0.45e-9, the compressibility of water). 0 switches it off.
    pub compressibility: Real,
    /// Couple dummy particles hydrostatically (see the module header).
    pub dummy_hydrostatic: bool,
    /// Wall particles on the free-surface test: Dirichlet P = 0 or dummy-like Neumann.
    pub wall_surface: WallSurface,
    /// Rows next to the free surface (an unknown with a surface neighbour within the
    /// Laplacian radius) count the neighbours missing from their Laplacian sum, measured
    /// against the full lattice, as virtual particles at P = 0 (see the module header).
    pub surface_virtual: bool,
    /// Clip negative pressures to zero after the solve (textbook `removeNegativePressure`).
    pub clip_negative: bool,
    /// Linear solver and tolerance.
    pub solver: LinearSolverParams,
}

impl Default for PpeParams {
    fn default() -> Self {
        Self {
            laplacian: LaplacianForm::default(),
            source: SourceTerm::default(),
            density_kernel: DensityKernel::default(),
            compressibility: 0.45e-9,
            dummy_hydrostatic: true,
            wall_surface: WallSurface::default(),
            surface_virtual: false,
            clip_negative: true,
            solver: LinearSolverParams::default(),
        }
    }
}

/// What one PPE solve did.
#[derive(Clone, Copy, Debug, Default)]
pub struct PpeInfo {
    /// Number of unknowns.
    pub unknowns: usize,
    /// Number of Dirichlet (free-surface) particles.
    pub dirichlet: usize,
    /// Clusters of unknowns without a Dirichlet neighbour (diagonal doubled).
    pub isolated_clusters: usize,
    /// Solver actually used.
    pub solver: LinearSolverKind,
    /// Iterations (0 for a direct solve).
    pub iterations: usize,
    /// Final relative residual.
    pub rel_residual: Real,
    /// Matrix assembly time (s).
    pub assembly_s: Real,
    /// Solve time (s).
    pub solve_s: Real,
    /// Part of `solve_s` spent building the AMG hierarchy (s).
    pub setup_s: Real,
}

/// Everything the PPE reads, at the predicted positions `r*`.
pub struct PpeInput<'a> {
    /// Neighbour list refreshed at `r*`.
    pub nb: &'a Neighbours,
    /// Particle kinds.
    pub kind: &'a [ParticleKind],
    /// Free-surface flags at `r*`.
    pub surface: &'a [bool],
    /// Predicted velocity `u*` (walls: wall velocity).
    pub vel: &'a [Vec2],
    /// Number density `n*` at `r*` (number-density radius).
    pub n_star: &'a [Real],
    /// Number density at the start of the step (for ECS).
    pub n_start: &'a [Real],
    /// Acceleration of each particle (non-zero for moving solids only).
    pub accel: &'a [Vec2],
    /// Lattice reference values.
    pub reference: &'a Reference,
    /// Density rho (kg/m^3).
    pub rho: Real,
    /// Time step (s).
    pub dt: Real,
    /// Gravity vector (m/s^2).
    pub gravity: Vec2,
    /// Step number (for error messages).
    pub step: u64,
}

const NONE: u32 = u32::MAX;
/// [`PressureSolver::role`] of a dummy-like particle (hydrostatic coupling, no unknown).
const DUMMY_LIKE: u32 = u32::MAX - 1;
/// [`PressureSolver::role`] of a fluid particle on the free surface (Dirichlet, P = 0).
const SURFACE_FLUID: u32 = u32::MAX - 2;
/// [`PressureSolver::role`] of a wall particle on the free surface under
/// [`WallSurface::Dirichlet`] (P = 0, but not a fluid surface neighbour).
const SURFACE_OTHER: u32 = u32::MAX - 3;

/// Raw pointer shared by the assembly tasks; each writes only its own rows' ranges.
#[derive(Clone, Copy)]
struct SharedMut<T>(*mut T);
unsafe impl<T> Send for SharedMut<T> {}
unsafe impl<T> Sync for SharedMut<T> {}

/// Assembles and solves the PPE; owns every buffer it needs (house rule 1).
#[derive(Default)]
pub struct PressureSolver {
    /// The last assembled matrix (kept for inspection and tests).
    pub matrix: CsrMatrix,
    /// The last right-hand side.
    pub rhs: Vec<Real>,
    x: Vec<Real>,
    /// Particle of each unknown.
    pub particle_of: Vec<u32>,
    div: Vec<Real>,
    /// Role of each particle in the PPE: its unknown index, or [`DUMMY_LIKE`],
    /// [`SURFACE_FLUID`], [`SURFACE_OTHER`] (the codes above every index). One load per pair
    /// of the assembly instead of three (kind, surface, index).
    role: Vec<u32>,
    has_dirichlet: Vec<bool>,
    /// Entries of each row in the staging layout of the assembly.
    row_len: Vec<u32>,
    label: Vec<u32>,
    stack: Vec<u32>,
    comp: Vec<u32>,
    /// `particle_of` of the previous solve (whether the unknowns changed).
    prev_particle_of: Vec<u32>,
    linear: LinearSolver,
}

impl PressureSolver {
    /// A solver with empty buffers.
    pub fn new() -> Self {
        Self::default()
    }

    /// The preconditioner state a checkpoint needs for a bit-identical resume: the unknowns
    /// of the last solve (particle of each) and what the preconditioner is restored from
    /// (the AMG hierarchy's source or the IC(0)/MIC(0) factor), while it may serve the next
    /// solve ([`crate::linalg::AmgParams::reuse`],
    /// [`crate::linalg::LinearSolverParams::ic_reuse`]).
    pub fn reuse_state(&self) -> Option<(Vec<u32>, AmgReuseState)> {
        let s = self.linear.reuse_state()?;
        Some((self.prev_particle_of.clone(), s))
    }

    /// Restores a [`PressureSolver::reuse_state`].
    pub fn restore_reuse_state(
        &mut self,
        unknowns: &[u32],
        s: &AmgReuseState,
        params: &PpeParams,
    ) -> Result<(), LinearSolveError> {
        if unknowns.len() != s.level0.n {
            return Err(LinearSolveError::NotPositiveDefinite);
        }
        self.linear.restore_reuse_state(s, &params.solver)?;
        self.prev_particle_of.clear();
        self.prev_particle_of.extend_from_slice(unknowns);
        Ok(())
    }

    /// Forgets the unknowns of the last solve, so the next one rebuilds its preconditioner.
    pub fn clear_reuse_state(&mut self) {
        self.prev_particle_of.clear();
    }

    /// Assembles `A P = b` from `input` (fills `matrix`, `rhs`, `particle_of`).
    /// Returns the number of isolated clusters.
    pub fn assemble(&mut self, input: &PpeInput, params: &PpeParams) -> usize {
        let np = input.kind.len();
        let r = input.reference;
        let re_lap = r.laplacian.re;
        let (rho, dt) = (input.rho, input.dt);

        self.role.clear();
        self.role.resize(np, NONE);
        self.particle_of.clear();
        let ws = params.wall_surface;
        for i in 0..np {
            let (kind, surface) = (input.kind[i], input.surface[i]);
            self.role[i] = if ws.is_dummy_like(kind, surface) {
                DUMMY_LIKE
            } else if surface {
                if kind == ParticleKind::Fluid {
                    SURFACE_FLUID
                } else {
                    SURFACE_OTHER
                }
            } else {
                let k = self.particle_of.len() as u32;
                self.particle_of.push(i as u32);
                k
            };
        }
        let nu = self.particle_of.len();

        // Divergence of u* for the mixed source (the HS divergence of the higher-order
        // source is summed in the row loop itself, over the same pairs).
        if let SourceTerm::Mixed { .. } = params.source {
            self.div.resize(np, 0.0);
            divergence_into(input.nb, input.vel, re_lap, r.laplacian.n0, &mut self.div);
        }
        let hs_div = matches!(params.source, SourceTerm::HigherOrder { .. });
        let hs_c = D / r.laplacian.s_f;

        let coef = match params.laplacian {
            LaplacianForm::Standard => 2.0 * D / (r.laplacian.n0 * r.laplacian.lambda),
            LaplacianForm::HigherOrder => 2.0 * D / r.laplacian.s_f,
        };
        let higher_order = params.laplacian == LaplacianForm::HigherOrder;
        // A plain branch on a loop-invariant flag, not a function pointer: the weight is
        // inlined into the pair loop.
        let radial = |d: Real, re: Real| -> Real {
            if higher_order {
                re / (d * d * d)
            } else {
                Standard::w(d, re)
            }
        };
        let n0 = r.number_density.n0;
        let alpha_diag = params.compressibility / (dt * dt);
        // Row sum of the Laplacian weights on the full lattice (only `surface_virtual` reads it).
        let full_row = if !params.surface_virtual {
            0.0
        } else {
            let l0 = r.l0;
            let m = (re_lap / l0).ceil() as i64 + 1;
            let mut s = 0.0;
            for iy in -m..=m {
                for ix in -m..=m {
                    let d = l0 * ((ix * ix + iy * iy) as Real).sqrt();
                    if d > 0.0 && d < re_lap {
                        s += coef * radial(d, re_lap);
                    }
                }
            }
            s
        };

        // Rows are independent: each row is filled into its own slice of a staging layout
        // with room for every pair within the Laplacian radius plus the diagonal (in
        // parallel; every row is summed in neighbour order and its columns sorted, so the
        // matrix is the same whatever the thread count), then the rows are moved together.
        let nb = input.nb;
        let role = &self.role;
        let particle_of = &self.particle_of;
        let pairs = nb.pairs_within(re_lap);
        let m = &mut self.matrix;
        m.n = nu;
        m.row_ptr.clear();
        m.row_ptr.resize(nu + 1, 0);
        for (c, &ip) in m.row_ptr[1..].iter_mut().zip(particle_of) {
            *c = 1 + pairs.bound(ip as usize);
        }
        for k in 0..nu {
            m.row_ptr[k + 1] += m.row_ptr[k];
        }
        let nnz = m.row_ptr[nu];
        self.row_len.clear();
        self.row_len.resize(nu, 0);
        // Every staging slot a row uses is written before it is read, so the buffers are
        // only grown (zero-filling them again at every step cost 1.8% of a still-water run).
        m.col.resize(nnz, 0);
        m.val.resize(nnz, 0.0);
        self.rhs.clear();
        self.rhs.resize(nu, 0.0);
        self.has_dirichlet.clear();
        self.has_dirichlet.resize(nu, false);
        let (cp, vp) = (SharedMut(m.col.as_mut_ptr()), SharedMut(m.val.as_mut_ptr()));
        let row_ptr = &m.row_ptr;
        let div = &self.div;
        self.rhs
            .par_iter_mut()
            .zip(self.has_dirichlet.par_iter_mut())
            .zip(self.row_len.par_iter_mut())
            .enumerate()
            .with_min_len(512)
            .for_each(|(row_k, ((b_out, dir_out), len_out))| {
                let (cp, vp) = (cp, vp);
                let i = particle_of[row_k] as usize;
                let mut diag = alpha_diag;
                let mut present = 0.0;
                let mut near_surface = false;
                let (s, e) = (row_ptr[row_k], row_ptr[row_k + 1]);
                // SAFETY: row `row_k` owns [s, e) of the staging `col`/`val`; no other task
                // touches it.
                let (cols, vals) = unsafe {
                    (
                        std::slice::from_raw_parts_mut(cp.0.add(s), e - s),
                        std::slice::from_raw_parts_mut(vp.0.add(s), e - s),
                    )
                };
                let mut len = 0;
                let mut has_dirichlet = false;
                // The hydrostatic dummy terms are added to the source after it is formed (it
                // needs the divergence summed in this loop), one by one in pair order; until
                // then they wait at the end of the row's staging slice, which has room: a pair
                // is a column, a dummy term or neither, and the diagonal takes slot `len`.
                let mut n_dummy = 0;
                let mut div_sum = 0.0;
                let vi = input.vel[i];
                pairs.for_each(i, |j, rij, d| {
                    if d <= 0.0 {
                        return;
                    }
                    if hs_div {
                        // Khayyer & Gotoh (2009) HS divergence, summed as hs_divergence_into.
                        div_sum += (input.vel[j] - vi).dot(&rij) * re_lap / (d * d * d);
                    }
                    let a = coef * radial(d, re_lap);
                    present += a;
                    let code = role[j];
                    near_surface |= code == SURFACE_FLUID;
                    if code == DUMMY_LIKE {
                        if params.dummy_hydrostatic {
                            n_dummy += 1;
                            vals[vals.len() - n_dummy] =
                                a * (input.gravity - input.accel[j]).dot(&rij);
                        }
                        return;
                    }
                    let a_rho = a / rho;
                    diag += a_rho;
                    if code >= SURFACE_OTHER {
                        has_dirichlet = true;
                    } else {
                        cols[len] = code;
                        vals[len] = -a_rho;
                        len += 1;
                    }
                });
                let div_i = match params.source {
                    SourceTerm::HigherOrder { .. } => div_sum * hs_c,
                    SourceTerm::Mixed { .. } => div[i],
                    SourceTerm::NumberDensity { .. } => 0.0,
                };
                let mut b = match params.source {
                    SourceTerm::NumberDensity { gamma } => {
                        gamma * (input.n_star[i] - n0) / (dt * dt * n0)
                    }
                    SourceTerm::Mixed { gamma } => {
                        -(1.0 - gamma) * div_i / dt
                            + gamma * (input.n_star[i] - n0) / (dt * dt * n0)
                    }
                    SourceTerm::HigherOrder { gamma, ecs } => {
                        let mut b = -div_i / dt + gamma * (input.n_star[i] - n0) / (dt * dt * n0);
                        if ecs {
                            let a = (input.n_start[i] - n0) / n0;
                            let be = -dt * div_i;
                            b += (a.abs() * be + be.abs() * a) / (dt * dt);
                        }
                        b
                    }
                };
                for q in 1..=n_dummy {
                    b += vals[vals.len() - q];
                }
                if params.surface_virtual && near_surface && present < full_row {
                    diag += (full_row - present) / rho;
                    has_dirichlet = true;
                }
                cols[len] = row_k as u32;
                vals[len] = diag;
                let (cols, vals) = (&mut cols[..len + 1], &mut vals[..len + 1]);
                // Insertion sort by column: the columns are distinct and nearly ordered
                // (cell order), and no buffer is needed.
                for q in 1..cols.len() {
                    let (c, v) = (cols[q], vals[q]);
                    let mut r = q;
                    while r > 0 && cols[r - 1] > c {
                        cols[r] = cols[r - 1];
                        vals[r] = vals[r - 1];
                        r -= 1;
                    }
                    cols[r] = c;
                    vals[r] = v;
                }
                *b_out = b;
                *dir_out = has_dirichlet;
                *len_out = cols.len() as u32;
            });
        // Move the rows together (each moves left, rows in order: nothing is overwritten
        // before it is moved).
        let mut w = 0;
        for k in 0..nu {
            let (s, l) = (m.row_ptr[k], self.row_len[k] as usize);
            if s != w {
                m.col.copy_within(s..s + l, w);
                m.val.copy_within(s..s + l, w);
            }
            m.row_ptr[k] = w;
            w += l;
        }
        m.row_ptr[nu] = w;
        m.col.truncate(w);
        m.val.truncate(w);
        self.guard_isolated_clusters()
    }

    /// Doubles the diagonal of every cluster of unknowns that has no Dirichlet neighbour.
    fn guard_isolated_clusters(&mut self) -> usize {
        let n = self.matrix.n;
        self.label.clear();
        self.label.resize(n, NONE);
        let mut isolated = 0;
        for seed in 0..n {
            if self.label[seed] != NONE {
                continue;
            }
            let mut touches = false;
            self.stack.clear();
            self.stack.push(seed as u32);
            self.label[seed] = seed as u32;
            self.comp.clear();
            while let Some(u) = self.stack.pop() {
                self.comp.push(u);
                let u = u as usize;
                touches |= self.has_dirichlet[u];
                for k in self.matrix.row_ptr[u]..self.matrix.row_ptr[u + 1] {
                    let v = self.matrix.col[k] as usize;
                    if self.label[v] == NONE {
                        self.label[v] = seed as u32;
                        self.stack.push(v as u32);
                    }
                }
            }
            if !touches {
                isolated += 1;
                for &u in &self.comp {
                    let u = u as usize;
                    for k in self.matrix.row_ptr[u]..self.matrix.row_ptr[u + 1] {
                        if self.matrix.col[k] as usize == u {
                            self.matrix.val[k] *= 2.0;
                        }
                    }
                }
            }
        }
        isolated
    }

    /// Assembles and solves; writes the pressure of fluid and wall particles (0 on the
    /// surface, clipped at 0 when asked). Dummy pressures, and those of dummy-like surface
    /// walls ([`WallSurface::Neumann`]), are left untouched: the caller extrapolates them. The previous
    /// pressure is the initial guess of iterative solvers.
    pub fn solve(
        &mut self,
        input: &PpeInput,
        params: &PpeParams,
        pressure: &mut [Real],
    ) -> Result<PpeInfo, MpsError> {
        let t0 = Instant::now();
        let isolated = self.assemble(input, params);
        let same_unknowns = self.particle_of == self.prev_particle_of;
        if !same_unknowns {
            self.prev_particle_of.clear();
            self.prev_particle_of.extend_from_slice(&self.particle_of);
        }
        let t1 = Instant::now();
        let nu = self.matrix.n;
        self.x.clear();
        self.x
            .extend(self.particle_of.iter().map(|&p| pressure[p as usize]));
        let step = input.step;
        let info = if nu > 0 {
            if same_unknowns {
                // Same unknowns in the same order: the AMG hierarchy or the incomplete factor
                // may be reused.
                self.linear.keep_unknowns();
            }
            self.linear
                .solve(&self.matrix, &self.rhs, &mut self.x, &params.solver)
                .map_err(|e| match e {
                    LinearSolveError::NoConvergence {
                        iterations,
                        rel_residual,
                    } => MpsError::PpeNotConverged {
                        step,
                        iterations,
                        residual: rel_residual,
                    },
                    other => MpsError::PpeFailed {
                        step,
                        reason: other.to_string(),
                    },
                })?
        } else {
            Default::default()
        };
        let t2 = Instant::now();
        for (p, &k) in pressure.iter_mut().zip(&self.role) {
            if k == DUMMY_LIKE {
                continue;
            }
            *p = if k >= SURFACE_OTHER {
                0.0
            } else {
                self.x[k as usize]
            };
            if params.clip_negative && *p < 0.0 {
                *p = 0.0;
            }
        }
        // Surface fluid, and surface walls under `WallSurface::Dirichlet` (under `Neumann`
        // they are dummy-like).
        let dirichlet = self
            .role
            .iter()
            .filter(|&&k| k == SURFACE_FLUID || k == SURFACE_OTHER)
            .count();
        Ok(PpeInfo {
            unknowns: nu,
            dirichlet,
            isolated_clusters: isolated,
            solver: info.kind,
            iterations: info.iterations,
            rel_residual: info.rel_residual,
            assembly_s: (t1 - t0).as_secs_f64(),
            solve_s: (t2 - t1).as_secs_f64(),
            setup_s: info.setup_s,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::linalg::solve_dense;
    use crate::weight::Radii;

    /// A small water block in a tank corner made of lattice particles, jittered, with the
    /// top two rows above `beta n0` removed so that a free surface exists.
    fn block(jitter: Real) -> (Vec<Vec2>, Vec<ParticleKind>, Reference) {
        let l0 = 0.01;
        let mut g = crate::math::Lcg(9);
        let mut rnd = || g.next_f64() - 0.5;
        let (mut pos, mut kind) = (Vec::new(), Vec::new());
        for j in -4i32..12 {
            for i in -4i32..14 {
                let solid = j < 0 || i < 0 || i >= 10;
                let layer = (-j).max(-i).max(i - 9).max(0);
                let k = if !solid {
                    ParticleKind::Fluid
                } else if layer == 1 {
                    ParticleKind::Wall
                } else {
                    ParticleKind::Dummy
                };
                if !solid && j >= 10 {
                    continue;
                }
                let jit = if k == ParticleKind::Fluid {
                    jitter
                } else {
                    0.0
                };
                pos.push(Vec2::new(
                    (i as Real + 0.5 + jit * rnd()) * l0,
                    (j as Real + 0.5 + jit * rnd()) * l0,
                ));
                kind.push(k);
            }
        }
        (
            pos,
            kind,
            Reference::from_lattice::<Standard>(l0, &Radii::default()),
        )
    }

    /// The jittered block of [`block`] with its neighbour list, number density and
    /// free-surface flags: the state a PPE is assembled from.
    struct BlockState {
        pos: Vec<Vec2>,
        kind: Vec<ParticleKind>,
        r: Reference,
        nb: Neighbours,
        n: Vec<Real>,
        surface: Vec<bool>,
    }

    impl BlockState {
        fn new(jitter: Real) -> Self {
            let (pos, kind, r) = block(jitter);
            let mut nb = Neighbours::new(r.laplacian.re, 0.0);
            nb.rebuild(&pos);
            let mut n = vec![0.0; pos.len()];
            crate::operators::number_density_into(&nb, r.number_density.re, &mut n);
            let mut surface = vec![false; pos.len()];
            let n0 = r.number_density.n0;
            crate::free_surface::flag_surface_into(&kind, &n, 0.97, n0, &mut surface);
            Self {
                pos,
                kind,
                r,
                nb,
                n,
                surface,
            }
        }

        /// The PPE input of this state with velocities `vel` and accelerations `accel`
        /// (rho = 1000, dt = 1 ms, g = 9.81 downward).
        fn input<'a>(&'a self, vel: &'a [Vec2], accel: &'a [Vec2]) -> PpeInput<'a> {
            PpeInput {
                nb: &self.nb,
                kind: &self.kind,
                surface: &self.surface,
                vel,
                n_star: &self.n,
                n_start: &self.n,
                accel,
                reference: &self.r,
                rho: 1000.0,
                dt: 1e-3,
                gravity: Vec2::new(0.0, -9.81),
                step: 0,
            }
        }
    }

    fn solve_block(
        params: &PpeParams,
        vel_of: impl Fn(Vec2) -> Vec2,
    ) -> (PressureSolver, Vec<Real>, Vec<ParticleKind>) {
        let st = BlockState::new(0.1);
        let np = st.pos.len();
        let vel: Vec<Vec2> = st
            .pos
            .iter()
            .zip(&st.kind)
            .map(|(p, k)| {
                if *k == ParticleKind::Fluid {
                    vel_of(*p)
                } else {
                    Vec2::zeros()
                }
            })
            .collect();
        let accel = vec![Vec2::zeros(); np];
        let input = st.input(&vel, &accel);
        let mut solver = PressureSolver::new();
        let mut p = vec![0.0; np];
        let info = solver.solve(&input, params, &mut p).expect("PPE solves");
        assert!(info.unknowns > 50 && info.dirichlet > 5);
        (solver, p, st.kind.clone())
    }

    #[test]
    fn matrix_is_symmetric_with_positive_diagonal() {
        for lap in [LaplacianForm::Standard, LaplacianForm::HigherOrder] {
            let params = PpeParams {
                laplacian: lap,
                ..Default::default()
            };
            let (s, _, _) = solve_block(&params, |_| Vec2::zeros());
            assert!(s.matrix.is_symmetric(1e-12));
            let mut d = vec![0.0; s.matrix.n];
            s.matrix.diagonal_into(&mut d);
            assert!(d.iter().all(|&v| v > 0.0));
        }
    }

    #[test]
    fn sparse_solution_equals_dense_solve() {
        for kind in [LinearSolverKind::Cholesky, LinearSolverKind::Ic0Cg] {
            let params = PpeParams {
                solver: LinearSolverParams {
                    kind,
                    rel_tol: 1e-12,
                    ..Default::default()
                },
                clip_negative: false,
                ..Default::default()
            };
            let (s, p, _) = solve_block(&params, |r| Vec2::new(0.0, -0.05 * r.y));
            let dense = solve_dense(&s.matrix, &s.rhs).expect("dense SPD solve");
            let scale = dense.iter().map(|v| v.abs()).fold(0.0, Real::max);
            for (k, &ip) in s.particle_of.iter().enumerate() {
                // 1e-9 relative: both are direct/converged solves of the same system.
                assert!(
                    (p[ip as usize] - dense[k]).abs() <= 1e-9 * scale,
                    "{kind:?} row {k}"
                );
            }
        }
    }

    #[test]
    fn compression_gives_positive_pressure() {
        // Converging velocity field u = -c (x - xc, y - yc): div u < 0 everywhere, so the
        // corrected-sign PPE (guide F1) must give a pressure maximum (P > 0 inside).
        for source in [
            SourceTerm::Mixed { gamma: 0.01 },
            SourceTerm::HigherOrder {
                gamma: 0.0,
                ecs: false,
            },
        ] {
            let params = PpeParams {
                source,
                dummy_hydrostatic: false,
                clip_negative: false,
                ..Default::default()
            };
            let (s, p, kind) = solve_block(&params, |r| -0.5 * (r - Vec2::new(0.05, 0.05)));
            let fluid_unknowns: Vec<Real> = s
                .particle_of
                .iter()
                .map(|&i| i as usize)
                .filter(|&i| kind[i] == ParticleKind::Fluid)
                .map(|i| p[i])
                .collect();
            let mean = fluid_unknowns.iter().sum::<Real>() / fluid_unknowns.len() as Real;
            assert!(mean > 0.0, "{source:?}: mean pressure {mean}");
        }
    }
    /// The fused assembly (HS divergence and hydrostatic dummy terms summed in the row loop)
    /// against its naive twin: the divergence from `hs_divergence_into` and the source formed
    /// first, then the dummy terms added in pair order. Bitwise equal, because the fused loop
    /// keeps every sum in the same order.
    #[test]
    fn fused_source_equals_two_pass_source_bitwise() {
        let st = BlockState::new(0.1);
        let (kind, surface, n, r, nb) = (&st.kind, &st.surface, &st.n, &st.r, &st.nb);
        let np = st.pos.len();
        let mut rng = crate::math::Lcg(7);
        let mut random_field = || -> Vec<Vec2> {
            (0..np)
                .map(|_| Vec2::new(rng.next_f64() - 0.5, rng.next_f64() - 0.5))
                .collect()
        };
        let (vel, accel) = (random_field(), random_field());
        let input = st.input(&vel, &accel);
        let (dt, g) = (input.dt, input.gravity);
        for (source, dummy_hydrostatic) in [
            (
                SourceTerm::HigherOrder {
                    gamma: 0.01,
                    ecs: false,
                },
                true,
            ),
            (
                SourceTerm::HigherOrder {
                    gamma: 0.0,
                    ecs: true,
                },
                true,
            ),
            (
                SourceTerm::HigherOrder {
                    gamma: 0.01,
                    ecs: false,
                },
                false,
            ),
        ] {
            let params = PpeParams {
                source,
                dummy_hydrostatic,
                ..Default::default()
            };
            let mut solver = PressureSolver::new();
            solver.assemble(&input, &params);
            let re = r.laplacian.re;
            let mut div = vec![0.0; np];
            crate::operators::hs_divergence_into(&nb, &vel, re, r.laplacian.s_f, &mut div);
            let SourceTerm::HigherOrder { gamma, ecs } = source else {
                unreachable!()
            };
            let n0 = r.number_density.n0;
            let coef = 2.0 * D / r.laplacian.s_f;
            let pairs = nb.pairs_within(re);
            let mut dummies = 0;
            for (k, &ip) in solver.particle_of.iter().enumerate() {
                let i = ip as usize;
                let mut b = -div[i] / dt + gamma * (n[i] - n0) / (dt * dt * n0);
                if ecs {
                    let a = (n[i] - n0) / n0;
                    let be = -dt * div[i];
                    b += (a.abs() * be + be.abs() * a) / (dt * dt);
                }
                pairs.for_each(i, |j, rij, d| {
                    let dummy_like = params.wall_surface.is_dummy_like(kind[j], surface[j]);
                    if d > 0.0 && dummy_like && dummy_hydrostatic {
                        dummies += 1;
                        b += coef * (re / (d * d * d)) * (g - accel[j]).dot(&rij);
                    }
                });
                assert_eq!(solver.rhs[k].to_bits(), b.to_bits(), "{source:?} row {k}");
            }
            // The block has dummy rows below the bed: the dummy path is exercised.
            assert_eq!(dummies > 0, dummy_hydrostatic);
        }
    }
}
