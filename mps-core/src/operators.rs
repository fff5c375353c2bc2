//! MPS differential operators (paper section 2.1; numerics guide 1.2-1.4).
//!
//! Every operator writes into a caller-provided slice (`*_into`) so the time step allocates
//! nothing. Pair loops run over the CSR [`Neighbours`] list and skip pairs beyond the
//! operator's own radius `re`. Each particle `i` is computed independently (rayon), with a
//! fixed summation order, so results do not depend on the thread count.
//!
//! * Number density, Eq. 5: `n_i = sum_j w(|r_ij|)`.
//! * Gradient, Eq. 6 and its corrections: `<grad P>_i = d/n0 sum_j B_ij r_ij w_ij / |r_ij|^2`
//!   with `B_ij = P_j - P^_i` (standard, Koshizuka et al. 1998), `(P_i + P_j) - (P^_i + P^_j)`
//!   (CMPS, Khayyer & Gotoh 2008, momentum-conserving) or `(P_i + P_j) - 2 P^_i` (the paper's
//!   printed Eq. 6; numerics guide flag F2). `P^_i` is Eq. 7's local minimum.
//! * Laplacian, Eq. 8: `<lap phi>_i = 2d/(n0 lambda) sum_j (phi_j - phi_i) w_ij`, and its
//!   variable-diffusivity form with harmonic-mean `D_ij` (numerics guide 1.3). Its wall
//!   treatment ([`WallViscosity`]): solid neighbours show the fluid either the wall velocity
//!   (plain) or the mirrored wall velocity of Morris, Fox & Zhu (1997, Eq. 30), which puts
//!   the no-slip plane on the physical wall surface (default).
//! * Divergence (guide 1.4): `<div u>_i = d/n0 sum_j (u_j - u_i) . r_ij w_ij / |r_ij|^2`.
//! * Higher-order pair (guide 1.3): HL Laplacian `(2d/s_f) sum (re/r^3) phi_ij` (Khayyer &
//!   Gotoh 2010) and HS divergence `(d/s_f) sum (re/r^3) r_ij . u_ij` (Khayyer & Gotoh 2009),
//!   normalised by `s_f = sum re/|r_j|` so that both are exact on the lattice.

use crate::grid::Neighbours;
use crate::math::{Real, Vec2, D};
use crate::particles::ParticleKind;
use crate::weight::{Standard, WeightFn};
use nalgebra::Matrix2;
use rayon::prelude::*;

/// Which pressure-gradient model to use.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Hash)]
pub enum GradientForm {
    /// Koshizuka et al. (1998): `P_j - P^_i`.
    Standard,
    /// Khayyer & Gotoh (2008) CMPS: `(P_i + P_j) - (P^_i + P^_j)`; conserves momentum, but
    /// with Eq. 7's P^ it gives zero gradient for a hydrostatic field (README, deviations).
    Cmps,
    /// The paper's Eq. 6 as printed: `(P_i + P_j) - 2 P^_i` (numerics guide flag F2).
    PaperEq6,
    /// Plain difference `P_j - P_i`, meant to be used with the corrective matrix (Khayyer &
    /// Gotoh 2011; the least-squares MPS of Tamai & Koshizuka 2014 uses the same difference).
    /// The P^ shift of the other forms adds `2 (P_i - P^_i) sum r_ij w / r^2`, a push away
    /// from the neighbours that vanishes on a full lattice but not next to the free surface,
    /// where it lifts the second row (measured: it expands a still-water column by 0.1% in
    /// 0.4 s and feeds the residual motion). With the corrective matrix, the difference form
    /// is exact for linear fields on any neighbourhood. The higher-order variant's form.
    #[default]
    Difference,
}

impl GradientForm {
    /// The pressure bracket of pair `(i, j)` that multiplies `r_ij w / r^2` (see the variants).
    #[inline(always)]
    fn bracket(self, pressure: &[Real], p_hat: &[Real], i: usize, j: usize) -> Real {
        match self {
            GradientForm::Standard => pressure[j] - p_hat[i],
            GradientForm::Cmps => (pressure[i] + pressure[j]) - (p_hat[i] + p_hat[j]),
            GradientForm::PaperEq6 => (pressure[i] + pressure[j]) - 2.0 * p_hat[i],
            GradientForm::Difference => pressure[j] - pressure[i],
        }
    }
}

/// Number density `n_i` (Eq. 5) of every particle over every neighbour kind, radius `re`.
pub fn number_density_into(nb: &Neighbours, re: Real, out: &mut [Real]) {
    number_density_with_into::<Standard>(nb, re, out);
}

/// Eq. 5 with another weight function `W` (e.g. [`crate::weight::WendlandC2`]).
pub fn number_density_with_into<W: crate::weight::WeightFn>(
    nb: &Neighbours,
    re: Real,
    out: &mut [Real],
) {
    let pairs = nb.pairs_within(re);
    out.par_iter_mut().enumerate().for_each(|(i, n)| {
        let mut s = 0.0;
        // Pairs at |r_ij| >= re weigh 0 and are not visited (adding 0.0 to a sum that
        // started at +0.0 would leave its bits unchanged).
        pairs.for_each(i, |_, _, r| s += W::w(r, re));
        *n = s;
    });
}

