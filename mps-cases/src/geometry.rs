//! Geometry builders: lattice-filled fluid regions and particle walls.
//!
//! Convention (numerics guide 5, "half-spacing conventions"): particle centres sit at
//! `(i + 1/2) l0`, so a fluid block of `nx x ny` particles fills `[0, nx l0] x [0, ny l0]`
//! exactly, wall-row centres lie `l0/2` outside the physical wall and `rows * l0 = h`.
//! Solid boundaries have one wall layer (PPE unknowns) and enough dummy layers that every
//! wall particle, and every fluid particle next to a wall, has a complete neighbourhood up
//! to the largest effective radius: `layers = ceil(re_max / l0)` (1 wall + 3 dummy for
//! re_lap = 3.1 l0).

use mps_core::math::{Real, Vec2};
use mps_core::{ParticleKind, ParticleSet};

/// Number of solid layers (wall + dummy) for the largest radius `re_max_over_l0`.
pub fn solid_layers(re_max_over_l0: Real) -> i64 {
    (re_max_over_l0 - 1e-9).ceil().max(2.0) as i64
}

/// Lattice site `(i, j)` -> position `((i + 1/2) l0, (j + 1/2) l0)` (m).
#[inline]
pub fn site(i: i64, j: i64, l0: Real) -> Vec2 {
    Vec2::new((i as Real + 0.5) * l0, (j as Real + 0.5) * l0)
}

/// A rectangular tank open at the top: interior `[0, nx l0] x [0, ..)`, bed below `y = 0`,
/// side walls at `x = 0` and `x = nx l0`, walls up to `ny_wall` lattice rows.
#[derive(Clone, Copy, Debug)]
pub struct Tank {
    /// Interior width in lattice columns.
    pub nx: i64,
    /// Wall height in lattice rows above the bed.
    pub ny_wall: i64,
    /// Solid layers (wall + dummy).
    pub layers: i64,
    /// Whether the left side wall exists.
    pub left_wall: bool,
    /// Whether the right side wall exists.
    pub right_wall: bool,
}

impl Tank {
    /// Appends the tank's wall and dummy particles to `p`.
    pub fn build(&self, l0: Real, p: &mut ParticleSet) {
        let l = self.layers;
        let i_lo = if self.left_wall { -l } else { 0 };
        let i_hi = if self.right_wall {
            self.nx + l
        } else {
            self.nx
        };
        for j in -l..self.ny_wall {
            for i in i_lo..i_hi {
                // Distance, in layers, outside the interior.
                let below = if j < 0 { -j } else { 0 };
                let left = if i < 0 { -i } else { 0 };
                let right = if i >= self.nx { i - self.nx + 1 } else { 0 };
                let layer = below.max(left).max(right);
                if layer == 0 {
                    continue;
                }
                let kind = if layer == 1 {
                    ParticleKind::Wall
                } else {
                    ParticleKind::Dummy
                };
                p.push(site(i, j, l0), Vec2::zeros(), kind);
            }
        }
    }
}

/// Appends fluid particles on lattice sites `i0 <= i < i1`, `j0 <= j < j1` for which
/// `keep(position)` is true.
pub fn fill_fluid(
    p: &mut ParticleSet,
    l0: Real,
    (i0, i1): (i64, i64),
    (j0, j1): (i64, i64),
    mut keep: impl FnMut(Vec2) -> bool,
) -> usize {
    let mut count = 0;
    for j in j0..j1 {
        for i in i0..i1 {
            let r = site(i, j, l0);
            if keep(r) {
                p.push(r, Vec2::zeros(), ParticleKind::Fluid);
                count += 1;
            }
        }
    }
    count
}

/// Sets the hydrostatic pressure `rho g (y_s - y)` on fluid and wall particles below the
/// Dirichlet level `y_s` (the top fluid particle centres), 0 above.
pub fn hydrostatic_pressure(p: &mut ParticleSet, rho: Real, g: Real, y_s: impl Fn(Real) -> Real) {
    for i in 0..p.len() {
        let r = p.pos[i];
        p.pressure[i] = (rho * g * (y_s(r.x) - r.y)).max(0.0);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use mps_core::grid::Neighbours;
    use mps_core::operators::number_density_into;
    use mps_core::weight::{LatticeSums, Standard};

    #[test]
    fn wall_particles_and_near_wall_fluid_have_full_number_density() {
        let l0 = 0.01;
        let mut p = ParticleSet::new();
        let tank = Tank {
            nx: 10,
            ny_wall: 14,
            layers: solid_layers(3.1),
            left_wall: true,
            right_wall: true,
        };
        tank.build(l0, &mut p);
        fill_fluid(&mut p, l0, (0, 10), (0, 10), |_| true);
        let mut nb = Neighbours::new(3.1 * l0, 0.0);
        nb.rebuild(&p.pos);
        let mut n = vec![0.0; p.len()];
        number_density_into(&nb, 2.1 * l0, &mut n);
        let n0 = LatticeSums::from_lattice::<Standard>(l0, 2.1 * l0).n0;
        for i in 0..p.len() {
            let r = p.pos[i];
            // Every wall particle below the water surface and every fluid particle away from
            // the free surface must see exactly the lattice n0 (to rounding).
            let submerged = r.y < 10.0 * l0 - 2.5 * l0;
            if submerged && p.kind[i] != ParticleKind::Dummy {
                assert!(
                    (n[i] - n0).abs() < 1e-9 * n0,
                    "{:?} at {r:?}: {} vs {n0}",
                    p.kind[i],
                    n[i]
                );
            }
        }
    }
}
