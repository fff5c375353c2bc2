//! Structure-of-arrays particle storage.
//!
//! MPS (Koshizuka & Oka 1996) represents fluid and walls by particles on an initial square
//! lattice of spacing `l0`. Three kinds exist (numerics guide 1.8):
//! * fluid particles, which move;
//! * wall particles, which form the first solid layer and take part in the pressure Poisson
//!   equation (PPE) so that the fluid cannot penetrate;
//! * dummy particles, rows behind the wall that only complete the number density of wall
//!   particles and of fluid near the wall; they are never unknowns of the PPE.

use crate::math::{Real, Vec2};

/// What a particle represents.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ParticleKind {
    /// A moving fluid particle.
    Fluid,
    /// A solid particle of the first wall layer; an unknown of the PPE.
    Wall,
    /// A solid particle behind the wall layer; completes number densities only.
    Dummy,
}

impl ParticleKind {
    /// True for wall and dummy particles.
    #[inline]
    pub fn is_solid(self) -> bool {
        !matches!(self, ParticleKind::Fluid)
    }
}

/// All particles of a simulation, one `Vec` per field (structure of arrays).
///
/// Method-private state (k and epsilon of the k-epsilon closure, PPE buffers) is not stored
/// here but in the method that owns it.
#[derive(Clone, Debug, Default)]
pub struct ParticleSet {
    /// Position `r_i` (m).
    pub pos: Vec<Vec2>,
    /// Velocity `u_i` (m/s). For solid particles: the wall velocity.
    pub vel: Vec<Vec2>,
    /// Pressure `P_i` (Pa).
    pub pressure: Vec<Real>,
    /// Particle number density `n_i` (Eq. 5), dimensionless, at the last evaluation.
    pub n: Vec<Real>,
    /// Particle kind.
    pub kind: Vec<ParticleKind>,
    /// Free-surface flag (Eq. 28) at the last PPE.
    pub surface: Vec<bool>,
    /// Eddy viscosity `nu_t,i` (m^2/s) used in the last step (0 without a closure).
    pub nu_t: Vec<Real>,
    /// Rigid body a solid particle belongs to: 0 = fixed walls, `b + 1` = moving body `b`.
    pub body: Vec<u16>,
    /// For solid particles: unit normal `n_j` of the physical wall surface nearest to the
    /// particle, pointing from the particle towards the fluid (dimensionless). Zero for fluid
    /// particles and for solids whose wall is unknown (the viscous wall treatment then treats
    /// them as plain solids). Set by the geometry builder; rigid bodies translate, so it is
    /// constant in time.
    pub wall_normal: Vec<Vec2>,
    /// For solid particles: distance `d_j` (m) of the particle centre behind the physical wall
    /// surface along `wall_normal` (`l0/2` for the wall layer of a flat wall under the
    /// half-spacing convention); 0 for fluid particles and unknown walls.
    pub wall_dist: Vec<Real>,
}

impl ParticleSet {
    /// An empty set.
    pub fn new() -> Self {
        Self::default()
    }

    /// Number of particles.
    #[inline]
    pub fn len(&self) -> usize {
        self.pos.len()
    }

    /// True when there are no particles.
    #[inline]
    pub fn is_empty(&self) -> bool {
        self.pos.is_empty()
    }

    /// Appends one particle at rest with zero pressure.
    pub fn push(&mut self, pos: Vec2, vel: Vec2, kind: ParticleKind) {
        self.pos.push(pos);
        self.vel.push(vel);
        self.pressure.push(0.0);
        self.n.push(0.0);
        self.kind.push(kind);
        self.surface.push(false);
        self.nu_t.push(0.0);
        self.body.push(0);
        self.wall_normal.push(Vec2::zeros());
        self.wall_dist.push(0.0);
    }

    /// Sets the wall surface of solid particle `i` from the nearest point `q` (m) of the
    /// physical wall surface: `wall_dist = |q - r_i|`, `wall_normal = (q - r_i) / |q - r_i|`.
    /// A point closer than `1e-9` m leaves the wall unknown (a particle on the surface has no
    /// defined side).
    pub fn set_wall_point(&mut self, i: usize, q: Vec2) {
        let e = q - self.pos[i];
        let d = e.norm();
        if d > 1e-9 && self.kind[i].is_solid() {
            self.wall_normal[i] = e / d;
            self.wall_dist[i] = d;
        }
    }

    /// Calls [`ParticleSet::set_wall_point`] for every solid particle `i >= from` with the
    /// nearest wall point `nearest(r_i)` (`None`: leave unknown).
    pub fn set_wall_points(&mut self, from: usize, nearest: impl Fn(Vec2) -> Option<Vec2>) {
        for i in from..self.len() {
            if self.kind[i].is_solid() {
                if let Some(q) = nearest(self.pos[i]) {
                    self.set_wall_point(i, q);
                }
            }
        }
    }

    /// Number of particles of one kind.
    pub fn count(&self, kind: ParticleKind) -> usize {
        self.kind.iter().filter(|&&k| k == kind).count()
    }

    /// Panics with a message when the field lengths disagree (a programmer error).
    pub fn check_lengths(&self) {
        let n = self.pos.len();
        assert!(
            self.vel.len() == n
                && self.pressure.len() == n
                && self.n.len() == n
                && self.kind.len() == n
                && self.surface.len() == n
                && self.nu_t.len() == n
                && self.body.len() == n
                && self.wall_normal.len() == n
                && self.wall_dist.len() == n,
            "ParticleSet fields have inconsistent lengths"
        );
    }

    /// Keeps only the particles `keep` (indices, ascending), in that order: new particle `k`
    /// is old particle `keep[k]`. Every field follows.
    pub fn select(&mut self, keep: &[u32]) {
        fn apply<T: Copy>(v: &mut Vec<T>, keep: &[u32]) {
            *v = keep.iter().map(|&k| v[k as usize]).collect();
        }
        debug_assert!(keep.windows(2).all(|w| w[0] < w[1]), "ascending indices");
        assert!(
            keep.last().is_none_or(|&k| (k as usize) < self.len()),
            "selection index out of range"
        );
        apply(&mut self.pos, keep);
        apply(&mut self.vel, keep);
        apply(&mut self.pressure, keep);
        apply(&mut self.n, keep);
        apply(&mut self.kind, keep);
        apply(&mut self.surface, keep);
        apply(&mut self.nu_t, keep);
        apply(&mut self.body, keep);
        apply(&mut self.wall_normal, keep);
        apply(&mut self.wall_dist, keep);
        self.check_lengths();
    }

    /// Reorders every field so that new particle `k` is old particle `perm[k]`.
    pub fn permute(&mut self, perm: &[u32]) {
        fn apply<T: Copy>(v: &mut Vec<T>, perm: &[u32]) {
            let old = v.clone();
            for (k, &p) in perm.iter().enumerate() {
                v[k] = old[p as usize];
            }
        }
        assert_eq!(perm.len(), self.len(), "permutation length");
        apply(&mut self.pos, perm);
        apply(&mut self.vel, perm);
        apply(&mut self.pressure, perm);
        apply(&mut self.n, perm);
        apply(&mut self.kind, perm);
        apply(&mut self.surface, perm);
        apply(&mut self.nu_t, perm);
        apply(&mut self.body, perm);
        apply(&mut self.wall_normal, perm);
        apply(&mut self.wall_dist, perm);
    }
}