/// [`number_density_into`] (Eq. 4 weight, into `out`) and [`number_density_with_into`]
/// with `W` (into `out_w`) in one pass over the pairs; each sum has the bits of its own
/// function.
pub fn number_density_pair_into<W: crate::weight::WeightFn>(
    nb: &Neighbours,
    re: Real,
    out: &mut [Real],
    out_w: &mut [Real],
) {
    let pairs = nb.pairs_within(re);
    out.par_iter_mut()
        .zip(out_w.par_iter_mut())
        .enumerate()
        .for_each(|(i, (n, nw))| {
            let (mut s, mut sw) = (0.0, 0.0);
            pairs.for_each(i, |_, _, r| {
                s += Standard::w(r, re);
                sw += W::w(r, re);
            });
            *n = s;
            *nw = sw;
        });
}

/// Number of neighbours of every particle within `re`.
pub fn neighbour_count_into(nb: &Neighbours, re: Real, out: &mut [u32]) {
    let pairs = nb.pairs_within(re);
    out.par_iter_mut().enumerate().for_each(|(i, c)| {
        let mut m = 0u32;
        pairs.for_each(i, |_, _, _| m += 1);
        *c = m;
    });
}

/// Eq. 7: `P^_i = min(P_i, min_j P_j)` over fluid and wall neighbours within `re` (dummy
/// particles excluded, as in the textbook code's `setMinimumPressure`).
pub fn min_pressure_into(
    nb: &Neighbours,
    kind: &[ParticleKind],
    pressure: &[Real],
    re: Real,
    out: &mut [Real],
) {
    let pairs = nb.pairs_within(re);
    out.par_iter_mut().enumerate().for_each(|(i, m)| {
        let mut v = pressure[i];
        pairs.for_each(i, |j, _, _| {
            if kind[j] != ParticleKind::Dummy {
                v = v.min(pressure[j]);
            }
        });
        *m = v;
    });
}

/// Pressure gradient of every fluid particle (zero for solids), radius `re`, lattice `n0`.
/// Dummy particles are excluded from the sum (textbook `calculatePressureGradient`).
#[allow(clippy::too_many_arguments)]
pub fn pressure_gradient_into(
    nb: &Neighbours,
    kind: &[ParticleKind],
    pressure: &[Real],
    p_hat: &[Real],
    re: Real,
    n0: Real,
    form: GradientForm,
    out: &mut [Vec2],
) {
    pressure_gradient_ext_into(nb, kind, pressure, p_hat, re, n0, form, false, out)
}

/// As [`pressure_gradient_into`]; `with_dummies` also sums over dummy particles (whose
/// pressure must then be set, e.g. by hydrostatic extrapolation).
#[allow(clippy::too_many_arguments)]
pub fn pressure_gradient_ext_into(
    nb: &Neighbours,
    kind: &[ParticleKind],
    pressure: &[Real],
    p_hat: &[Real],
    re: Real,
    n0: Real,
    form: GradientForm,
    with_dummies: bool,
    out: &mut [Vec2],
) {
    let c = D / n0;
    let pairs = nb.pairs_within(re);
    out.par_iter_mut().enumerate().for_each(|(i, g)| {
        let mut s = Vec2::zeros();
        if kind[i] == ParticleKind::Fluid {
            pairs.for_each(i, |j, rij, r| {
                if with_dummies || kind[j] != ParticleKind::Dummy {
                    let b = form.bracket(pressure, p_hat, i, j);
                    s += rij * (b * Standard::w(r, re) / (r * r));
                }
            });
        }
        *g = s * c;
    });
}

/// Corrective matrix of Khayyer & Gotoh (2011) / Randles & Libersky, scaled so that it
/// multiplies the `d/n0`-normalised gradient: `M_i = (1/d) C_i^{-1}` with
/// `C_i = (1/n0) sum_j (r_ij x r_ij) w_ij / |r_ij|^2` over the same neighbours as the
/// gradient. `M_i = I` on a full lattice; with a truncated neighbourhood (free surface,
/// missing dummies) `M_i <grad P>_i` is exact for linear fields. Falls back to `I` when
/// `det(d C_i) < 1e-3` (near-singular, isolated particles).
pub fn gradient_correction_into(
    nb: &Neighbours,
    kind: &[ParticleKind],
    re: Real,
    n0: Real,
    with_dummies: bool,
    out: &mut [Matrix2<Real>],
) {
    let pairs = nb.pairs_within(re);
    out.par_iter_mut().enumerate().for_each(|(i, m)| {
        *m = Matrix2::identity();
        if kind[i] != ParticleKind::Fluid {
            return;
        }
        let mut c = Matrix2::zeros();
        pairs.for_each(i, |j, rij, r| {
            if r > 0.0 && (with_dummies || kind[j] != ParticleKind::Dummy) {
                c += rij * rij.transpose() * (Standard::w(r, re) / (r * r));
            }
        });
        let c = c * (D / n0);
        if c.determinant() > 1e-3 {
            if let Some(inv) = c.try_inverse() {
                *m = inv;
            }
        }
    });
}

