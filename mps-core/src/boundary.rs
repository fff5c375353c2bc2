//! Wall and dummy particles (numerics guide 1.8).
//!
//! Dummy pressure by hydrostatic extrapolation from the fluid and wall particles within the
//! number-density radius (PolyMPS `extrapolatePressParticlesWallDummy`; Adami, Hu & Adams
//! 2012 for the wall acceleration term):
//! `P_d = sum_f w_df [P_f + rho (g - a_d) . (r_d - r_f)] / sum_f w_df`, clipped at 0.
//! The dummy pressure is output and probe data; the dynamics use it only through the PPE's
//! hydrostatic dummy coupling (see `ppe`).

use crate::grid::Neighbours;
use crate::math::{Real, Vec2};
use crate::particles::ParticleKind;
use crate::weight::{Standard, WeightFn};
use rayon::prelude::*;

/// Sets the pressure of every dummy particle by hydrostatic extrapolation. `accel` is the
/// acceleration of each particle (zero for fixed walls); `scratch` has the length of `pressure`.
#[allow(clippy::too_many_arguments)]
pub fn extrapolate_dummy_pressure(
    nb: &Neighbours,
    kind: &[ParticleKind],
    accel: &[Vec2],
    rho: Real,
    gravity: Vec2,
    re: Real,
    pressure: &mut [Real],
    scratch: &mut [Real],
) {
    let snapshot: &[Real] = pressure;
    // Dummies read only non-dummies, so one pass into scratch followed by a copy is exact.
    scratch.par_iter_mut().enumerate().for_each(|(d, out)| {
        if kind[d] != ParticleKind::Dummy {
            *out = snapshot[d];
            return;
        }
        let (mut num, mut den) = (0.0, 0.0);
        for k in nb.range(d) {
            let f = nb.j[k] as usize;
            let r = nb.dist[k];
            if r < re && kind[f] != ParticleKind::Dummy {
                let w = Standard::w(r, re);
                // r_d - r_f = -r_df
                num += w * (snapshot[f] + rho * (gravity - accel[d]).dot(&(-nb.r_ij[k])));
                den += w;
            }
        }
        *out = if den > 0.0 { (num / den).max(0.0) } else { 0.0 };
    });
    pressure.copy_from_slice(scratch);
}
