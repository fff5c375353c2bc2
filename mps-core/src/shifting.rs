//! Particle shifting (Lind, Xu, Stansby & Rogers 2012, J. Comput. Phys. 231:1499; Fickian
//! form after Xu, Stansby & Laurence 2009), with the free-surface treatment of Lind et al.
//! (shifting of particles at and next to the free surface is restricted to the surface
//! tangent). Not part of the paper's MPS; numerics guide section 5 lists it among the cures of
//! spurious pressure oscillation and particle disorder.
//!
//! `dr_i = -A l0^2 grad C_i`, `grad C_i = (d/n0) sum_j r_ij w(r_ij) / r_ij^2` over fluid,
//! wall and dummy neighbours within the gradient radius (the MPS gradient of a uniform
//! concentration, which vanishes on the lattice and points toward crowded neighbours), capped
//! at `max_fraction l0` per step. Near the surface (the particle or a neighbour is flagged) the
//! component along the surface normal `n = grad C / |grad C|` taken over the wider Laplacian
//! radius is removed, so the surface is not pulled into the fluid. Velocities are not
//! re-interpolated: the shift per step is a small fraction of `l0` and the velocity field is
//! smooth on that scale (Lind et al. do the same for small shifts; documented choice).

use crate::grid::Neighbours;
use crate::math::{Real, Vec2, D};
use crate::particles::ParticleKind;
use crate::weight::{Standard, WeightFn};
use rayon::prelude::*;

/// Which shifting scheme, if any (house rule 3: an explicit `None`).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub enum ShiftingSpec {
    /// No shifting (the paper's MPS).
    #[default]
    None,
    /// Fickian shifting, Lind et al. (2012).
    Fickian {
        /// Dimensionless diffusion coefficient `A` of `dr = -A l0^2 grad C` per step.
        coefficient: Real,
        /// Cap of the shift per step as a fraction of `l0`.
        max_fraction: Real,
    },
}

impl ShiftingSpec {
    /// Cap of the shift per step used by every configuration, as a fraction of `l0`.
    pub const MAX_FRACTION: Real = 0.1;

    /// Fickian shifting with coefficient `a` and the standard cap; `a = 0` is `None`.
    pub fn fickian(a: Real) -> Self {
        if a == 0.0 {
            ShiftingSpec::None
        } else {
            ShiftingSpec::Fickian {
                coefficient: a,
                max_fraction: Self::MAX_FRACTION,
            }
        }
    }

    /// This spec, whose coefficient is given at resolution factor 1, at resolution factor
    /// `r` (spacing `l0 / r`): the coefficient becomes `A / r`.
    ///
    /// Why: `A` is a fraction of the particle-scale disorder removed per step, and the step
    /// is proportional to `l0` (every case's `dt` is set by a Courant or gravity-wave limit
    /// or scaled with the spacing), so a fixed `A` shifts `r` times faster per second at
    /// resolution `r`, and the shifting velocity `A l0^2 |grad C| / dt` does not vanish as
    /// `l0 -> 0`. With `A / r` the damping rate per second stays that of resolution 1 and
    /// the shifting velocity falls like `l0`, so the regularisation vanishes under
    /// refinement. Measured on the still tank (docs/still-water.md): with a fixed
    /// `A = 0.005`, a growing disorder starts at 1.0 s at resolution 2 and at 0.4-0.5 s at
    /// resolution 4 (`max_speed_end` 0.0012 and 0.0140 m/s); with `A / r`, 0.00029 and
    /// 0.00021 m/s. The cap `max_fraction` (a fraction of the current `l0`) is unchanged.
    /// `r = 1` returns `self` unchanged (same bits).
    pub fn at_resolution(self, r: Real) -> Self {
        match self {
            ShiftingSpec::Fickian {
                coefficient,
                max_fraction,
            } if r != 1.0 => ShiftingSpec::Fickian {
                coefficient: coefficient / r,
                max_fraction,
            },
            other => other,
        }
    }
}