/// [`pressure_gradient_ext_into`] followed by the corrective matrix of
/// [`gradient_correction_into`] (`out_i = M_i <grad P>_i`) in one pass over the pairs: each
/// sum keeps its own terms in pair order, so the result has the bits of the two passes and
/// the product (test `corrected_gradient_in_one_pass_equals_the_two_passes`).
#[allow(clippy::too_many_arguments)]
pub fn corrected_pressure_gradient_into(
    nb: &Neighbours,
    kind: &[ParticleKind],
    pressure: &[Real],
    p_hat: &[Real],
    re: Real,
    n0: Real,
    form: GradientForm,
    with_dummies: bool,
    out: &mut [Vec2],
) {
    let c = D / n0;
    let pairs = nb.pairs_within(re);
    out.par_iter_mut().enumerate().for_each(|(i, g)| {
        let mut s = Vec2::zeros();
        let mut m = Matrix2::identity();
        if kind[i] == ParticleKind::Fluid {
            let mut cm = Matrix2::zeros();
            pairs.for_each(i, |j, rij, r| {
                if with_dummies || kind[j] != ParticleKind::Dummy {
                    let b = form.bracket(pressure, p_hat, i, j);
                    let w = Standard::w(r, re);
                    s += rij * (b * w / (r * r));
                    if r > 0.0 {
                        cm += rij * rij.transpose() * (w / (r * r));
                    }
                }
            });
            let cm = cm * (D / n0);
            if cm.determinant() > 1e-3 {
                if let Some(inv) = cm.try_inverse() {
                    m = inv;
                }
            }
        }
        *g = m * (s * c);
    });
}

/// Standard gradient of a scalar field at every particle over all neighbours (no minimum
/// subtraction): `d/n0 sum (phi_j - phi_i) r_ij w / r^2`. Exact for linear fields on the lattice.
pub fn scalar_gradient_into(nb: &Neighbours, phi: &[Real], re: Real, n0: Real, out: &mut [Vec2]) {
    let c = D / n0;
    let pairs = nb.pairs_within(re);
    out.par_iter_mut().enumerate().for_each(|(i, g)| {
        let mut s = Vec2::zeros();
        pairs.for_each(i, |j, rij, r| {
            s += rij * ((phi[j] - phi[i]) * Standard::w(r, re) / (r * r));
        });
        *g = s * c;
    });
}

/// Velocity gradient tensor `G_i[(a, b)] = d u_a / d x_b` of every particle over all
/// neighbours (solids carry the wall velocity), standard MPS gradient form.
pub fn velocity_gradient_into(
    nb: &Neighbours,
    vel: &[Vec2],
    re: Real,
    n0: Real,
    out: &mut [Matrix2<Real>],
) {
    let c = D / n0;
    let pairs = nb.pairs_within(re);
    out.par_iter_mut().enumerate().for_each(|(i, g)| {
        let mut s = Matrix2::zeros();
        pairs.for_each(i, |j, rij, r| {
            let du = vel[j] - vel[i];
            s += du * rij.transpose() * (Standard::w(r, re) / (r * r));
        });
        *g = s * c;
    });
}

/// Scalar mean strain rate of Eq. 17, `S = sqrt(2 u_x^2 + 2 v_y^2 + (u_y + v_x)^2)`.
#[inline]
pub fn strain_rate(g: &Matrix2<Real>) -> Real {
    let (ux, uy, vx, vy) = (g[(0, 0)], g[(0, 1)], g[(1, 0)], g[(1, 1)]);
    (2.0 * ux * ux + 2.0 * vy * vy + (uy + vx) * (uy + vx)).sqrt()
}

/// Standard Laplacian (Eq. 8) of a scalar at every particle over all neighbours.
pub fn laplacian_into(
    nb: &Neighbours,
    phi: &[Real],
    re: Real,
    n0: Real,
    lambda: Real,
    out: &mut [Real],
) {
    let c = 2.0 * D / (n0 * lambda);
    let pairs = nb.pairs_within(re);
    out.par_iter_mut().enumerate().for_each(|(i, l)| {
        let mut s = 0.0;
        pairs.for_each(i, |j, _, r| s += (phi[j] - phi[i]) * Standard::w(r, re));
        *l = s * c;
    });
}

/// Harmonic mean `2 a b / (a + b)` (0 when both vanish).
#[inline]
pub fn harmonic_mean(a: Real, b: Real) -> Real {
    if a + b > 0.0 {
        2.0 * a * b / (a + b)
    } else {
        0.0
    }
}

