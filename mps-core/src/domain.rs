//! Fluid particles that leave the computational domain: the end-of-step check (the `checks`
//! stage of [`crate::step`]) and, under [`DomainExit::Remove`], their removal.
//!
//! A particle leaves the domain when a splash throws it over a wall (a droplet) or when it
//! leaks through one. MPS-Basic removes such particles and goes on; so does this solver by
//! default ([`DomainExit::Remove`]), while [`DomainExit::Stop`] ends the run with
//! [`MpsError::ParticleEscaped`]. A removed particle is counted, never hidden: [`Escapes`]
//! keeps every removed particle and the time of the first removal, a checkpoint stores them,
//! and the run metrics report them.
//!
//! Removal keeps the order of the remaining particles, and every per-particle state follows:
//! the particle arrays ([`ParticleSet::select`]), the closure's state arrays (the closure is
//! rebuilt from them exactly as on a checkpoint load), the particle indices of the moving
//! bodies; the step's scratch and the PPE solver's buffers start afresh (as after a
//! checkpoint load without a reusable AMG hierarchy), and the neighbour list is rebuilt at
//! once. The removal is sequential, so the result does not depend on the thread count.
//!
//! Indices: a removal shifts every later particle down. [`Escapes`] records the removed
//! particles by their index in the initial particle set, so an index that has to survive
//! removals (a probe's chosen wall particle) is kept as an initial index and translated
//! with [`Escapes::current_index`] and [`Escapes::initial_index`].

use crate::error::MpsError;
use crate::math::Real;
use crate::particles::ParticleKind;
use crate::ppe::PressureSolver;
use crate::step::{DomainExit, Simulation};

/// The fluid particles removed so far for leaving the domain.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Escapes {
    /// Indices in the initial particle set, ascending.
    removed: Vec<u32>,
    /// Time (s) and step of the first removal.
    first: Option<(Real, u64)>,
}

impl Escapes {
    /// A record from its stored parts (checkpoint load): the initial indices, in any order,
    /// each at most once, and the time and step of the first removal (required when any
    /// particle was removed).
    pub fn from_parts(mut removed: Vec<u32>, first: Option<(Real, u64)>) -> Result<Self, String> {
        removed.sort_unstable();
        if removed.windows(2).any(|w| w[0] == w[1]) {
            return Err("a removed particle is listed twice".into());
        }
        if removed.is_empty() != first.is_none() {
            return Err("the time of the first removal disagrees with the removed list".into());
        }
        if first.is_some_and(|(t, _)| !t.is_finite()) {
            return Err("non-finite time of the first removal".into());
        }
        Ok(Self { removed, first })
    }

    /// Number of removed particles.
    pub fn count(&self) -> usize {
        self.removed.len()
    }

    /// The removed particles, as indices in the initial particle set, ascending.
    pub fn removed(&self) -> &[u32] {
        &self.removed
    }

    /// Time (s) of the first removal.
    pub fn first_time(&self) -> Option<Real> {
        self.first.map(|f| f.0)
    }

    /// Step of the first removal.
    pub fn first_step(&self) -> Option<u64> {
        self.first.map(|f| f.1)
    }

    /// The time and step of the first removal.
    pub fn first(&self) -> Option<(Real, u64)> {
        self.first
    }

    /// Index in the initial particle set of the particle now at `current`.
    pub fn initial_index(&self, current: usize) -> usize {
        let mut id = current;
        for &r in &self.removed {
            if r as usize <= id {
                id += 1;
            } else {
                break;
            }
        }
        id
    }

    /// Current index of the particle at `initial` in the initial set; `None` if removed.
    pub fn current_index(&self, initial: usize) -> Option<usize> {
        let below = self.removed.partition_point(|&r| (r as usize) < initial);
        match self.removed.get(below) {
            Some(&r) if r as usize == initial => None,
            _ => Some(initial - below),
        }
    }

    /// Records the removal of the particles now at `current` (ascending) at time `t`, step
    /// `step`.
    fn record(&mut self, current: &[usize], t: Real, step: u64) {
        let initial: Vec<u32> = current
            .iter()
            .map(|&c| self.initial_index(c) as u32)
            .collect();
        self.removed.extend(initial);
        self.removed.sort_unstable();
        if !current.is_empty() && self.first.is_none() {
            self.first = Some((t, step));
        }
    }
}

