//! Wall and dummy particles (numerics guide 1.8).
//!
//! Dummy pressure by hydrostatic extrapolation from the fluid and wall particles within the
//! number-density radius (PolyMPS `extrapolatePressParticlesWallDummy`; Adami, Hu & Adams
//! 2012 for the wall acceleration term):
//! `P_d = sum_f w_df [P_f + rho (g - a_d) . (r_d - r_f)] / sum_f w_df`.
//! The same extrapolation gives the pressure of wall particles that the PPE treats like
//! dummies (`WallSurface::Neumann`: walls on the free-surface test). The extrapolated
//! pressures enter the pressure gradient (`SolverParams::gradient_dummies`), probes and output.
//!
//! PolyMPS clips the extrapolated value at 0; Adami, Hu & Adams (2012, Eq. 27) do not. The
//! clip matters where a wall rises above the water line: there the hydrostatic continuation
//! of the fluid's pressure is negative (-rho g l0 one row above the top fluid row), and a dry
//! wall particle clipped to P = 0 is a point of the gradient's neighbourhood that breaks the
//! linear field the corrective matrix reconstructs exactly. Measured in the still-water tank
//! (docs/still-water.md, "The contact line"): the top fluid particle beside each side wall
//! is pushed off the wall at 1.3 m/s^2 from the first step and rings at 0.011-0.015 m/s,
//! the source of the short surface waves. `extrapolate_dummy_pressure` therefore takes the
//! clip as a switch (`SolverParams::ghost_clip`); unclipped, the negative values are ghost
//! values for the gradient only and [`clip_dummy_like_pressure`] clips them afterwards, so
//! probes and output never see a negative wall pressure.

use crate::grid::Neighbours;
use crate::math::{Real, Vec2};
use crate::particles::ParticleKind;
use crate::ppe::WallSurface;
use crate::weight::{Standard, WeightFn};
use rayon::prelude::*;

/// Sets the pressure of every dummy particle, and of every wall particle that
/// `wall_surface` makes dummy-like, by hydrostatic extrapolation from the other fluid and wall
/// particles. `accel` is the acceleration of each particle (zero for fixed walls); `scratch`
/// has the length of `pressure`. `clip` clips the extrapolated values at 0 (PolyMPS); without
/// it they are the linear continuation of the fluid's pressure (Adami et al. 2012).
#[allow(clippy::too_many_arguments)]
pub fn extrapolate_dummy_pressure(
    nb: &Neighbours,
    kind: &[ParticleKind],
    surface: &[bool],
    wall_surface: WallSurface,
    accel: &[Vec2],
    rho: Real,
    gravity: Vec2,
    re: Real,
    clip: bool,
    pressure: &mut [Real],
    scratch: &mut [Real],
) {
    let floor = if clip { 0.0 } else { Real::NEG_INFINITY };
    let snapshot: &[Real] = pressure;
    // Targets read only non-targets, so one pass into scratch followed by a copy is exact.
    let target = |i: usize| wall_surface.is_dummy_like(kind[i], surface[i]);
    let pairs = nb.pairs_within(re);
    scratch.par_iter_mut().enumerate().for_each(|(d, out)| {
        if !target(d) {
            *out = snapshot[d];
            return;
        }
        let (mut num, mut den) = (0.0, 0.0);
        pairs.for_each(d, |f, r_df, r| {
            if !target(f) {
                let w = Standard::w(r, re);
                // r_d - r_f = -r_df
                num += w * (snapshot[f] + rho * (gravity - accel[d]).dot(&(-r_df)));
                den += w;
            }
        });
        *out = if den > 0.0 {
            (num / den).max(floor)
        } else {
            0.0
        };
    });
    pressure.copy_from_slice(scratch);
}

/// Clips at 0 the pressure of every particle that [`extrapolate_dummy_pressure`] sets (after
/// the gradient has read the unclipped ghost values), so that stored pressures are physical.
pub fn clip_dummy_like_pressure(
    kind: &[ParticleKind],
    surface: &[bool],
    wall_surface: WallSurface,
    pressure: &mut [Real],
) {
    for ((p, &k), &s) in pressure.iter_mut().zip(kind).zip(surface) {
        if wall_surface.is_dummy_like(k, s) && *p < 0.0 {
            *p = 0.0;
        }
    }
}