/// Wall treatment of the viscous term (which velocity a solid neighbour shows the fluid).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum WallViscosity {
    /// Solid neighbours carry the wall velocity `u_w` as they are: the solid rows act like
    /// fluid at rest, so the no-slip plane sits behind the wall-particle row (measured
    /// 0.2 l0 behind it in plane Poiseuille start-up, `mps-core/tests/closures.rs`), not on
    /// the physical wall surface half-way between the wall row and the first fluid row.
    Plain,
    /// Mirrored velocity (Morris, Fox & Zhu 1997, Eq. 30; the same idea as the extrapolated
    /// wall velocity of Adami, Hu & Adams 2012): solid `j` shows fluid `i` the velocity
    /// `u_j = u_w - (d_j/d_i)(u_i - u_w)`, with `d_j` its distance behind the wall surface
    /// (`ParticleSet::wall_dist`) and `d_i = (r_i - r_j).n_j - d_j` the distance of `i` in
    /// front of it (`n_j` = `ParticleSet::wall_normal`; exact for flat walls, the tangent
    /// plane of the nearest surface point otherwise). A velocity linear in the wall distance
    /// that vanishes on the wall surface (relative to `u_w`) is continued exactly into the
    /// solid, so the no-slip plane is the physical surface. The pair term is
    /// `beta_ij (u_w - u_i)` with `beta_ij = 1 + d_j / max(d_i, min_distance l0)`. Solids
    /// without a wall surface (`wall_dist = 0`) and pairs with `d_i <= 0` (a fluid particle
    /// behind the tangent plane, e.g. beside a convex corner) use `beta = 1` (plain).
    Mirror {
        /// Floor of `d_i` as a multiple of `l0` (dimensionless). It bounds the drag of a
        /// particle that comes closer to the wall than the lattice allows; at the default
        /// 0.5 (the first fluid row of the lattice sits `l0/2` in front of the surface) it
        /// never acts on the initial lattice. Morris et al. cap `beta` at 1.5 instead, which
        /// in the Poiseuille test leaves 6-12% errors (the cap cuts the drag of the first
        /// rows by a factor of up to 5).
        min_distance: Real,
    },
}

impl WallViscosity {
    /// The default mirror (`min_distance = 0.5`).
    pub const MIRROR: WallViscosity = WallViscosity::Mirror { min_distance: 0.5 };

    /// The pair factor `beta_ij` for fluid `i` and solid `j`: `r_ij = r_j - r_i`, `normal`
    /// and `dist` the wall surface of `j`, `l0` the particle spacing (m).
    #[inline]
    pub fn beta(self, r_ij: Vec2, normal: Vec2, dist: Real, l0: Real) -> Real {
        match self {
            WallViscosity::Plain => 1.0,
            WallViscosity::Mirror { min_distance } => {
                if dist <= 0.0 {
                    return 1.0;
                }
                let d_i = -r_ij.dot(&normal) - dist;
                if d_i <= 0.0 {
                    return 1.0;
                }
                1.0 + dist / d_i.max(min_distance * l0)
            }
        }
    }
}

/// Wall surface of the solid particles, per particle (`ParticleSet::wall_normal`,
/// `ParticleSet::wall_dist`); empty slices mean "unknown everywhere".
#[derive(Clone, Copy, Debug)]
pub struct WallSurfaceData<'a> {
    /// Unit normal from the solid particle towards the fluid.
    pub normal: &'a [Vec2],
    /// Distance behind the wall surface (m).
    pub dist: &'a [Real],
    /// Particle spacing `l0` (m), the scale of [`WallViscosity::Mirror`]'s floor.
    pub l0: Real,
}

/// Viscous term `<div((nu + nu_t) grad u)>_i` (numerics guide 1.3) for every fluid particle
/// (zero for solids): `2d/(n0 lambda) sum_j D_ij (u_j - u_i) w_ij` with `D_i = nu + nu_t,i`.
/// Fluid-fluid pairs use the harmonic mean of `D_i` and `D_j`; fluid-solid pairs use `D_i`
/// (the solid has no eddy viscosity of its own, and a harmonic mean with the molecular value
/// would switch the turbulent wall stress off). Solid neighbours carry the wall velocity
/// `u_w`, which gives the no-slip condition; `wall` decides how they show it to the fluid
/// ([`WallViscosity`]: the pair term is `beta_ij D_i (u_w - u_i) w_ij`).
#[allow(clippy::too_many_arguments)]
pub fn viscous_term_into(
    nb: &Neighbours,
    kind: &[ParticleKind],
    vel: &[Vec2],
    nu: Real,
    nu_t: &[Real],
    re: Real,
    n0: Real,
    lambda: Real,
    wall: WallViscosity,
    surface: WallSurfaceData,
    out: &mut [Vec2],
) {
    let c = 2.0 * D / (n0 * lambda);
    let known = !surface.dist.is_empty();
    let pairs = nb.pairs_within(re);
    out.par_iter_mut().enumerate().for_each(|(i, a)| {
        let mut s = Vec2::zeros();
        if kind[i] == ParticleKind::Fluid {
            let di = nu + nu_t[i];
            pairs.for_each(i, |j, r_ij, r| {
                let dij = if kind[j] == ParticleKind::Fluid {
                    harmonic_mean(di, nu + nu_t[j])
                } else if known {
                    di * wall.beta(r_ij, surface.normal[j], surface.dist[j], surface.l0)
                } else {
                    di
                };
                s += (vel[j] - vel[i]) * (dij * Standard::w(r, re));
            });
        }
        *a = s * c;
    });
}