impl Simulation {
    /// Advances the clock by `dt`, checks the new state and removes (or, under
    /// [`DomainExit::Stop`], stops at) the fluid particles outside the domain.
    pub(crate) fn advance_and_check(&mut self, dt: Real) -> Result<(), MpsError> {
        self.t += dt;
        self.steps += 1;
        let gone = self.check_state(self.params.domain_exit)?;
        if !gone.is_empty() {
            self.remove_fluid(&gone)?;
        }
        Ok(())
    }

    /// Checks every particle in index order: a non-finite position, velocity or pressure is
    /// an error; a fluid particle outside the domain is an error under [`DomainExit::Stop`]
    /// and is listed (ascending indices) under [`DomainExit::Remove`].
    pub(crate) fn check_state(&self, exit: DomainExit) -> Result<Vec<usize>, MpsError> {
        let p = &self.particles;
        let (lo, hi) = (self.params.domain_min, self.params.domain_max);
        let mut outside = Vec::new();
        for i in 0..p.len() {
            let non_finite = |field| MpsError::NonFinite {
                step: self.steps,
                particle: i,
                field,
            };
            if !(p.pos[i].x.is_finite() && p.pos[i].y.is_finite()) {
                return Err(non_finite("position"));
            }
            if !(p.vel[i].x.is_finite() && p.vel[i].y.is_finite()) {
                return Err(non_finite("velocity"));
            }
            if !p.pressure[i].is_finite() {
                return Err(non_finite("pressure"));
            }
            let r = p.pos[i];
            if p.kind[i] == ParticleKind::Fluid
                && (r.x < lo.x || r.y < lo.y || r.x > hi.x || r.y > hi.y)
            {
                match exit {
                    DomainExit::Stop => {
                        return Err(MpsError::ParticleEscaped {
                            step: self.steps,
                            particle: i,
                            x: r.x,
                            y: r.y,
                        })
                    }
                    DomainExit::Remove => outside.push(i),
                }
            }
        }
        Ok(outside)
    }

    /// Removes the fluid particles now at `gone` (ascending) and records them at the current
    /// time (module header).
    fn remove_fluid(&mut self, gone: &[usize]) -> Result<(), MpsError> {
        let n = self.particles.len();
        debug_assert!(gone.windows(2).all(|w| w[0] < w[1]));
        debug_assert!(gone
            .iter()
            .all(|&i| self.particles.kind[i] == ParticleKind::Fluid));
        let mut keep = Vec::with_capacity(n - gone.len());
        let mut next = gone.iter().peekable();
        for i in 0..n {
            if next.peek() == Some(&&i) {
                next.next();
            } else {
                keep.push(i as u32);
            }
        }
        self.escapes.record(gone, self.t, self.steps);
        self.particles.select(&keep);
        if self.particles.count(ParticleKind::Fluid) == 0 {
            return Err(MpsError::NoFluidLeft {
                step: self.steps,
                removed: self.escapes.count(),
            });
        }
        for b in &mut self.bodies {
            for q in &mut b.particles {
                *q -= gone.partition_point(|&g| g < *q as usize) as u32;
            }
        }
        let state: Vec<(String, Vec<Real>)> = self
            .closure
            .state()
            .into_iter()
            .filter(|(_, v)| v.len() == n)
            .map(|(name, v)| {
                let kept = keep.iter().map(|&k| v[k as usize]).collect();
                (name.to_string(), kept)
            })
            .collect();
        self.closure = self.params.closure.build(keep.len());
        for (name, v) in &state {
            self.closure.set_state(name, v)?;
        }
        self.clear_scratch();
        self.ppe = PressureSolver::new();
        self.neighbours.rebuild(&self.particles.pos);
        Ok(())
    }

