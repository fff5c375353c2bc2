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

/// Adds the neighbour-count criterion: a particle is also on the surface when it has fewer
/// than `ratio * N0` neighbours within the number-density radius. A compressed top row can
/// reach `n >= beta n0` while it still misses a third of its neighbours; without this test
/// such particles flicker between Dirichlet and unknown, which drives surface noise.
pub fn flag_by_count(
    kind: &[ParticleKind],
    count: &[u32],
    ratio: Real,
    n0_count: usize,
    out: &mut [bool],
) {
    let lim = ratio * n0_count as Real;
    out.par_iter_mut().enumerate().for_each(|(i, s)| {
        if kind[i] != ParticleKind::Dummy && (count[i] as Real) < lim {
            *s = true;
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