/// Standard divergence (guide 1.4) at every particle over all neighbours.
pub fn divergence_into(nb: &Neighbours, vel: &[Vec2], re: Real, n0: Real, out: &mut [Real]) {
    let c = D / n0;
    let pairs = nb.pairs_within(re);
    out.par_iter_mut().enumerate().for_each(|(i, dv)| {
        let mut s = 0.0;
        pairs.for_each(i, |j, rij, r| {
            s += (vel[j] - vel[i]).dot(&rij) * Standard::w(r, re) / (r * r);
        });
        *dv = s * c;
    });
}

/// Higher-order (HS) divergence, normalised: `(d/s_f) sum (re/r^3) r_ij . u_ij`.
pub fn hs_divergence_into(nb: &Neighbours, vel: &[Vec2], re: Real, s_f: Real, out: &mut [Real]) {
    let c = D / s_f;
    let pairs = nb.pairs_within(re);
    out.par_iter_mut().enumerate().for_each(|(i, dv)| {
        let mut s = 0.0;
        pairs.for_each(i, |j, rij, r| {
            if r > 0.0 {
                s += (vel[j] - vel[i]).dot(&rij) * re / (r * r * r);
            }
        });
        *dv = s * c;
    });
}

/// Higher-order (HL) Laplacian, normalised: `(2d/s_f) sum (re/r^3) (phi_j - phi_i)`.
pub fn hl_laplacian_into(nb: &Neighbours, phi: &[Real], re: Real, s_f: Real, out: &mut [Real]) {
    let c = 2.0 * D / s_f;
    let pairs = nb.pairs_within(re);
    out.par_iter_mut().enumerate().for_each(|(i, l)| {
        let mut s = 0.0;
        pairs.for_each(i, |j, _, r| {
            if r > 0.0 {
                s += (phi[j] - phi[i]) * re / (r * r * r);
            }
        });
        *l = s * c;
    });
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::weight::LatticeSums;

    fn lattice(m: i32, l0: Real) -> (Vec<Vec2>, usize) {
        let mut v = Vec::new();
        for iy in -m..=m {
            for ix in -m..=m {
                v.push(Vec2::new(ix as Real * l0, iy as Real * l0));
            }
        }
        let centre = v.len() / 2;
        (v, centre)
    }

    fn setup(re_f: Real) -> (Vec<Vec2>, usize, Neighbours, LatticeSums, Real) {
        let l0 = 0.01;
        let (pos, c) = lattice(6, l0);
        let mut nb = Neighbours::new(re_f * l0, 0.0);
        nb.rebuild(&pos);
        (
            pos,
            c,
            nb,
            LatticeSums::from_lattice::<Standard>(l0, re_f * l0),
            re_f * l0,
        )
    }

    /// Exactness on the lattice holds to rounding: 1e-9 relative is far above f64 round-off
    /// for sums of ~40 terms and far below any modelling error.
    const EXACT: Real = 1e-9;

    #[test]
    fn number_density_on_lattice_equals_n0() {
        for re_f in [2.1, 3.1, 4.0] {
            let (pos, c, nb, s, re) = setup(re_f);
            let mut n = vec![0.0; pos.len()];
            number_density_into(&nb, re, &mut n);
            assert!((n[c] - s.n0).abs() < EXACT * s.n0);
        }
    }

    #[test]
    fn pair_number_density_has_the_bits_of_its_two_twins() {
        // The fused pass must not change a single bit of either sum (the step relies on it:
        // the Eq. 4 density feeds the surface test, the C2 density the source).
        let l0 = 0.01;
        let (mut pos, _) = lattice(6, l0);
        for (k, p) in pos.iter_mut().enumerate() {
            // Deterministic jitter up to 0.2 l0 (a fixed pseudo-random sequence).
            let a = ((k as Real) * 12.9898).sin() * 43_758.545;
            let b = ((k as Real) * 78.233).sin() * 12_345.678;
            *p += Vec2::new(a - a.floor() - 0.5, b - b.floor() - 0.5) * (0.4 * l0);
        }
        let re = 2.1 * l0;
        let mut nb = Neighbours::new(re, 0.0);
        nb.rebuild(&pos);
        let np = pos.len();
        let (mut n, mut nw) = (vec![0.0; np], vec![0.0; np]);
        number_density_pair_into::<crate::weight::WendlandC2>(&nb, re, &mut n, &mut nw);
        let (mut n1, mut nw1) = (vec![0.0; np], vec![0.0; np]);
        number_density_into(&nb, re, &mut n1);
        number_density_with_into::<crate::weight::WendlandC2>(&nb, re, &mut nw1);
        let bits = |v: &[Real]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&n), bits(&n1));
        assert_eq!(bits(&nw), bits(&nw1));
        assert!(nw.iter().any(|&x| x > 0.0), "the C2 sums must not be empty");
    }

    #[test]
    fn gradient_of_linear_field_is_exact() {
        for re_f in [2.1, 3.1, 4.0] {
            let (pos, c, nb, s, re) = setup(re_f);
            let phi: Vec<Real> = pos.iter().map(|p| 3.0 * p.x - 2.0 * p.y + 1.0).collect();
            let mut g = vec![Vec2::zeros(); pos.len()];
            scalar_gradient_into(&nb, &phi, re, s.n0, &mut g);
            assert!(
                (g[c] - Vec2::new(3.0, -2.0)).norm() < EXACT * 3.0,
                "re={re_f}: {:?}",
                g[c]
            );
            // The pressure-gradient forms agree on a linear field (P^ cancels by symmetry
            // for CMPS and the Eq. 6 form; the standard form subtracts a constant).
            let kind = vec![ParticleKind::Fluid; pos.len()];
            let phat = vec![0.0; pos.len()];
            for form in [
                GradientForm::Standard,
                GradientForm::Cmps,
                GradientForm::PaperEq6,
                GradientForm::Difference,
            ] {
                pressure_gradient_into(&nb, &kind, &phi, &phat, re, s.n0, form, &mut g);
                assert!((g[c] - Vec2::new(3.0, -2.0)).norm() < 1e-8, "{form:?}");
            }
        }
    }

    /// The CMPS bracket `(P_i + P_j) - (P^_i + P^_j)` with `P^` the local minimum (Eq. 7) is
    /// blind to a linear pressure field on the lattice: `P - P^` is then constant, so the
    /// bracket is constant and its sum vanishes. A hydrostatic column gets no support and
    /// free-falls. The Eq. 6 bracket `(P_i + P_j) - 2 P^_i` and the standard one are exact.
    /// This is why the higher-order variant uses the Eq. 6 form (numerics guide F2 reads
    /// CMPS as consistent; this test shows it is not with a neighbourhood-minimum P^).
    #[test]
    fn gradient_forms_on_a_hydrostatic_field() {
        let (pos, c, nb, s, re) = setup(2.1);
        let p: Vec<Real> = pos.iter().map(|r| 1000.0 - 9810.0 * r.y).collect();
        let kind = vec![ParticleKind::Fluid; pos.len()];
        let mut phat = vec![0.0; pos.len()];
        min_pressure_into(&nb, &kind, &p, re, &mut phat);
        let mut g = vec![Vec2::zeros(); pos.len()];
        for (form, expect) in [
            (GradientForm::Standard, -9810.0),
            (GradientForm::PaperEq6, -9810.0),
            (GradientForm::Cmps, 0.0),
        ] {
            pressure_gradient_into(&nb, &kind, &p, &phat, re, s.n0, form, &mut g);
            assert!(
                (g[c].y - expect).abs() < 1e-6 * 9810.0,
                "{form:?}: {}",
                g[c].y
            );
            assert!(g[c].x.abs() < 1e-6 * 9810.0);
        }
    }

    #[test]
    fn laplacian_of_quadratic_is_exact() {
        for re_f in [2.1, 3.1, 4.0] {
            let (pos, c, nb, s, re) = setup(re_f);
            let phi: Vec<Real> = pos.iter().map(|p| p.norm_squared()).collect();
            let mut l = vec![0.0; pos.len()];
            laplacian_into(&nb, &phi, re, s.n0, s.lambda, &mut l);
            assert!((l[c] - 4.0).abs() < EXACT * 4.0, "re={re_f}: {}", l[c]);
        }
    }

    /// Couette shear u = (a y, 0) above a flat wall at y = 0 (wall row at -l0/2, dummy rows
    /// below, `d_j = -y_j`): the mirrored wall velocity continues the linear profile exactly
    /// into the solid, so the viscous term of every fluid particle vanishes (to round-off,
    /// 1e-9 of the single-pair scale `c nu a l0`); the plain treatment (solids at rest) pulls
    /// the near-wall rows back by O(nu a / l0), here more than 10% of that scale.
    #[test]
    fn mirrored_wall_velocity_is_exact_for_wall_shear() {
        let l0 = 0.01;
        let re = 3.1 * l0;
        let s = LatticeSums::from_lattice::<Standard>(l0, re);
        let mut pos = Vec::new();
        let mut kind = Vec::new();
        for j in -4..8 {
            for i in -6..=6 {
                pos.push(Vec2::new(i as Real * l0, (j as Real + 0.5) * l0));
                kind.push(match j {
                    -1 => ParticleKind::Wall,
                    j if j < -1 => ParticleKind::Dummy,
                    _ => ParticleKind::Fluid,
                });
            }
        }
        let normal: Vec<Vec2> = kind
            .iter()
            .map(|k| {
                if k.is_solid() {
                    Vec2::new(0.0, 1.0)
                } else {
                    Vec2::zeros()
                }
            })
            .collect();
        let dist: Vec<Real> = pos
            .iter()
            .zip(&kind)
            .map(|(r, k)| if k.is_solid() { -r.y } else { 0.0 })
            .collect();
        let a = 2.0;
        let vel: Vec<Vec2> = pos
            .iter()
            .zip(&kind)
            .map(|(r, k)| {
                if k.is_solid() {
                    Vec2::zeros()
                } else {
                    Vec2::new(a * r.y, 0.0)
                }
            })
            .collect();
        let mut nb = Neighbours::new(re, 0.0);
        nb.rebuild(&pos);
        let nu = 1e-3;
        let nu_t = vec![0.0; pos.len()];
        let scale = 2.0 * D / (s.n0 * s.lambda) * nu * a * l0;
        let surf = WallSurfaceData {
            normal: &normal,
            dist: &dist,
            l0,
        };
        // Largest viscous term on the centre column's first four rows under `wall`.
        let centre_rows = |wall: WallViscosity| -> Real {
            let mut out = vec![Vec2::zeros(); pos.len()];
            viscous_term_into(
                &nb, &kind, &vel, nu, &nu_t, re, s.n0, s.lambda, wall, surf, &mut out,
            );
            (0..pos.len())
                .filter(|&i| kind[i] == ParticleKind::Fluid && pos[i].x.abs() < 1e-12)
                .filter(|&i| pos[i].y < 4.0 * l0)
                .map(|i| out[i].norm())
                .fold(0.0, Real::max)
        };
        let mirror = centre_rows(WallViscosity::MIRROR);
        let plain = centre_rows(WallViscosity::Plain);
        assert!(mirror < 1e-9 * scale, "mirror: {mirror} vs scale {scale}");
        assert!(plain > 0.1 * scale, "plain: {plain} vs scale {scale}");
    }

    #[test]
    fn divergences_of_linear_field_are_exact() {
        for re_f in [2.1, 3.1, 4.0] {
            let (pos, c, nb, s, re) = setup(re_f);
            let u: Vec<Vec2> = pos
                .iter()
                .map(|p| Vec2::new(2.0 * p.x + p.y, 0.5 * p.y))
                .collect();
            let mut d = vec![0.0; pos.len()];
            divergence_into(&nb, &u, re, s.n0, &mut d);
            assert!((d[c] - 2.5).abs() < EXACT * 2.5);
            hs_divergence_into(&nb, &u, re, s.s_f, &mut d);
            assert!((d[c] - 2.5).abs() < EXACT * 2.5, "HS re={re_f}: {}", d[c]);
        }
    }

    #[test]
    fn normalised_hl_laplacian_is_exact() {
        for re_f in [2.1, 3.1, 4.0] {
            let (pos, c, nb, s, re) = setup(re_f);
            let phi: Vec<Real> = pos.iter().map(|p| p.norm_squared() + 3.0 * p.x).collect();
            let mut l = vec![0.0; pos.len()];
            hl_laplacian_into(&nb, &phi, re, s.s_f, &mut l);
            assert!((l[c] - 4.0).abs() < EXACT * 4.0, "re={re_f}: {}", l[c]);
        }
    }

    #[test]
    fn velocity_gradient_and_strain_rate() {
        let (pos, c, nb, s, re) = setup(2.1);
        // Simple shear u = (a y, 0): S = |a|.
        let u: Vec<Vec2> = pos.iter().map(|p| Vec2::new(0.7 * p.y, 0.0)).collect();
        let mut g = vec![Matrix2::zeros(); pos.len()];
        velocity_gradient_into(&nb, &u, re, s.n0, &mut g);
        assert!((g[c][(0, 1)] - 0.7).abs() < 1e-9);
        assert!((strain_rate(&g[c]) - 0.7).abs() < 1e-9);
    }

    #[test]
    fn cmps_gradient_is_antisymmetric_so_momentum_is_conserved() {
        // Jittered particles with arbitrary pressure: sum_i grad P_i (CMPS) = 0 when every
        // particle is fluid, because each pair term is antisymmetric.
        let l0 = 1.0;
        let mut g = crate::math::Lcg(5);
        let mut rnd = || g.next_f64();
        let mut pos = Vec::new();
        for iy in 0..12 {
            for ix in 0..12 {
                pos.push(Vec2::new(
                    ix as Real + 0.3 * rnd(),
                    iy as Real + 0.3 * rnd(),
                ));
            }
        }
        let p: Vec<Real> = (0..pos.len()).map(|_| 100.0 * rnd()).collect();
        let kind = vec![ParticleKind::Fluid; pos.len()];
        let mut nb = Neighbours::new(2.1 * l0, 0.0);
        nb.rebuild(&pos);
        let mut phat = vec![0.0; pos.len()];
        min_pressure_into(&nb, &kind, &p, 2.1, &mut phat);
        let mut g = vec![Vec2::zeros(); pos.len()];
        pressure_gradient_into(&nb, &kind, &p, &phat, 2.1, 6.5, GradientForm::Cmps, &mut g);
        let total: Vec2 = g.iter().sum();
        let scale: Real = g.iter().map(|v| v.norm()).sum();
        assert!(total.norm() < 1e-12 * scale, "{total:?} vs {scale}");
        pressure_gradient_into(
            &nb,
            &kind,
            &p,
            &phat,
            2.1,
            6.5,
            GradientForm::PaperEq6,
            &mut g,
        );
        let total6: Vec2 = g.iter().sum();
        assert!(
            total6.norm() > 1e-6 * scale,
            "the Eq. 6 form does not conserve momentum"
        );
    }

    #[test]
    fn corrected_gradient_in_one_pass_equals_the_two_passes() {
        // The naive twin: the gradient pass, the corrective-matrix pass, then the product.
        // Jittered fluid with wall and dummy rows, a coincident pair (r = 0) and an isolated
        // particle (singular matrix, identity fallback); every form, with and without the
        // dummies: the same bits.
        let l0 = 1.0;
        let mut g = crate::math::Lcg(11);
        let mut rnd = || g.next_f64() - 0.5;
        let (mut pos, mut kind) = (Vec::new(), Vec::new());
        for iy in 0..10 {
            for ix in 0..10 {
                pos.push(Vec2::new(
                    ix as Real + 0.3 * rnd(),
                    iy as Real + 0.3 * rnd(),
                ));
                kind.push(match iy {
                    0 => ParticleKind::Dummy,
                    1 => ParticleKind::Wall,
                    _ => ParticleKind::Fluid,
                });
            }
        }
        pos.push(pos[55]);
        kind.push(ParticleKind::Fluid);
        pos.push(Vec2::new(40.0, 40.0));
        kind.push(ParticleKind::Fluid);
        let p: Vec<Real> = (0..pos.len()).map(|_| 100.0 * rnd()).collect();
        let mut nb = Neighbours::new(2.1 * l0, 0.0);
        nb.rebuild(&pos);
        let mut phat = vec![0.0; pos.len()];
        min_pressure_into(&nb, &kind, &p, 2.1, &mut phat);
        let n = pos.len();
        for form in [
            GradientForm::Standard,
            GradientForm::Cmps,
            GradientForm::PaperEq6,
            GradientForm::Difference,
        ] {
            for dummies in [false, true] {
                let (mut two, mut corr) = (vec![Vec2::zeros(); n], vec![Matrix2::zeros(); n]);
                pressure_gradient_ext_into(
                    &nb, &kind, &p, &phat, 2.1, 6.5, form, dummies, &mut two,
                );
                gradient_correction_into(&nb, &kind, 2.1, 6.5, dummies, &mut corr);
                for (g, m) in two.iter_mut().zip(&corr) {
                    *g = m * *g;
                }
                let mut one = vec![Vec2::zeros(); n];
                corrected_pressure_gradient_into(
                    &nb, &kind, &p, &phat, 2.1, 6.5, form, dummies, &mut one,
                );
                let bits = |v: &[Vec2]| -> Vec<(u64, u64)> {
                    v.iter().map(|g| (g.x.to_bits(), g.y.to_bits())).collect()
                };
                assert_eq!(bits(&one), bits(&two), "{form:?}, dummies {dummies}");
            }
        }
    }

    /// Below a free surface the neighbourhood is one-sided. With the corrective matrix, the
    /// difference form is exact for a hydrostatic field there; the Eq. 6 bracket is not,
    /// because its `2 (P_i - P^_i) sum r_ij w / r^2` term no longer cancels: it adds an upward
    /// push to the second row (the particle below the surface row), the bias measured in the
    /// still-water tank. 1e-9 relative is round-off; the Eq. 6 error is 1.55% of rho g here
    /// (2 (P_i - P^_i) = 2 rho g l0 times the asymmetry of the truncated lattice), so the
    /// test asks for more than 1%, seven orders above round-off.
    #[test]
    fn difference_form_is_exact_below_a_surface() {
        let l0 = 0.01;
        let re = 2.1 * l0;
        let s = LatticeSums::from_lattice::<Standard>(l0, re);
        // Rows y = -6 l0 ... 0 (y = 0 is the surface row); the test particle is at y = -l0.
        let mut pos = Vec::new();
        for iy in -6..=0 {
            for ix in -6..=6 {
                pos.push(Vec2::new(ix as Real * l0, iy as Real * l0));
            }
        }
        let c = pos
            .iter()
            .position(|r| r.x.abs() < 1e-12 && (r.y + l0).abs() < 1e-12)
            .unwrap();
        let rho_g = 9810.0;
        let p: Vec<Real> = pos.iter().map(|r| -rho_g * r.y).collect();
        let kind = vec![ParticleKind::Fluid; pos.len()];
        let mut nb = Neighbours::new(re, 0.0);
        nb.rebuild(&pos);
        let mut phat = vec![0.0; pos.len()];
        min_pressure_into(&nb, &kind, &p, re, &mut phat);
        let mut corr = vec![Matrix2::identity(); pos.len()];
        gradient_correction_into(&nb, &kind, re, s.n0, false, &mut corr);
        let mut g = vec![Vec2::zeros(); pos.len()];
        let mut err = |form| {
            pressure_gradient_into(&nb, &kind, &p, &phat, re, s.n0, form, &mut g);
            let gc = corr[c] * g[c];
            (gc - Vec2::new(0.0, -rho_g)).norm() / rho_g
        };
        assert!(err(GradientForm::Difference) < 1e-9);
        let e6 = err(GradientForm::PaperEq6);
        assert!(e6 > 0.01, "Eq. 6 below the surface: {e6}");
    }
}
