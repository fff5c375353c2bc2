//! Free-surface detection, Eq. 28: a fluid or wall particle is on the free surface when
//! `n_i < beta n0` (beta = 0.97 in 2-D; Koshizuka & Oka 1996, numerics guide 1.7).
//! Surface particles get the Dirichlet condition P = 0 in the PPE. Dummy particles are never
//! flagged: they are not PPE unknowns. Two sub-checks clear the flag of interior particles
//! whose number density dips below `beta n0` (numerics guide 1.7): the neighbour count of
//! Lee et al. (2011) and the neighbour-particle centroid deviation (NPCD) of Tsukamoto et al.
//! (2016).

use crate::grid::Neighbours;
use crate::math::{Real, Vec2};
use crate::operators::neighbour_count_into;
use crate::particles::ParticleKind;
use crate::weight::{Reference, Standard, WeightFn};
use rayon::prelude::*;

/// The free-surface test of the step: Eq. 28 with threshold `beta`, then the sub-checks that
/// clear false flags inside the fluid (neighbour count, NPCD), each optional.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfaceTest {
    /// Threshold `beta` of Eq. 28 (`SolverParams::beta`).
    pub beta: Real,
    /// Neighbour-count ratio of [`flag_by_count`] (`None` = off;
    /// `SolverParams::surface_count_ratio`).
    pub count_ratio: Option<Real>,
    /// NPCD threshold of [`flag_by_npcd`] as a fraction of `l0` (`None` = off;
    /// `SolverParams::surface_npcd`).
    pub npcd: Option<Real>,
}

impl SurfaceTest {
    /// Surface flags from the number density `n` (Eq. 4 weight, number-density radius) into
    /// `surface`; `count` is scratch for the neighbour counts (resized, reused).
    #[allow(clippy::too_many_arguments)]
    pub fn flag_into(
        &self,
        reference: &Reference,
        nb: &Neighbours,
        kind: &[ParticleKind],
        n: &[Real],
        count: &mut Vec<u32>,
        surface: &mut [bool],
    ) {
        let sums = &reference.number_density;
        flag_surface_into(kind, n, self.beta, sums.n0, surface);
        if let Some(ratio) = self.count_ratio {
            count.resize(n.len(), 0);
            neighbour_count_into(nb, sums.re, count);
            flag_by_count(kind, count, ratio, sums.count, surface);
        }
        if let Some(th) = self.npcd {
            flag_by_npcd(nb, kind, sums.re, reference.l0, th, surface);
        }
    }
}

/// Writes the surface flag of every particle.
pub fn flag_surface_into(
    kind: &[ParticleKind],
    n: &[Real],
    beta: Real,
    n0: Real,
    out: &mut [bool],
) {
    out.par_iter_mut().enumerate().for_each(|(i, s)| {
        *s = kind[i] != ParticleKind::Dummy && n[i] < beta * n0;
    });
}

/// Neighbour-count sub-check of Lee et al. (2011, PMPS; numerics guide 1.7; PolyMPS
/// `updateParticleBC` PND_NEIGH, TinyMPS `checkSurfaceParticles`): a particle is on the
/// surface only if `n_i < beta n0` **and** it has fewer than `ratio * N0` neighbours within
/// the number-density radius. Applied after [`flag_surface_into`], it clears the PND flag of
/// interior particles whose number density dips below `beta n0` through small disorder
/// (false P = 0 holes inside the fluid drive pressure spikes and wall leaks).
pub fn flag_by_count(
    kind: &[ParticleKind],
    count: &[u32],
    ratio: Real,
    n0_count: usize,
    out: &mut [bool],
) {
    let lim = ratio * n0_count as Real;
    out.par_iter_mut().enumerate().for_each(|(i, s)| {
        if kind[i] != ParticleKind::Dummy && (count[i] as Real) >= lim {
            *s = false;
        }
    });
}

/// Neighbour-particle centroid deviation sub-check (NPCD; Tsukamoto, Cheng, Motezuki,
/// Kobayakawa & Okada 2016, Int. J. Numer. Meth. Fluids 82:175, doi 10.1002/fld.4213; PolyMPS
/// `updateParticleBC` with json `NPCD: 0.2`): a particle flagged on entry stays on the surface
/// only if its neighbourhood is lopsided. With `sigma_i = |sum_j w_ij r_ij| / sum_j w_ij`
/// (Eq. 4 weight over the number-density radius `re`), a flagged particle with more than 4
/// neighbours and `sigma_i < threshold l0` is interior. A particle next to a vacancy inside
/// the fluid misses one neighbour among twelve (sigma about 0.2 l0 for a whole missing
/// neighbour at l0, less for the dilated neighbourhoods that dip just below beta n0); a
/// particle of the top row of a still tank misses its upper half (sigma = 0.49 l0 on the
/// lattice). PolyMPS compares a squared deviation in l0 units with (0.2 l0)^2 (units
/// inconsistent, numerics guide 1.7); this is the consistent form.
pub fn flag_by_npcd(
    nb: &Neighbours,
    kind: &[ParticleKind],
    re: Real,
    l0: Real,
    threshold: Real,
    out: &mut [bool],
) {
    let lim = threshold * l0;
    out.par_iter_mut().enumerate().for_each(|(i, s)| {
        if !*s || kind[i] == ParticleKind::Dummy {
            return;
        }
        let (sum, sw, count) = centroid_sums(nb, i, re);
        if count > 4 && sw > 0.0 && sum.norm() / sw < lim {
            *s = false;
        }
    });
}

