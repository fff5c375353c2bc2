//! Parabolic eddy viscosity of the paper's Eq. 10 (numerics guide section 2 and flag F6):
//!
//! `nu_t,i = kappa u*_i z_i (1 - z_i / H_i)`, `kappa = 0.41`,
//!
//! with `z_i` the height of particle `i` above the bed below it and `H_i` the local water
//! depth, both found from the particles themselves (vertical convention of guide 2):
//!
//! * particles are binned into vertical columns of width `l0`, centred on the lattice
//!   columns (`c = round((x - x_min) / l0)`);
//! * bed of particle `i`: the highest solid (wall or dummy) particle of its column lying
//!   below `i`, plus `l0/2` (the guide's half-spacing convention: wall-row centres sit at
//!   `-l0/2` below the physical bed);
//! * surface of the column: the highest fluid particle of the column plus `l0/2`;
//! * `z_i` is clipped to `[l0/2, H_i]`; `nu_t = 0` when `z_i >= H_i` (airborne) or when no
//!   bed lies below `i` in its column (no bed, no boundary layer).
//!
//! Known limits of the column rule (documented, not handled): a splash droplet above the
//! column raises its surface, and fluid trapped under an overhanging solid sees the surface
//! of the fluid above that solid. The guide's refinements (first *connected* surface particle
//! above `i`, normal convention on steep slopes) are not implemented.
//!
//! Shear velocity ([`ShearVelocity`]):
//! * `Local` (default, guide option A): `u*_i = kappa z_i S_i` with `S_i` of Eq. 17 from the
//!   MPS velocity gradient, so `nu_t = kappa^2 z^2 (1 - z/H) S` (Prandtl's `l_m^2 S` with
//!   `l_m = kappa z sqrt(1 - z/H)`); in a log layer it returns the true `u*`.
//! * `BedLogLaw` (the paper's literal reading, guide option B, simplified): one `u*` per
//!   column from the smooth-bed log law at the fluid particle of the column closest to its
//!   bed (`U_t/u* = ln(E y_p u*/nu)/kappa`, `E = 9.8`, laminar `u* = sqrt(nu U_t/y_p)` when
//!   `y+ < 11.225`), `U_t` the horizontal velocity relative to the bed particle. No time
//!   averaging, rough beds or bed-normal projection: an approximation for flat or mildly
//!   sloping beds.
//!
//! Every `nu_t` is `>= 0` and capped at `FlowContext::nu_t_max` (the cap count is reported).
//! Column buffers live in the struct and are reused (no allocation after warm-up unless the
//! column count grows).

use super::{ClosureInfo, FlowContext, TurbulenceClosure};
use crate::error::MpsError;
use crate::math::Real;
use crate::particles::ParticleKind;

/// Where the mixing-length closure takes the shear velocity `u*_i` of Eq. 10 from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum ShearVelocity {
    /// Local shear velocity `u*_i = kappa z_i S_i` (guide option A; robust in breaking waves).
    #[default]
    Local,
    /// Column shear velocity from the smooth-bed log law at the first fluid layer (guide
    /// option B, simplified: no time averaging, vertical projection).
    BedLogLaw,
}

/// Log-law constant `E` of a smooth bed (SPHinXsys wall function; guide 2).
pub const LOG_LAW_E: Real = 9.8;
/// `y+` below which the laminar sublayer relation is used (guide 2).
pub const Y_PLUS_LAMINAR: Real = 11.225;

/// The parabolic eddy-viscosity closure of Eq. 10.
#[derive(Clone, Debug)]
pub struct MixingLength {
    /// von Karman constant `kappa` (dimensionless).
    pub kappa: Real,
    /// Source of the shear velocity.
    pub shear_velocity: ShearVelocity,
    /// Height above the bed `z_i` (m) of the last evaluation, after clipping (0 for solids
    /// and particles without a bed).
    z: Vec<Real>,
    /// Local depth `H_i` (m) of the last evaluation (0 for solids and particles without bed).
    depth: Vec<Real>,
    // Column scratch: CSR of the solid heights (sorted ascending) and their particle index.
    col_start: Vec<u32>,
    col_fill: Vec<u32>,
    solid_y: Vec<Real>,
    solid_idx: Vec<u32>,
    sort_buf: Vec<(Real, u32)>,
    /// Highest fluid centre of each column (m), `-inf` when the column has no fluid.
    top: Vec<Real>,
    /// Option B: per column, (smallest unclipped z, particle index, bed particle index).
    nearest: Vec<(Real, u32, u32)>,
    /// Option B: shear velocity of each column (m/s).
    u_star: Vec<Real>,
}

