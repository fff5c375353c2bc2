//! Free-surface detection, Eq. 28: a fluid or wall particle is on the free surface when
//! `n_i < beta n0` (beta = 0.97 in 2-D; Koshizuka & Oka 1996, numerics guide 1.7).
//! Surface particles get the Dirichlet condition P = 0 in the PPE. Dummy particles are never
//! flagged: they are not PPE unknowns.

use crate::math::Real;
use crate::particles::ParticleKind;
use rayon::prelude::*;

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
}
