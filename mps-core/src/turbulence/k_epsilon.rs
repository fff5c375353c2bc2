//! Standard k-epsilon closure, the paper's Eqs. 11-20 (numerics guide section 3).
//!
//! * Eddy viscosity, Eq. 11: `nu_t = C_mu k^2 / eps`, capped at `FlowContext::nu_t_max`;
//!   solids get 0.
//! * Production, Eqs. 15-17: `P_k = min(sqrt(C_mu), C_mu S k/eps) k S` (the limiter of Eq. 16,
//!   Violeau & Issa 2007); with [`KEpsilon::limiter`] off, `P_k = C_mu S^2 k^2/eps = nu_t S^2`
//!   (Eq. 15, uncapped `nu_t`).
//! * Diffusion, Eqs. 13-14 and 19-20: MPS Laplacian `2d/(n0 lambda) sum_j D_ij (phi_j - phi_i) w_ij`
//!   (Laplacian radius, lattice `n0` and `lambda`) with the harmonic mean `D_ij` of
//!   `D = nu + nu_t/sigma`, summed over **fluid neighbours only**: no flux through walls (the
//!   wall function below replaces it) and none through the free surface (no neighbours there).
//! * Time integration (guide 3, SPHinXsys `K_/E_TurbulentModelInner::update`): explicit
//!   production and diffusion, linearised implicit sinks, which keep k and eps positive for
//!   any `dt`:
//!   `k^{n+1} = (k + dt (P_k + Diff_k)) / (1 + dt eps/k)`,
//!   `eps^{n+1} = (eps + dt (C1 (eps/k) P_k + Diff_eps)) / (1 + dt C2 eps/k)`,
//!   all right-hand sides at step n, then `k >= 1e-10`, `eps >= 1e-12` (SI).
//! * Initial values: uniform `k0` (default 1e-6 m^2/s^2, a velocity scale of 1 mm/s) and
//!   `eps0 = C_mu k0^2 / nu_t0` with `nu_t0` = 1e-6 m^2/s (the molecular viscosity of water),
//!   so the initial eddy viscosity is negligible (guide 3, "Initial values").
//! * Wall treatment (guide 3, "Walls"; SPHinXsys `StandardWallFunctionCorrection`), when
//!   [`KEpsilon::wall_function`] is on: a fluid particle whose nearest solid neighbour lies
//!   closer than `1.5 l0` is in the first fluid layer. Its wall distance follows the
//!   half-spacing convention (the physical wall lies halfway between the wall-particle row and
//!   the first fluid row): `y_p = d_w - l0/2` (clipped to `>= l0/4`), `d_w` the distance to the
//!   nearest solid particle, whose direction gives the wall normal; `U_t` is the tangential
//!   velocity relative to that particle. With `y* = C_mu^{1/4} k^{1/2} y_p / nu`:
//!   - `y* >= 11.225` (log layer): `u+ = ln(E y*)/kappa`, `u_tau^2 = C_mu^{1/4} k^{1/2} U_t/u+`,
//!     `P_k = u_tau^3/(kappa y_p)` (i.e. `u_tau^2 dU/dn` with the log-law gradient) and
//!     `eps = C_mu^{3/4} k^{3/2}/(kappa y_p)`;
//!   - otherwise (viscous sublayer): `P_k = 0`, `eps = 2 k nu / y_p^2`.
//!
//!   The first-layer k is advanced with these `P_k` and sink `eps/k`; its eps is not
//!   transported but set to the wall value at the new k. The momentum wall shear
//!   `tau_w = rho u_tau^2` of the guide is **not** applied (that lives in the viscous
//!   predictor of `step.rs`); the wall still acts through the no-slip wall particles.

use super::{ClosureInfo, FlowContext, TurbulenceClosure};
use crate::error::MpsError;
use crate::math::{Real, D};
use crate::operators::harmonic_mean;
use crate::particles::ParticleKind;
use crate::weight::{Standard, WeightFn};
use rayon::prelude::*;