/// `(sum_j w_ij r_ij, sum_j w_ij, neighbour count)` over the neighbours of `i` within `re`
/// (Eq. 4 weight), the sums of the centroid deviation.
fn centroid_sums(nb: &Neighbours, i: usize, re: Real) -> (Vec2, Real, usize) {
    let mut sum = Vec2::zeros();
    let mut sw = 0.0;
    let mut count = 0usize;
    nb.pairs_within(re).for_each(i, |_, rij, r| {
        if r > 0.0 {
            let w = Standard::w(r, re);
            sum += rij * w;
            sw += w;
            count += 1;
        }
    });
    (sum, sw, count)
}

/// Centroid deviation `sigma_i / l0` of [`flag_by_npcd`] for every particle (diagnostics
/// and tests).
pub fn centroid_deviation_into(nb: &Neighbours, re: Real, l0: Real, out: &mut [Real]) {
    out.par_iter_mut().enumerate().for_each(|(i, o)| {
        let (sum, sw, _) = centroid_sums(nb, i, re);
        *o = if sw > 0.0 { sum.norm() / sw / l0 } else { 0.0 };
    });
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn threshold_and_dummies() {
        let kind = [
            ParticleKind::Fluid,
            ParticleKind::Fluid,
            ParticleKind::Wall,
            ParticleKind::Dummy,
        ];
        let n = [0.969, 0.97, 0.5, 0.1];
        let mut s = [false; 4];
        flag_surface_into(&kind, &n, 0.97, 1.0, &mut s);
        assert_eq!(s, [true, false, true, false]);
    }

    /// A slab of fluid 15 wide, rows 0..=6, spacing `l0 * scale`.
    fn slab(l0: Real, scale: Real) -> Vec<Vec2> {
        let mut v = Vec::new();
        for iy in 0..=6 {
            for ix in -7..=7 {
                v.push(Vec2::new(ix as Real, iy as Real) * (l0 * scale));
            }
        }
        v
    }

    fn flags(pos: &[Vec2], l0: Real, npcd: Option<Real>) -> (Vec<bool>, Vec<Real>) {
        let re = 2.1 * l0;
        let n0 = crate::weight::LatticeSums::from_lattice::<Standard>(l0, re).n0;
        let mut nb = Neighbours::new(re, 0.0);
        nb.rebuild(pos);
        let kind = vec![ParticleKind::Fluid; pos.len()];
        let mut n = vec![0.0; pos.len()];
        crate::operators::number_density_into(&nb, re, &mut n);
        let mut s = vec![false; pos.len()];
        flag_surface_into(&kind, &n, 0.97, n0, &mut s);
        if let Some(th) = npcd {
            flag_by_npcd(&nb, &kind, re, l0, th, &mut s);
        }
        let mut sigma = vec![0.0; pos.len()];
        centroid_deviation_into(&nb, re, l0, &mut sigma);
        (s, sigma)
    }

    #[test]
    fn npcd_keeps_the_top_row_and_clears_a_symmetric_interior_dip() {
        let l0 = 0.01;
        let idx = |ix: i32, iy: i32| ((iy * 15) + ix + 7) as usize;
        // Lattice: interior sigma = 0 (round-off); the top row misses its upper half, sigma =
        // (1.1 + 2 (2.1/sqrt 2 - 1) + 2 x 0.05) / (3 x 1.1 + 2 (2.1/sqrt 2 - 1) + 3 x 0.05)
        // = 0.4909 l0 (Eq. 4 weights at re = 2.1 l0, offsets l0, sqrt 2 l0, 2 l0).
        let (s, sigma) = flags(&slab(l0, 1.0), l0, Some(0.2));
        assert!(sigma[idx(0, 3)] < 1e-12, "{}", sigma[idx(0, 3)]);
        let w2 = 2.1 / Real::sqrt(2.0) - 1.0;
        let top = (1.1 + 2.0 * w2 + 0.1) / (3.3 + 2.0 * w2 + 0.15);
        assert!(
            (sigma[idx(0, 6)] - top).abs() < 1e-12,
            "{}",
            sigma[idx(0, 6)]
        );
        assert!(
            s[idx(0, 6)] && !s[idx(0, 3)],
            "top row flagged, interior not"
        );
        // The same slab spread by 3%: every particle reads n < 0.97 n0, so Eq. 28 alone flags
        // the interior too; NPCD clears it (symmetric neighbourhood) and keeps the top row.
        let pos = slab(l0, 1.03);
        let (alone, _) = flags(&pos, l0, None);
        let (with, _) = flags(&pos, l0, Some(0.2));
        assert!(alone[idx(0, 3)], "the dilated interior fails Eq. 28");
        assert!(!with[idx(0, 3)] && with[idx(0, 6)]);
        // NPCD only ever clears flags.
        assert!(with.iter().zip(&alone).all(|(w, a)| !w || *a));
    }
}