impl Default for MixingLength {
    fn default() -> Self {
        Self {
            kappa: 0.41,
            shear_velocity: ShearVelocity::Local,
            z: Vec::new(),
            depth: Vec::new(),
            col_start: Vec::new(),
            col_fill: Vec::new(),
            solid_y: Vec::new(),
            solid_idx: Vec::new(),
            sort_buf: Vec::new(),
            top: Vec::new(),
            nearest: Vec::new(),
            u_star: Vec::new(),
        }
    }
}

/// Smooth-bed log-law shear velocity (m/s) of a particle at distance `y_p` (m) from the bed
/// moving at `u_t` (m/s) relative to it, molecular viscosity `nu` (m^2/s). Fixed-point
/// iteration of `u* = kappa U_t / ln(E y_p u*/nu)`; the laminar relation
/// `u* = sqrt(nu U_t / y_p)` when the result has `y+ = y_p u*/nu < 11.225`.
pub fn log_law_shear_velocity(u_t: Real, y_p: Real, nu: Real, kappa: Real) -> Real {
    let u_t = u_t.abs();
    if !(u_t > 0.0 && y_p > 0.0) {
        return 0.0;
    }
    let nu = nu.max(1e-12);
    let laminar = (nu * u_t / y_p).sqrt();
    let mut u = laminar.max(1e-12);
    for _ in 0..60 {
        // ln(E y+) > 1 keeps the iteration contracting (|d/du| = 1/ln(E y+) at the fixed point).
        let l = (LOG_LAW_E * y_p * u / nu).ln().max(1.0);
        let next = kappa * u_t / l;
        if (next - u).abs() <= 1e-14 * next {
            u = next;
            break;
        }
        u = next;
    }
    if y_p * u / nu < Y_PLUS_LAMINAR {
        laminar
    } else {
        u
    }
}

impl MixingLength {
    /// A closure with constant `kappa` and shear-velocity source `shear_velocity`.
    pub fn new(kappa: Real, shear_velocity: ShearVelocity) -> Self {
        Self {
            kappa,
            shear_velocity,
            ..Self::default()
        }
    }

    /// Heights above the bed `z_i` (m, clipped) of the last evaluation.
    pub fn heights(&self) -> &[Real] {
        &self.z
    }

    /// Local water depths `H_i` (m) of the last evaluation.
    pub fn depths(&self) -> &[Real] {
        &self.depth
    }

    /// Column-based `z_i` and `H_i` of every particle (0 for solids and bed-less fluid).
    fn locate(&mut self, ctx: &FlowContext) {
        let np = ctx.pos.len();
        let l0 = ctx.l0;
        self.z.clear();
        self.z.resize(np, 0.0);
        self.depth.clear();
        self.depth.resize(np, 0.0);
        let (mut x_min, mut x_max) = (Real::INFINITY, Real::NEG_INFINITY);
        for r in ctx.pos {
            x_min = x_min.min(r.x);
            x_max = x_max.max(r.x);
        }
        if np == 0 || !(x_max >= x_min) {
            return;
        }
        let ncol = ((x_max - x_min) / l0 + 0.5).floor() as usize + 1;
        let col = |x: Real| (((x - x_min) / l0 + 0.5).floor() as usize).min(ncol - 1);

        // Counting sort of the solids into columns, then ascending heights per column.
        self.col_start.clear();
        self.col_start.resize(ncol + 1, 0);
        self.top.clear();
        self.top.resize(ncol, Real::NEG_INFINITY);
        for i in 0..np {
            let c = col(ctx.pos[i].x);
            if ctx.kind[i].is_solid() {
                self.col_start[c + 1] += 1;
            } else {
                self.top[c] = self.top[c].max(ctx.pos[i].y);
            }
        }
        for c in 0..ncol {
            self.col_start[c + 1] += self.col_start[c];
        }
        let ns = self.col_start[ncol] as usize;
        self.col_fill.clear();
        self.col_fill.extend_from_slice(&self.col_start[..ncol]);
        self.sort_buf.clear();
        self.sort_buf.resize(ns, (0.0, 0));
        for i in 0..np {
            if ctx.kind[i].is_solid() {
                let c = col(ctx.pos[i].x);
                let k = self.col_fill[c] as usize;
                self.sort_buf[k] = (ctx.pos[i].y, i as u32);
                self.col_fill[c] += 1;
            }
        }
        self.solid_y.clear();
        self.solid_idx.clear();
        for c in 0..ncol {
            let s = &mut self.sort_buf[self.col_start[c] as usize..self.col_start[c + 1] as usize];
            s.sort_unstable_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        }
        self.solid_y.extend(self.sort_buf.iter().map(|e| e.0));
        self.solid_idx.extend(self.sort_buf.iter().map(|e| e.1));

        self.nearest.clear();
        self.nearest
            .resize(ncol, (Real::INFINITY, u32::MAX, u32::MAX));
        for i in 0..np {
            if ctx.kind[i] != ParticleKind::Fluid {
                continue;
            }
            let c = col(ctx.pos[i].x);
            let (a, b) = (self.col_start[c] as usize, self.col_start[c + 1] as usize);
            let ys = &self.solid_y[a..b];
            let y = ctx.pos[i].y;
            let below = ys.partition_point(|&w| w < y);
            if below == 0 {
                continue; // no bed under this particle
            }
            let bed = ys[below - 1] + 0.5 * l0;
            let h = self.top[c] + 0.5 * l0 - bed;
            let z_raw = y - bed;
            if z_raw < self.nearest[c].0 {
                self.nearest[c] = (z_raw, i as u32, self.solid_idx[a + below - 1]);
            }
            self.depth[i] = h.max(0.0);
            self.z[i] = z_raw.max(0.5 * l0).min(self.depth[i]);
        }
    }
}