/// Lower clip of k (m^2/s^2), guide 3.
pub const K_MIN: Real = 1e-10;
/// Lower clip of epsilon (m^2/s^3), guide 3.
pub const EPS_MIN: Real = 1e-12;
/// Log-law constant `E` of a smooth wall.
const E_WALL: Real = 9.8;
/// `y*` threshold between the viscous sublayer and the log layer.
const Y_STAR_LAMINAR: Real = 11.225;

/// The k-epsilon closure; owns k and epsilon of every particle.
#[derive(Clone, Debug)]
pub struct KEpsilon {
    /// `C_mu` of Eq. 11 (dimensionless).
    pub c_mu: Real,
    /// `sigma_k` of Eq. 14 (dimensionless).
    pub sigma_k: Real,
    /// `sigma_eps` of Eq. 20 (dimensionless).
    pub sigma_eps: Real,
    /// `C_eps,1` of Eq. 18 (dimensionless).
    pub c1: Real,
    /// `C_eps,2` of Eq. 18 (dimensionless).
    pub c2: Real,
    /// von Karman constant of the wall function (dimensionless).
    pub kappa: Real,
    /// Initial turbulent kinetic energy `k0` (m^2/s^2).
    pub k0: Real,
    /// Initial eddy viscosity `nu_t0` (m^2/s); `eps0 = C_mu k0^2 / nu_t0`.
    pub nu_t0: Real,
    /// Production limiter of Eq. 16 on (`true`) or plain `P_k = nu_t S^2` (`false`).
    pub limiter: bool,
    /// Wall function on the first fluid layer (see the module doc).
    pub wall_function: bool,
    k: Vec<Real>,
    eps: Vec<Real>,
    nu_t: Vec<Real>,
    diff_k: Vec<Real>,
    diff_eps: Vec<Real>,
    /// Wall distance `y_p` (m) of first-layer particles, 0 elsewhere.
    y_wall: Vec<Real>,
    /// Tangential slip `U_t` (m/s) of first-layer particles.
    u_wall: Vec<Real>,
}

impl Default for KEpsilon {
    fn default() -> Self {
        Self {
            c_mu: 0.09,
            sigma_k: 1.0,
            sigma_eps: 1.3,
            c1: 1.44,
            c2: 1.92,
            kappa: 0.41,
            k0: 1e-6,
            nu_t0: 1e-6,
            limiter: true,
            wall_function: true,
            k: Vec::new(),
            eps: Vec::new(),
            nu_t: Vec::new(),
            diff_k: Vec::new(),
            diff_eps: Vec::new(),
            y_wall: Vec::new(),
            u_wall: Vec::new(),
        }
    }
}

impl KEpsilon {
    /// Initial dissipation `eps0 = C_mu k0^2 / nu_t0` (m^2/s^3).
    pub fn eps0(&self) -> Real {
        self.c_mu * self.k0 * self.k0 / self.nu_t0
    }

    /// Sets `n` particles to the initial state `k0`, `eps0`.
    pub fn reset(&mut self, n: usize) {
        let e0 = self.eps0();
        self.k.clear();
        self.k.resize(n, self.k0);
        self.eps.clear();
        self.eps.resize(n, e0);
    }

    /// Sets every particle to `k` (m^2/s^2) and `eps` (m^2/s^3) (tests, restarts).
    pub fn set_uniform(&mut self, n: usize, k: Real, eps: Real) {
        self.k.clear();
        self.k.resize(n, k);
        self.eps.clear();
        self.eps.resize(n, eps);
    }

    /// Turbulent kinetic energy per particle (m^2/s^2).
    pub fn k(&self) -> &[Real] {
        &self.k
    }

    /// Dissipation rate per particle (m^2/s^3).
    pub fn epsilon(&self) -> &[Real] {
        &self.eps
    }