    /// Removes the particles `escapes` lists from a simulation freshly built from the scene
    /// and adopts the record (checkpoint load). Every listed particle must be a fluid
    /// particle of the scene.
    pub fn adopt_escapes(&mut self, escapes: Escapes) -> Result<(), MpsError> {
        if self.escapes.count() > 0 {
            return Err(MpsError::InvalidParams(
                "escaped particles can only be adopted by a fresh simulation".into(),
            ));
        }
        let gone: Vec<usize> = escapes.removed().iter().map(|&r| r as usize).collect();
        if let Some(&bad) = gone
            .iter()
            .find(|&&i| i >= self.particles.len() || self.particles.kind[i] != ParticleKind::Fluid)
        {
            return Err(MpsError::InvalidParams(format!(
                "removed particle {bad} is not a fluid particle of this scene"
            )));
        }
        if !gone.is_empty() {
            self.remove_fluid(&gone)?;
        }
        self.escapes = escapes;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::lattice_tank;
    use crate::turbulence::ClosureSpec;

    /// Every per-particle array and the closure state follow a removal: after removing
    /// three fluid particles, each remaining particle carries the values of its initial
    /// index.
    #[test]
    fn removal_keeps_every_per_particle_state_aligned() {
        let (mut p, mut params) = lattice_tank(6);
        params.closure = ClosureSpec::from_slug("k-epsilon").unwrap();
        for i in 0..p.len() {
            p.pressure[i] = i as Real;
            p.nu_t[i] = 2.0 * i as Real;
        }
        let fluid: Vec<usize> = (0..p.len())
            .filter(|&i| p.kind[i] == ParticleKind::Fluid)
            .collect();
        let gone = [fluid[0], fluid[7], fluid[fluid.len() - 1]];
        let before = p.clone();
        let mut sim = Simulation::new(p, params).unwrap();
        let n = sim.particles.len();
        let k: Vec<Real> = (0..n).map(|i| 1.0 + i as Real).collect();
        let eps: Vec<Real> = (0..n).map(|i| 1.0 + 3.0 * i as Real).collect();
        sim.closure.set_state("k", &k).unwrap();
        sim.closure.set_state("epsilon", &eps).unwrap();
        sim.remove_fluid(&gone).unwrap();
        assert_eq!(sim.particles.len(), n - 3);
        assert_eq!(sim.escapes.count(), 3);
        let state = sim.closure.state();
        for i in 0..sim.particles.len() {
            let i0 = sim.escapes.initial_index(i);
            assert!(!gone.contains(&i0));
            assert_eq!(sim.particles.pos[i], before.pos[i0]);
            assert_eq!(sim.particles.kind[i], before.kind[i0]);
            assert_eq!(sim.particles.pressure[i], i0 as Real);
            assert_eq!(sim.particles.nu_t[i], 2.0 * i0 as Real);
            assert_eq!(sim.particles.wall_dist[i], before.wall_dist[i0]);
            assert_eq!(state[0].1[i], 1.0 + i0 as Real, "k of {i0}");
            assert_eq!(state[1].1[i], 1.0 + 3.0 * i0 as Real, "epsilon of {i0}");
        }
        assert_eq!(sim.neighbours.len(), n - 3);
    }

    #[test]
    fn index_translation_round_trips() {
        let mut e = Escapes::default();
        // Initial 0..10; remove initial 3 and 7 (current 3, 7), then current 5 (initial 6).
        e.record(&[3, 7], 0.5, 10);
        assert_eq!(e.removed(), &[3, 7]);
        e.record(&[5], 0.6, 12);
        assert_eq!(e.removed(), &[3, 6, 7]);
        assert_eq!(e.first(), Some((0.5, 10)));
        let alive: Vec<usize> = (0..10).filter(|i| ![3, 6, 7].contains(i)).collect();
        for (cur, &init) in alive.iter().enumerate() {
            assert_eq!(e.initial_index(cur), init);
            assert_eq!(e.current_index(init), Some(cur));
        }
        for gone in [3, 6, 7] {
            assert_eq!(e.current_index(gone), None);
        }
    }

    #[test]
    fn from_parts_rejects_inconsistent_records() {
        assert!(Escapes::from_parts(vec![1, 1], Some((0.1, 1))).is_err());
        assert!(Escapes::from_parts(vec![1], None).is_err());
        assert!(Escapes::from_parts(vec![], Some((0.1, 1))).is_err());
        let e = Escapes::from_parts(vec![4, 2], Some((0.1, 1))).unwrap();
        assert_eq!(e.removed(), &[2, 4]);
    }
}
