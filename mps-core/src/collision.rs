//! Collision (minimum-distance) model (numerics guide 1.9; textbook `collision()`,
//! PolyMPS `checkParticleCollisions`).
//!
//! When two particles are closer than `alpha_c l0` and approach each other, the approaching
//! part of their relative velocity is reversed with restitution `e`:
//! `du_i = -(1 + e) m_j/(m_i + m_j) [(u_i - u_j) . n] n`, `dr_i = du_i dt`. Against a solid
//! particle the full impulse is applied (infinite wall mass). The update is Jacobi-style
//! (all corrections computed from the velocities before the pass), so it does not depend on
//! particle order or thread count.
//!
//! [`CollisionModel::Dynamic`] is the dynamic particle collision (DPC) of Jandaghian, Krimi &
//! Shakibaeinia (2021, J. Comput. Phys. 434:110202; general form in arXiv 2110.10076), as
//! implemented in PolyMPS `checkDynamicParticleCollisions`: every pair closer than `l0` is
//! regularised. With `q = r/l0`, `W = (1 - q)^4 (1 + 4q)` and `chi = sqrt(W / W(1/2))`,
//! an approaching pair gets the elastic collision impulse weighted by `kappa` (1 below
//! `l0/2`, `chi` above), `du_i = -kappa 2 m_j/(m_i + m_j) [(u_i - u_j) . n] n`; any other pair
//! a repulsion `du_i = -(dt/rho) chi p_b / r n` with the dynamic background pressure
//! `p_b = chi max(min(lambda |P_i + P_j|, lambda p_max), rho g l0)`. Both are doubled against a
//! solid particle. `p_max` is the largest wall pressure of the previous step (PolyMPS computes
//! that maximum but then uses a hard-coded hydrostatic value; the paper's definition was not
//! checked). `lambda = 0.2` is PolyMPS's default.

use crate::grid::Neighbours;
use crate::math::{Real, Vec2};
use crate::particles::ParticleKind;
use crate::weight::{WeightFn, WendlandC2};
use rayon::prelude::*;

/// Which pairwise collision model, if any (house rule 3: an explicit `None`).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub enum CollisionModel {
    /// No collision model.
    None,
    /// Minimum-distance collision with `alpha` and `restitution` (textbook, PolyMPS
    /// `checkParticleCollisions`).
    #[default]
    MinimumDistance,
    /// Dynamic particle collision (Jandaghian, Krimi & Shakibaeinia 2021; module header).
    Dynamic {
        /// Non-dimensional weight `lambda` of the dynamic background pressure (PolyMPS 0.2).
        lambda: Real,
    },
}

impl CollisionModel {
    /// The CLI / case-file names.
    pub const SLUGS: [&'static str; 3] = ["none", "minimum-distance", "dynamic"];

    /// Parses a name; `dynamic` takes PolyMPS's `lambda = 0.2`.
    pub fn from_slug(s: &str) -> Option<Self> {
        match s {
            "none" => Some(Self::None),
            "minimum-distance" => Some(Self::MinimumDistance),
            "dynamic" => Some(Self::Dynamic { lambda: 0.2 }),
            _ => None,
        }
    }
}

/// Parameters of the collision model.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CollisionParams {
    /// The model.
    pub model: CollisionModel,
    /// Minimum distance as a fraction of `l0`, `alpha_c` (textbook 0.5; minimum-distance model).
    pub alpha: Real,
    /// Coefficient of restitution `e` (textbook 0.2; minimum-distance model).
    pub restitution: Real,
}

impl Default for CollisionParams {
    fn default() -> Self {
        Self {
            model: CollisionModel::MinimumDistance,
            alpha: 0.5,
            restitution: 0.2,
        }
    }
}

/// What the dynamic model reads besides the kinematics: the pressure of the previous step
/// (Pa), the density `rho` (kg/m^3) and `|g|` (m/s^2).
#[derive(Clone, Copy, Debug)]
pub struct CollisionFields<'a> {
    /// Pressure of every particle (Pa).
    pub pressure: &'a [Real],
    /// Density `rho` (kg/m^3).
    pub rho: Real,
    /// Magnitude of gravity (m/s^2).
    pub g: Real,
}

/// Applies the collision model to fluid particles; returns the number of colliding pairs.
/// `dv` is scratch of the same length as `vel`.
#[allow(clippy::too_many_arguments)]
pub fn collide(
    nb: &Neighbours,
    kind: &[ParticleKind],
    pos: &mut [Vec2],
    vel: &mut [Vec2],
    l0: Real,
    dt: Real,
    params: &CollisionParams,
    fields: CollisionFields,
    dv: &mut [Vec2],
) -> usize {
    match params.model {
        CollisionModel::None => 0,
        CollisionModel::MinimumDistance => minimum_distance(nb, kind, pos, vel, l0, dt, params, dv),
        CollisionModel::Dynamic { lambda } => {
            dynamic(nb, kind, pos, vel, l0, dt, lambda, fields, dv)
        }
    }
}