    /// Mutable k and epsilon (initial conditions from a case).
    pub fn state_mut(&mut self) -> (&mut [Real], &mut [Real]) {
        (&mut self.k, &mut self.eps)
    }

    /// Grows or shrinks the state to `n` particles (new ones at `k0`, `eps0`).
    fn ensure_len(&mut self, n: usize) {
        if self.k.len() != n || self.eps.len() != n {
            let e0 = self.eps0();
            self.k.resize(n, self.k0);
            self.eps.resize(n, e0);
        }
    }

    /// `nu_t = min(C_mu k^2/eps, nu_t_max)` on fluid particles, 0 on solids.
    fn fill_nu_t(&self, ctx: &FlowContext, out: &mut [Real]) -> ClosureInfo {
        let mut info = ClosureInfo::default();
        for (i, o) in out.iter_mut().enumerate() {
            *o = if ctx.kind[i] == ParticleKind::Fluid {
                let raw = self.c_mu * self.k[i] * self.k[i] / self.eps[i];
                if raw > ctx.nu_t_max {
                    info.capped += 1;
                    ctx.nu_t_max
                } else {
                    raw
                }
            } else {
                0.0
            };
            info.max_nu_t = info.max_nu_t.max(*o);
        }
        info
    }

    /// First-layer detection: `y_p` and `U_t` for fluid particles next to a solid.
    fn find_wall_layer(&mut self, ctx: &FlowContext) {
        let np = ctx.pos.len();
        self.y_wall.clear();
        self.y_wall.resize(np, 0.0);
        self.u_wall.clear();
        self.u_wall.resize(np, 0.0);
        if !self.wall_function {
            return;
        }
        let (nb, kind, vel, l0) = (ctx.neighbours, ctx.kind, ctx.vel, ctx.l0);
        let pairs = nb.pairs_within(1.5 * l0);
        self.y_wall
            .par_iter_mut()
            .zip(self.u_wall.par_iter_mut())
            .enumerate()
            .for_each(|(i, (y, u))| {
                if kind[i] != ParticleKind::Fluid {
                    return;
                }
                // The nearest solid neighbour closer than 1.5 l0 (the first in list order on a
                // tie).
                let mut best = (1.5 * l0, None);
                pairs.for_each(i, |j, rij, r| {
                    if kind[j].is_solid() && r < best.0 {
                        best = (r, Some((j, rij)));
                    }
                });
                let Some((j, rij)) = best.1 else {
                    return;
                };
                // r_ij points from i to the wall particle; the wall normal points back into the fluid.
                let n = -rij / best.0;
                let rel = vel[i] - vel[j];
                *u = (rel - n * rel.dot(&n)).norm();
                *y = (best.0 - 0.5 * l0).max(0.25 * l0);
            });
    }
}