impl TurbulenceClosure for MixingLength {
    fn name(&self) -> &'static str {
        "mixing-length"
    }

    fn needs_strain_rate(&self) -> bool {
        self.shear_velocity == ShearVelocity::Local
    }

    fn eddy_viscosity(
        &mut self,
        ctx: &FlowContext,
        nu_t: &mut [Real],
    ) -> Result<ClosureInfo, MpsError> {
        self.locate(ctx);
        let kappa = self.kappa;
        if self.shear_velocity == ShearVelocity::BedLogLaw {
            self.u_star.clear();
            self.u_star.resize(self.nearest.len(), 0.0);
            for (c, &(z_raw, i, w)) in self.nearest.iter().enumerate() {
                if i != u32::MAX {
                    let (i, w) = (i as usize, w as usize);
                    let u_t = ctx.vel[i].x - ctx.vel[w].x;
                    let y_p = z_raw.max(0.5 * ctx.l0);
                    self.u_star[c] = log_law_shear_velocity(u_t, y_p, ctx.nu, kappa);
                }
            }
        }
        // Column index again (same rule as `locate`) for option B.
        let x_min = ctx.pos.iter().map(|r| r.x).fold(Real::INFINITY, Real::min);
        let ncol = self.top.len().max(1);
        let mut info = ClosureInfo::default();
        for i in 0..nu_t.len() {
            let (z, h) = (self.z[i], self.depth[i]);
            let raw = if ctx.kind[i] != ParticleKind::Fluid || h <= 0.0 || z >= h {
                0.0
            } else {
                let u_star = match self.shear_velocity {
                    ShearVelocity::Local => kappa * z * ctx.strain_rate[i],
                    ShearVelocity::BedLogLaw => {
                        let c = (((ctx.pos[i].x - x_min) / ctx.l0 + 0.5).floor() as usize)
                            .min(ncol - 1);
                        self.u_star[c]
                    }
                };
                (kappa * u_star * z * (1.0 - z / h)).max(0.0)
            };
            // A NaN strain rate must not hide behind `min`: report it.
            if !raw.is_finite() {
                return Err(MpsError::NonFinite {
                    step: 0,
                    particle: i,
                    field: "mixing-length nu_t",
                });
            }
            let v = if raw > ctx.nu_t_max {
                info.capped += 1;
                ctx.nu_t_max
            } else {
                raw
            };
            nu_t[i] = v;
            info.max_nu_t = info.max_nu_t.max(v);
        }
        Ok(info)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The fixed point satisfies the log law it solves, to the iteration tolerance.
    #[test]
    fn log_law_inverts() {
        let (nu, kappa, y_p) = (1e-6, 0.41, 0.005);
        for u_star in [0.01, 0.05, 0.2] {
            let u_t = u_star / kappa * (LOG_LAW_E * y_p * u_star / nu).ln();
            let got = log_law_shear_velocity(u_t, y_p, nu, kappa);
            assert!((got - u_star).abs() < 1e-10 * u_star, "{got} vs {u_star}");
        }
        // Laminar sublayer: y+ = 0.005 * 1e-4 / 1e-6 = 0.5 < 11.225.
        let u_t = 1e-4 * 1e-4 * 0.005 / 1e-6; // U = u*^2 y / nu with u* = 1e-4
        let got = log_law_shear_velocity(u_t, y_p, nu, kappa);
        assert!((got - 1e-4).abs() < 1e-12, "{got}");
        assert_eq!(log_law_shear_velocity(0.0, y_p, nu, kappa), 0.0);
    }
}