/// One Jacobi pass over the fluid particles: for every pair closer than `radius` (r > 0),
/// `pair(i, j, n_ij, r)` returns the velocity correction of `i` and whether the pair counts
/// as a collision; the sums go to `dv`, then `dv` is applied to the velocities and `dv dt` to
/// the positions. Returns the number of colliding pairs (each seen from both sides).
#[allow(clippy::too_many_arguments)]
fn pair_pass(
    nb: &Neighbours,
    kind: &[ParticleKind],
    pos: &mut [Vec2],
    vel: &mut [Vec2],
    radius: Real,
    dt: Real,
    dv: &mut [Vec2],
    pair: impl Fn(&[Vec2], usize, usize, Vec2, Real) -> (Vec2, bool) + Sync,
) -> usize {
    let v: &[Vec2] = vel;
    let pairs = nb.pairs_within(radius);
    let counts: usize = dv
        .par_iter_mut()
        .enumerate()
        .map(|(i, d)| {
            let mut s = Vec2::zeros();
            let mut c = 0;
            if kind[i] == ParticleKind::Fluid {
                pairs.for_each(i, |j, rij, r| {
                    if r > 0.0 {
                        let (du, collided) = pair(v, i, j, rij / r, r);
                        s += du;
                        c += usize::from(collided);
                    }
                });
            }
            *d = s;
            c
        })
        .sum();
    vel.par_iter_mut()
        .zip(pos.par_iter_mut())
        .zip(dv.par_iter())
        .for_each(|((u, r), d)| {
            *u += d;
            *r += d * dt;
        });
    counts
}

#[allow(clippy::too_many_arguments)]
fn dynamic(
    nb: &Neighbours,
    kind: &[ParticleKind],
    pos: &mut [Vec2],
    vel: &mut [Vec2],
    l0: Real,
    dt: Real,
    lambda: Real,
    f: CollisionFields,
    dv: &mut [Vec2],
) -> usize {
    // p_max: the largest wall pressure of the previous step (a max is order-independent).
    let p_max = kind
        .iter()
        .zip(f.pressure)
        .filter(|(k, _)| **k == ParticleKind::Wall)
        .map(|(_, p)| *p)
        .fold(0.0, Real::max);
    let p_min = f.rho * f.g * l0;
    // The weight shape W(q) = (1 - q)^4 (1 + 4q) over l0 is Wendland's C2.
    let w_half = WendlandC2::w(0.5 * l0, l0);
    pair_pass(nb, kind, pos, vel, l0, dt, dv, |v, i, j, nrm, r| {
        let chi = (WendlandC2::w(r, l0) / w_half).sqrt();
        // 2 m_j/(m_i + m_j) = 1 between fluid particles, 2 against a solid.
        let solid = if kind[j] == ParticleKind::Fluid {
            1.0
        } else {
            2.0
        };
        let approach = (v[i] - v[j]).dot(&nrm);
        if approach > 0.0 {
            let kappa = if r < 0.5 * l0 { 1.0 } else { chi };
            (-nrm * (kappa * solid * approach), true)
        } else {
            let p_t = (lambda * (f.pressure[i] + f.pressure[j]).abs())
                .min(lambda * p_max)
                .max(p_min);
            let p_b = p_t * chi;
            (-nrm * (solid * dt / f.rho * chi * p_b / r), false)
        }
    })
}