/// Computes the shift of every fluid particle into `out` (zero for solids and without
/// shifting). `re_g` is the gradient radius, `re_n` the radius of the normal estimate.
#[allow(clippy::too_many_arguments)]
pub fn shift_into(
    spec: ShiftingSpec,
    nb: &Neighbours,
    kind: &[ParticleKind],
    surface: &[bool],
    l0: Real,
    re_g: Real,
    n0_g: Real,
    re_normal: Real,
    out: &mut [Vec2],
) {
    let (a, cap) = match spec {
        ShiftingSpec::None => {
            out.iter_mut().for_each(|v| *v = Vec2::zeros());
            return;
        }
        ShiftingSpec::Fickian {
            coefficient,
            max_fraction,
        } => (coefficient, max_fraction * l0),
    };
    let c = D / n0_g;
    // The gradient and the surface test read the pairs within `re_g`; the normal, over the
    // wider radius, only particles at or next to the surface need, so only they visit those
    // pairs. Each radius list holds its pairs in the order of the full list, so both sums
    // have the bits of a single sweep over the larger radius.
    let near_pairs = nb.pairs_within(re_g);
    let wide_pairs = nb.pairs_within(re_normal);
    out.par_iter_mut().enumerate().for_each(|(i, dr)| {
        *dr = Vec2::zeros();
        if kind[i] != ParticleKind::Fluid {
            return;
        }
        let mut grad = Vec2::zeros();
        let mut near = surface[i];
        near_pairs.for_each(i, |j, rij, r| {
            if r <= 0.0 {
                return;
            }
            grad += rij / (r * r) * Standard::w(r, re_g);
            near |= kind[j] != ParticleKind::Dummy && surface[j];
        });
        let mut wide = Vec2::zeros();
        if near {
            wide_pairs.for_each(i, |_, rij, r| {
                if r > 0.0 {
                    wide += rij / (r * r) * Standard::w(r, re_normal);
                }
            });
        }
        let mut s = -a * l0 * l0 * c * grad;
        if near {
            let nn = wide.norm();
            if nn > 0.0 {
                let n = wide / nn;
                s -= n * n.dot(&s);
            }
        }
        let len = s.norm();
        *dr = if len > cap { s * (cap / len) } else { s };
    });
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::weight::LatticeSums;

    const SPEC: ShiftingSpec = ShiftingSpec::Fickian {
        coefficient: 0.02,
        max_fraction: 0.1,
    };

    fn shifts(pos: &[Vec2], surface: &[bool]) -> Vec<Vec2> {
        shifts_with(SPEC, 0.01, pos, surface)
    }

    fn shifts_with(spec: ShiftingSpec, l0: Real, pos: &[Vec2], surface: &[bool]) -> Vec<Vec2> {
        let s = LatticeSums::from_lattice::<Standard>(l0, 2.1 * l0);
        let mut nb = Neighbours::new(3.1 * l0, 0.0);
        nb.rebuild(pos);
        let kind = vec![ParticleKind::Fluid; pos.len()];
        let mut out = vec![Vec2::new(1.0, 1.0); pos.len()];
        shift_into(
            spec,
            &nb,
            &kind,
            surface,
            l0,
            2.1 * l0,
            s.n0,
            3.1 * l0,
            &mut out,
        );
        out
    }

    fn lattice(rows: std::ops::RangeInclusive<i32>) -> Vec<Vec2> {
        let mut v = Vec::new();
        for iy in rows {
            for ix in -6..=6 {
                v.push(Vec2::new(ix as Real * 0.01, iy as Real * 0.01));
            }
        }
        v
    }

    /// On the regular lattice grad C vanishes by symmetry: no shift (1e-15 m is round-off
    /// on positions of 0.06 m).
    #[test]
    fn lattice_interior_is_not_shifted() {
        let pos = lattice(-6..=6);
        let c = pos.len() / 2;
        assert!(shifts(&pos, &vec![false; pos.len()])[c].norm() < 1e-15);
    }

    /// A particle pushed toward its right neighbour is shifted back to the left (away from
    /// the crowded side), by less than the cap.
    #[test]
    fn crowded_side_pushes_away() {
        let mut pos = lattice(-6..=6);
        let c = pos.len() / 2;
        pos[c].x += 0.003;
        let dr = shifts(&pos, &vec![false; pos.len()])[c];
        assert!(dr.x < 0.0 && dr.x.abs() > 1e-6, "{dr:?}");
        assert!(dr.norm() <= 0.1 * 0.01 + 1e-15);
        assert!(dr.y.abs() < 1e-12 * 0.01 + dr.x.abs() * 1e-9);
    }

    /// Below a flat free surface the concentration gradient points into the fluid; without
    /// the surface treatment the row under the surface would be pulled up out of the water.
    /// With it, the shift normal to the surface is removed (1e-15 m round-off).
    #[test]
    fn surface_rows_are_shifted_tangentially_only() {
        let pos = lattice(-6..=0);
        let surface: Vec<bool> = pos.iter().map(|r| r.y > -1e-12).collect();
        let c = pos
            .iter()
            .position(|r| r.x.abs() < 1e-12 && (r.y + 0.01).abs() < 1e-12)
            .unwrap();
        let dr = shifts(&pos, &surface)[c];
        assert!(dr.norm() < 1e-15, "{dr:?}");
        // The same particle, surface flags cleared, is shifted upward (the failure mode).
        let dr_free = shifts(&pos, &vec![false; pos.len()])[c];
        assert!(dr_free.y > 1e-6, "{dr_free:?}");
    }

    /// The resolution scaling: the same disordered arrangement at half the spacing, with the
    /// coefficient given at resolution 1 and scaled to resolution 2, is shifted by half as
    /// many spacings per step. With the step halved too (dt proportional to l0) that is the
    /// same fraction of the disorder removed per second, and a shift velocity in m/s that
    /// halves with l0 (relative 1e-12: the two runs differ only by the scaling, so the
    /// ratio is exact up to round-off).
    #[test]
    fn at_resolution_keeps_the_rate_per_second() {
        let mut pos1 = lattice(-6..=6);
        let c = pos1.len() / 2;
        pos1[c].x += 0.003;
        pos1[c + 1].y -= 0.002;
        let pos2: Vec<Vec2> = pos1.iter().map(|r| *r * 0.5).collect();
        let none = vec![false; pos1.len()];
        let d1 = shifts_with(SPEC, 0.01, &pos1, &none)[c];
        let d2 = shifts_with(SPEC.at_resolution(2.0), 0.005, &pos2, &none)[c];
        assert!(d1.norm() > 1e-6, "{d1:?}");
        // In spacings per step: resolution 2 moves half as far as resolution 1.
        let ratio = (d2 / 0.005).norm() / (d1 / 0.01).norm();
        assert!((ratio - 0.5).abs() < 1e-12, "ratio {ratio}");
        // Resolution 1 is untouched, and `None` stays `None`.
        assert_eq!(SPEC.at_resolution(1.0), SPEC);
        assert_eq!(ShiftingSpec::None.at_resolution(4.0), ShiftingSpec::None);
    }
}