impl TurbulenceClosure for KEpsilon {
    fn name(&self) -> &'static str {
        "k-epsilon"
    }

    fn needs_strain_rate(&self) -> bool {
        true
    }

    fn eddy_viscosity(
        &mut self,
        ctx: &FlowContext,
        nu_t: &mut [Real],
    ) -> Result<ClosureInfo, MpsError> {
        self.ensure_len(ctx.pos.len());
        Ok(self.fill_nu_t(ctx, nu_t))
    }

    fn advance(&mut self, ctx: &FlowContext, dt: Real) -> Result<(), MpsError> {
        let np = ctx.pos.len();
        self.ensure_len(np);
        let mut nu_t = std::mem::take(&mut self.nu_t);
        nu_t.resize(np, 0.0);
        self.fill_nu_t(ctx, &mut nu_t);
        self.find_wall_layer(ctx);

        // Diffusion over fluid neighbours only, harmonic-mean diffusivity (guide 1.3, 3).
        let lap = &ctx.reference.laplacian;
        let (re, c) = (lap.re, 2.0 * D / (lap.n0 * lap.lambda));
        let (nb, kind, nu) = (ctx.neighbours, ctx.kind, ctx.nu);
        let (sk, se) = (self.sigma_k, self.sigma_eps);
        let (kv, ev, nt) = (&self.k, &self.eps, &nu_t);
        let pairs = nb.pairs_within(re);
        self.diff_k.resize(np, 0.0);
        self.diff_eps.resize(np, 0.0);
        self.diff_k
            .par_iter_mut()
            .zip(self.diff_eps.par_iter_mut())
            .enumerate()
            .for_each(|(i, (dk, de))| {
                let (mut sk_sum, mut se_sum) = (0.0, 0.0);
                if kind[i] == ParticleKind::Fluid {
                    let (dki, dei) = (nu + nt[i] / sk, nu + nt[i] / se);
                    pairs.for_each(i, |j, _, r| {
                        if kind[j] == ParticleKind::Fluid {
                            let w = Standard::w(r, re);
                            sk_sum += harmonic_mean(dki, nu + nt[j] / sk) * (kv[j] - kv[i]) * w;
                            se_sum += harmonic_mean(dei, nu + nt[j] / se) * (ev[j] - ev[i]) * w;
                        }
                    });
                }
                *dk = c * sk_sum;
                *de = c * se_sum;
            });
        self.nu_t = nu_t;

        // Sources and linearised implicit sinks.
        let (c_mu, c1, c2, kappa) = (self.c_mu, self.c1, self.c2, self.kappa);
        let sqrt_cmu = c_mu.sqrt();
        let (cmu14, cmu34) = (c_mu.powf(0.25), c_mu.powf(0.75));
        let limiter = self.limiter;
        let strain = ctx.strain_rate;
        for i in 0..np {
            if kind[i] != ParticleKind::Fluid {
                continue;
            }
            let (k, e) = (self.k[i], self.eps[i]);
            let (k_new, e_new) = if self.y_wall[i] > 0.0 {
                let (y_p, u_t) = (self.y_wall[i], self.u_wall[i]);
                let y_star = cmu14 * k.sqrt() * y_p / nu.max(1e-12);
                let log_layer = y_star >= Y_STAR_LAMINAR;
                let wall_eps = |k: Real| {
                    if log_layer {
                        cmu34 * k.powf(1.5) / (kappa * y_p)
                    } else {
                        2.0 * k * nu / (y_p * y_p)
                    }
                };
                let p = if log_layer {
                    let u_plus = (E_WALL * y_star).ln() / kappa;
                    let u_tau = (cmu14 * k.sqrt() * u_t / u_plus).sqrt();
                    u_tau * u_tau * u_tau / (kappa * y_p)
                } else {
                    0.0
                };
                let k_new =
                    ((k + dt * (p + self.diff_k[i])) / (1.0 + dt * wall_eps(k) / k)).max(K_MIN);
                (k_new, wall_eps(k_new))
            } else {
                let s = strain.get(i).copied().unwrap_or(0.0);
                let a = c_mu * s * k / e;
                let p = if limiter {
                    a.min(sqrt_cmu) * k * s
                } else {
                    a * k * s
                };
                let ratio = e / k;
                let k_new = (k + dt * (p + self.diff_k[i])) / (1.0 + dt * ratio);
                let e_new =
                    (e + dt * (c1 * ratio * p + self.diff_eps[i])) / (1.0 + dt * c2 * ratio);
                (k_new, e_new)
            };
            if !(k_new.is_finite() && e_new.is_finite()) {
                return Err(MpsError::NonFinite {
                    step: 0,
                    particle: i,
                    field: "k-epsilon state",
                });
            }
            self.k[i] = k_new.max(K_MIN);
            self.eps[i] = e_new.max(EPS_MIN);
        }
        Ok(())
    }

    fn permute(&mut self, perm: &[u32]) {
        for v in [&mut self.k, &mut self.eps] {
            if v.len() == perm.len() {
                let old = v.clone();
                for (dst, &p) in v.iter_mut().zip(perm) {
                    *dst = old[p as usize];
                }
            }
        }
    }

    fn fields(&self) -> Vec<(&'static str, &[Real])> {
        vec![("k", &self.k), ("epsilon", &self.eps)]
    }

    fn state(&self) -> Vec<(&'static str, &[Real])> {
        vec![("k", &self.k), ("epsilon", &self.eps)]
    }

    fn set_state(&mut self, name: &str, values: &[Real]) -> Result<(), MpsError> {
        if let Some(&bad) = values.iter().find(|v| !(v.is_finite() && **v > 0.0)) {
            return Err(MpsError::InvalidParams(format!(
                "k-epsilon state '{name}' holds {bad}, expected finite values > 0"
            )));
        }
        let dst = match name {
            "k" => &mut self.k,
            "epsilon" => &mut self.eps,
            other => {
                return Err(MpsError::InvalidParams(format!(
                    "k-epsilon has no state array '{other}' (expected k or epsilon)"
                )))
            }
        };
        dst.clear();
        dst.extend_from_slice(values);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::Neighbours;
    use crate::math::Vec2;
    use crate::weight::{Radii, Reference};
    use nalgebra::Matrix2;

    /// Guide 3: with k/eps = 1 s, an explicit sink at dt = 1 s drives k to 0 or below; the
    /// linearised implicit sink keeps k and eps strictly positive for any dt, also with a
    /// strong shear. Exact checks: positivity and finiteness, no tolerance.
    #[test]
    fn linearised_sinks_stay_positive_for_huge_steps() {
        let l0 = 0.01;
        let pos: Vec<Vec2> = (0..25)
            .map(|i| Vec2::new((i % 5) as Real * l0, (i / 5) as Real * l0))
            .collect();
        let np = pos.len();
        let kind = vec![ParticleKind::Fluid; np];
        let mut nb = Neighbours::new(Radii::default().max(l0), 0.0);
        nb.rebuild(&pos);
        let reference = Reference::from_lattice::<Standard>(l0, &Radii::default());
        let (vel, surface, n) = (vec![Vec2::zeros(); np], vec![false; np], vec![0.0; np]);
        let mut g = Matrix2::zeros();
        g[(0, 1)] = 50.0;
        let grad = vec![g; np];
        let s = vec![50.0; np];
        let ctx = FlowContext {
            pos: &pos,
            vel: &vel,
            kind: &kind,
            surface: &surface,
            n: &n,
            neighbours: &nb,
            reference: &reference,
            velocity_gradient: &grad,
            strain_rate: &s,
            nu: 1e-6,
            l0,
            gravity: Vec2::zeros(),
            nu_t_max: 1e-3,
        };
        let mut ke = KEpsilon::default();
        ke.set_uniform(np, 1.0, 1.0);
        // A non-uniform start so that diffusion acts too.
        ke.state_mut().0[12] = 10.0;
        let mut nu_t = vec![0.0; np];
        for dt in [1.0, 10.0, 100.0] {
            let info = ke.eddy_viscosity(&ctx, &mut nu_t).unwrap();
            assert!(info.max_nu_t <= 1e-3 && nu_t.iter().all(|&v| v >= 0.0));
            ke.advance(&ctx, dt).unwrap();
            assert!(ke
                .k()
                .iter()
                .chain(ke.epsilon())
                .all(|&v| v.is_finite() && v > 0.0));
        }
    }

    #[test]
    fn permute_reorders_state() {
        let mut ke = KEpsilon::default();
        ke.set_uniform(3, 1.0, 2.0);
        ke.state_mut().0.copy_from_slice(&[1.0, 2.0, 3.0]);
        ke.permute(&[2, 0, 1]);
        assert_eq!(ke.k(), &[3.0, 1.0, 2.0]);
        assert!((ke.eps0() - 0.09 * 1e-12 / 1e-6).abs() < 1e-20);
    }
}