#[allow(clippy::too_many_arguments)]
fn minimum_distance(
    nb: &Neighbours,
    kind: &[ParticleKind],
    pos: &mut [Vec2],
    vel: &mut [Vec2],
    l0: Real,
    dt: Real,
    params: &CollisionParams,
    dv: &mut [Vec2],
) -> usize {
    pair_pass(
        nb,
        kind,
        pos,
        vel,
        params.alpha * l0,
        dt,
        dv,
        |v, i, j, nrm, _| {
            let approach = (v[i] - v[j]).dot(&nrm);
            if approach > 0.0 {
                let mass_ratio = if kind[j] == ParticleKind::Fluid {
                    0.5
                } else {
                    1.0
                };
                (
                    -nrm * ((1.0 + params.restitution) * mass_ratio * approach),
                    true,
                )
            } else {
                (Vec2::zeros(), false)
            }
        },
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    const L0: Real = 0.01;

    /// Runs one collision pass over `pos`/`vel` (all fluid unless `kinds` says otherwise)
    /// with pressure `p`, and returns the new velocities and the colliding-pair count.
    fn pass(
        model: CollisionModel,
        pos: &[Vec2],
        vel: &[Vec2],
        kinds: &[ParticleKind],
        p: &[Real],
    ) -> (Vec<Vec2>, usize) {
        let mut nb = Neighbours::new(2.1 * L0, 0.0);
        nb.rebuild(pos);
        let (mut x, mut u) = (pos.to_vec(), vel.to_vec());
        let mut dv = vec![Vec2::zeros(); pos.len()];
        let params = CollisionParams {
            model,
            alpha: 0.9,
            restitution: 0.2,
        };
        let f = CollisionFields {
            pressure: p,
            rho: 1000.0,
            g: 9.81,
        };
        let c = collide(&nb, kinds, &mut x, &mut u, L0, 1e-3, &params, f, &mut dv);
        (u, c)
    }

    const DPC: CollisionModel = CollisionModel::Dynamic { lambda: 0.2 };

    #[test]
    fn dynamic_leaves_a_lattice_at_rest_alone() {
        // Lattice pairs sit at exactly l0, where W = 0: no collision and no repulsion, so
        // a still tank starts at rest whatever its pressure.
        let pos: Vec<Vec2> = (0..25)
            .map(|k| Vec2::new((k % 5) as Real, (k / 5) as Real) * L0)
            .collect();
        let n = pos.len();
        let p: Vec<Real> = (0..n).map(|k| 100.0 * k as Real).collect();
        let (u, c) = pass(
            DPC,
            &pos,
            &vec![Vec2::zeros(); n],
            &vec![ParticleKind::Fluid; n],
            &p,
        );
        assert_eq!(c, 0);
        assert!(
            u.iter().all(|v| v.norm() < 1e-12),
            "{:?}",
            u.iter().map(|v| v.norm()).fold(0.0, Real::max)
        );
    }

    #[test]
    fn dynamic_collision_reverses_a_close_approach_and_conserves_momentum() {
        // Two fluid particles 0.4 l0 apart approaching at 0.1 m/s each: kappa = 1, so the
        // normal relative velocity is reversed (elastic), and the impulses are opposite.
        let pos = [Vec2::new(0.0, 0.0), Vec2::new(0.4 * L0, 0.0)];
        let vel = [Vec2::new(0.1, 0.02), Vec2::new(-0.1, 0.0)];
        let k = [ParticleKind::Fluid; 2];
        let (u, c) = pass(DPC, &pos, &vel, &k, &[0.0, 0.0]);
        assert_eq!(c, 2, "one approaching pair, seen from both sides");
        assert!(
            (u[0].x - (-0.1)).abs() < 1e-12 && (u[1].x - 0.1).abs() < 1e-12,
            "{u:?}"
        );
        assert!(
            (u[0].y - 0.02).abs() < 1e-15,
            "tangential velocity untouched"
        );
        let m = u[0] + u[1] - (vel[0] + vel[1]);
        assert!(m.norm() < 1e-15, "momentum {m:?}");
    }

    #[test]
    fn dynamic_repulsion_has_the_stated_magnitude() {
        // A pair at rest 0.8 l0 apart with P = 0: p_b = chi rho g l0, and each particle is
        // pushed away by dt/rho chi p_b / r (the formula of the module header).
        let r = 0.8 * L0;
        let pos = [Vec2::new(0.0, 0.0), Vec2::new(r, 0.0)];
        let k = [ParticleKind::Fluid; 2];
        let (u, c) = pass(DPC, &pos, &[Vec2::zeros(); 2], &k, &[0.0, 0.0]);
        assert_eq!(c, 0, "a repulsion is not a collision");
        // chi = sqrt(W(0.8)/W(0.5)), W(q) = (1 - q)^4 (1 + 4q).
        let chi = ((0.2f64.powi(4) * 4.2) / (0.5f64.powi(4) * 3.0)).sqrt();
        let expect = 1e-3 / 1000.0 * chi * (chi * 1000.0 * 9.81 * L0) / r;
        assert!(
            (u[0].x + expect).abs() < 1e-15 && (u[1].x - expect).abs() < 1e-15,
            "{u:?} vs {expect}"
        );
        // Against a solid particle the push is doubled and the solid does not move.
        let ks = [ParticleKind::Fluid, ParticleKind::Wall];
        let (us, _) = pass(DPC, &pos, &[Vec2::zeros(); 2], &ks, &[0.0, 0.0]);
        assert!(
            (us[0].x + 2.0 * expect).abs() < 1e-15 && us[1].x == 0.0,
            "{us:?}"
        );
    }

    #[test]
    fn none_does_nothing() {
        let pos = [Vec2::new(0.0, 0.0), Vec2::new(0.3 * L0, 0.0)];
        let vel = [Vec2::new(0.1, 0.0), Vec2::new(-0.1, 0.0)];
        let k = [ParticleKind::Fluid; 2];
        let (u, c) = pass(CollisionModel::None, &pos, &vel, &k, &[0.0; 2]);
        assert_eq!((c, u[0], u[1]), (0, vel[0], vel[1]));
    }
}
