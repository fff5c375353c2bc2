//! One projection time step (paper section 3 and Fig. 1; numerics guide 1.10).
//!
//! [`Simulation::step_capped`] is the paper's algorithm as a list of named stages, each a
//! method of its own with its own timer entry in [`StageTimes`]:
//!
//! | stage | method | equations |
//! |---|---|---|
//! | time step | [`Simulation::time_step`] | Courant (Eq. 31), diffusion and gravity-wave limits |
//! | neighbours at `r^n` | [`Neighbours::update`] | Verlet list (`crate::grid`) |
//! | number density `n^k` | `number_density_at_start` | Eq. 5 (and the PPE source's own, [`SourceDensity`]) |
//! | turbulence | `eddy_viscosity` | `nu_t`, Eqs. 10-20 |
//! | predictor | `predictor` | Eqs. 21-23: `u* = u + dt [(nu + nu_t) lap u + g]`, `r* = r + dt u*`; bodies at `t + dt` |
//! | neighbours at `r*` | [`Neighbours::update`] | |
//! | collision | `collision` | stabiliser (`crate::collision`) |
//! | number density `n*` | `number_density_predicted` | Eq. 5 at `r*` |
//! | free surface | `free_surface` | Eq. 28 and sub-checks ([`crate::free_surface::SurfaceTest`]) |
//! | PPE | `pressure_poisson` | Eq. 24 (sign corrected), `crate::ppe` |
//! | pressure gradient | `pressure_gradient` | ghost pressures (`crate::boundary`), Eq. 6 family ([`crate::models::PressureGradient`]) |
//! | correction | `correction` | Eqs. 25-27: `u = u* - dt/rho grad P`, `r = r* + dt (u - u*)` |
//! | shifting | `shifting` | stabiliser (`crate::shifting`) |
//! | checks | `advance_and_check` | clock, NaN, fluid outside the domain removed or fatal (`crate::domain`) |
//!
//! Every model choice is made by the family types of [`crate::models`], selected from the
//! parameters in one place ([`StepModels::select`]); the step body has no model switch.

use crate::body::RigidBody;
use crate::clock::DtLimit;
use crate::collision::{collide, CollisionFields};
use crate::domain::Escapes;
use crate::error::MpsError;
use crate::grid::Neighbours;
use crate::math::{Real, Vec2};
use crate::models::{GradientScratch, SourceDensity, StepModels};
use crate::operators::{
    number_density_into, strain_rate, velocity_gradient_into, viscous_term_into, WallSurfaceData,
};
use crate::particles::{ParticleKind, ParticleSet};
use crate::ppe::{PpeInfo, PpeInput, PressureSolver};
use crate::shifting::{shift_into, ShiftingSpec};
use crate::turbulence::{ClosureInfo, FlowContext, TurbulenceClosure};
use crate::weight::{Reference, Standard};
use nalgebra::Matrix2;
use std::time::Instant;

pub use crate::params::{DomainExit, OperatorVariant, SolverParams};

/// Wall-clock time of each stage of the last step (s).
#[derive(Clone, Copy, Debug, Default)]
pub struct StageTimes {
    /// Neighbour search: the Verlet-list updates at `r^n`, at `r*` and after a collision.
    pub neighbours: Real,
    /// Number densities `n^k` and `n*` (Eq. 5, and the PPE source's own weight).
    pub number_density: Real,
    /// Free-surface test (Eq. 28 and its sub-checks).
    pub free_surface: Real,
    /// Turbulence closure (gradient, nu_t, transport).
    pub closure: Real,
    /// Predictor (viscous term, gravity, advection) and body motion.
    pub predictor: Real,
    /// Collision model.
    pub collision: Real,
    /// PPE assembly.
    pub ppe_assembly: Real,
    /// PPE solve.
    pub ppe_solve: Real,
    /// Part of `ppe_solve` spent building the AMG hierarchy (not added again by
    /// [`StageTimes::total`]).
    pub ppe_setup: Real,
    /// Ghost pressures, pressure gradient and the stored pressures made physical.
    pub gradient: Real,
    /// Velocity and position correction (Eqs. 25-27).
    pub correction: Real,
    /// Particle shifting.
    pub shifting: Real,
    /// Clock advance and the state checks (NaN, escaped particles).
    pub checks: Real,
}

impl StageTimes {
    /// The stages in step order, as (name, time in s); `ppe_setup` is listed inside
    /// `ppe_solve` and not here.
    pub fn stages(&self) -> [(&'static str, Real); 12] {
        [
            ("neighbours", self.neighbours),
            ("number_density", self.number_density),
            ("closure", self.closure),
            ("predictor", self.predictor),
            ("collision", self.collision),
            ("free_surface", self.free_surface),
            ("ppe_assembly", self.ppe_assembly),
            ("ppe_solve", self.ppe_solve),
            ("gradient", self.gradient),
            ("correction", self.correction),
            ("shifting", self.shifting),
            ("checks", self.checks),
        ]
    }

    /// Adds `other` stage by stage.
    pub fn accumulate(&mut self, other: &StageTimes) {
        self.neighbours += other.neighbours;
        self.number_density += other.number_density;
        self.free_surface += other.free_surface;
        self.closure += other.closure;
        self.predictor += other.predictor;
        self.collision += other.collision;
        self.ppe_assembly += other.ppe_assembly;
        self.ppe_solve += other.ppe_solve;
        self.ppe_setup += other.ppe_setup;
        self.gradient += other.gradient;
        self.correction += other.correction;
        self.shifting += other.shifting;
        self.checks += other.checks;
    }

    /// Sum of the timed stages (s).
    pub fn total(&self) -> Real {
        self.stages().iter().map(|s| s.1).sum()
    }
}

/// Runs `f` and adds its wall time to `slot`.
#[inline]
fn timed<R>(slot: &mut Real, f: impl FnOnce() -> R) -> R {
    let t0 = Instant::now();
    let r = f();
    *slot += t0.elapsed().as_secs_f64();
    r
}

/// What one step did (house rule 6: results are values, not log lines).
#[derive(Clone, Copy, Debug, Default)]
pub struct StepReport {
    /// Time after the step (s).
    pub t: Real,
    /// Step size (s).
    pub dt: Real,
    /// Which limit set `dt`.
    pub dt_limit: DtLimit,
    /// The PPE solve.
    pub ppe: PpeInfo,
    /// Free-surface fluid particles.
    pub n_surface: usize,
    /// Largest fluid speed after the step (m/s).
    pub max_speed: Real,
    /// Closure report.
    pub closure: ClosureInfo,
    /// Colliding pairs.
    pub collisions: usize,
    /// Whether the neighbour list was rebuilt.
    pub rebuilt: bool,
    /// Stage timings.
    pub times: StageTimes,
}

/// Per-step buffers of the stages, each named after the stage that writes it (resized,
/// reused: nothing is allocated after the first step).
#[derive(Default)]
struct StepScratch {
    /// Eq. 4 number density at the start of the step, `n^k`.
    n_start: Vec<Real>,
    /// The PPE source's number densities.
    source_density: SourceDensity,
    /// Closure inputs: velocity gradient and strain rate.
    vel_grad: Vec<Matrix2<Real>>,
    strain: Vec<Real>,
    /// Predictor: viscous acceleration.
    acc: Vec<Vec2>,
    /// Acceleration of every particle (moving solids only; read by the PPE and the ghosts).
    accel_wall: Vec<Vec2>,
    /// Collision velocity corrections.
    dv: Vec<Vec2>,
    /// Free surface: neighbour counts.
    count: Vec<u32>,
    /// The velocity the PPE source reads.
    vel_star: Vec<Vec2>,
    /// Pressure gradient and its buffers.
    grad_p: Vec<Vec2>,
    gradient: GradientScratch,
    /// Ghost-pressure scratch.
    ghost: Vec<Real>,
    /// Shifting displacements.
    shift: Vec<Vec2>,
}

impl StepScratch {
    fn resize(&mut self, np: usize) {
        for v in [&mut self.n_start, &mut self.strain, &mut self.ghost] {
            v.resize(np, 0.0);
        }
        for v in [
            &mut self.acc,
            &mut self.accel_wall,
            &mut self.vel_star,
            &mut self.grad_p,
            &mut self.dv,
        ] {
            v.resize(np, Vec2::zeros());
        }
    }
}

/// A thin owner of the state of one run.
pub struct Simulation {
    /// The particles.
    pub particles: ParticleSet,
    /// Parameters (read at every step: a change between steps takes effect at the next).
    pub params: SolverParams,
    /// Lattice reference values (n0, lambda per radius).
    pub reference: Reference,
    /// Neighbour list.
    pub neighbours: Neighbours,
    /// PPE solver and its buffers.
    pub ppe: PressureSolver,
    /// The turbulence closure.
    pub closure: Box<dyn TurbulenceClosure>,
    /// Moving bodies.
    pub bodies: Vec<RigidBody>,
    /// Current time (s).
    pub t: Real,
    /// Steps taken.
    pub steps: u64,
    /// The last step's report.
    pub last: StepReport,
    /// Stage times summed over every step so far (s).
    pub times: StageTimes,
    /// Fluid particles removed for leaving the domain ([`crate::domain`]).
    pub escapes: Escapes,
    scratch: StepScratch,
}

impl Simulation {
    /// Validates the parameters and sets up the run.
    pub fn new(particles: ParticleSet, params: SolverParams) -> Result<Self, MpsError> {
        params.validate()?;
        particles.check_lengths();
        if particles.count(ParticleKind::Fluid) == 0 {
            return Err(MpsError::InvalidParams(
                "the case contains no fluid particle".into(),
            ));
        }
        let reference = Reference::from_lattice::<Standard>(params.l0, &params.radii);
        let re_max = params.radii.max(params.l0);
        let closure = params.closure.build(particles.len());
        let mut sim = Self {
            neighbours: Neighbours::new(re_max, params.skin * params.l0),
            particles,
            reference,
            ppe: PressureSolver::new(),
            closure,
            bodies: Vec::new(),
            t: 0.0,
            steps: 0,
            last: StepReport::default(),
            times: StageTimes::default(),
            escapes: Escapes::default(),
            scratch: StepScratch::default(),
            params,
        };
        // A fluid particle outside the domain at the start is an input error, whatever
        // `domain_exit` says.
        sim.check_state(DomainExit::Stop)?;
        // Every operator radius is indexed (`crate::grid`, radius lists).
        for re in [
            sim.reference.number_density.re,
            sim.reference.gradient.re,
            sim.reference.laplacian.re,
        ] {
            sim.neighbours.index_radius(re);
        }
        sim.neighbours.update(&sim.particles.pos);
        let re_n = sim.reference.number_density.re;
        number_density_into(&sim.neighbours, re_n, &mut sim.particles.n);
        Ok(sim)
    }

    /// Recomputes the derived per-particle state at the current positions: refreshes the
    /// neighbour geometry (no rebuild), the number density `n` (Eq. 5) and the free-surface
    /// flags (Eq. 28 and the count check). Used after a checkpoint load; a step overwrites
    /// both before it reads them, so this only matters for output written before the next
    /// step. During a run `n` and the flags are those of the last PPE (at `r*`).
    pub fn refresh_derived(&mut self) {
        self.neighbours.refresh(&self.particles.pos);
        let re_n = self.reference.number_density.re;
        number_density_into(&self.neighbours, re_n, &mut self.particles.n);
        self.free_surface(&StepModels::select(&self.params));
    }

    /// Drops the per-step buffers (they are rebuilt at the next step, as after a checkpoint
    /// load); used when the particle count changes.
    pub(crate) fn clear_scratch(&mut self) {
        self.scratch = StepScratch::default();
    }

    /// Adds a moving body.
    pub fn add_body(&mut self, body: RigidBody) {
        for &p in &body.particles {
            self.particles.body[p as usize] = (self.bodies.len() + 1) as u16;
        }
        self.bodies.push(body);
    }

    /// Advances one step of at most `dt_cap` seconds: the stages of the module header.
    pub fn step_capped(&mut self, dt_cap: Real) -> Result<StepReport, MpsError> {
        let models = StepModels::select(&self.params);
        let mut times = StageTimes::default();
        self.scratch.resize(self.particles.len());
        let (dt, dt_limit) = self.time_step(dt_cap)?;
        let rebuilt = timed(&mut times.neighbours, || {
            self.neighbours.update(&self.particles.pos)
        });
        timed(&mut times.number_density, || {
            self.number_density_at_start(&models)
        });
        let closure = timed(&mut times.closure, || self.eddy_viscosity(dt))?;
        timed(&mut times.predictor, || self.predictor(&models, dt));
        timed(&mut times.neighbours, || {
            self.neighbours.update(&self.particles.pos)
        });
        let collisions = timed(&mut times.collision, || self.collision(&models, dt));
        timed(&mut times.neighbours, || self.after_collision(collisions));
        timed(&mut times.number_density, || {
            self.number_density_predicted(&models)
        });
        timed(&mut times.free_surface, || self.free_surface(&models));
        let ppe = self.pressure_poisson(&models, dt)?;
        times.ppe_assembly = ppe.assembly_s;
        times.ppe_solve = ppe.solve_s;
        times.ppe_setup = ppe.setup_s;
        timed(&mut times.gradient, || self.pressure_gradient(&models));
        timed(&mut times.correction, || self.correction(dt));
        timed(&mut times.shifting, || self.shifting(models.shifting));
        timed(&mut times.checks, || self.advance_and_check(dt))?;
        self.times.accumulate(&times);
        self.last = StepReport {
            t: self.t,
            dt,
            dt_limit,
            ppe,
            n_surface: self.surface_fluid_count(),
            max_speed: self.max_fluid_speed(),
            closure,
            collisions,
            rebuilt,
            times,
        };
        Ok(self.last)
    }

    /// Advances one step.
    pub fn step(&mut self) -> Result<StepReport, MpsError> {
        self.step_capped(Real::INFINITY)
    }

    /// Steps until `t_end`, landing on it exactly; `on_step` sees every report.
    pub fn run_until(
        &mut self,
        t_end: Real,
        mut on_step: impl FnMut(&Simulation, &StepReport),
    ) -> Result<(), MpsError> {
        while self.t < t_end - 1e-12 {
            let rep = self.step_capped(t_end - self.t)?;
            on_step(self, &rep);
        }
        Ok(())
    }

    /// The step size from the Courant (Eq. 31), diffusion and gravity-wave limits, at most
    /// `dt_cap`, and the limit that set it.
    pub fn time_step(&self, dt_cap: Real) -> Result<(Real, DtLimit), MpsError> {
        let prm = &self.params;
        let nu_eff = prm.nu + self.last.closure.max_nu_t;
        let (mut dt, mut limit) = prm.time.dt(prm.l0, self.max_fluid_speed(), nu_eff);
        // Landing on an output time: spread the remaining interval over equal steps when it
        // is less than four normal steps, instead of a last sliver step. A sliver step makes
        // the pressure (a Lagrange multiplier scaled by 1/dt) wrong exactly at the sample
        // time: measured -20% to -30% on the slope bed of the solitary-slope case.
        if dt_cap < 4.0 * dt {
            let n = (dt_cap / dt * (1.0 - 1e-12)).ceil().max(1.0);
            dt = dt_cap / n;
            limit = DtLimit::Output;
        }
        if dt < prm.time.dt_min {
            return Err(MpsError::InvalidParams(format!(
                "time step {dt:.3e} s fell below dt_min = {:.3e} s at step {} (flow too fast for l0)",
                prm.time.dt_min, self.steps
            )));
        }
        Ok((dt, limit))
    }

    /// `n^k` at `r^n` (Eq. 5), and the PPE source's own `n^k` (the ECS coefficient
    /// `a = (n^k - n0)/n0` of Khayyer & Gotoh 2011 is taken at `r^n`).
    fn number_density_at_start(&mut self, models: &StepModels) {
        let sc = &mut self.scratch;
        sc.source_density.at_start(
            models.source_density,
            &self.neighbours,
            &self.reference,
            &mut sc.n_start,
        );
    }

    /// The closure's eddy viscosity `nu_t` (Eqs. 10-20) and its transport over `dt`.
    fn eddy_viscosity(&mut self, dt: Real) -> Result<ClosureInfo, MpsError> {
        let (prm, sc, np) = (&self.params, &mut self.scratch, self.particles.len());
        let needs = self.closure.needs_strain_rate();
        if needs {
            sc.vel_grad.resize(np, Matrix2::zeros());
            velocity_gradient_into(
                &self.neighbours,
                &self.particles.vel,
                self.reference.gradient.re,
                self.reference.gradient.n0,
                &mut sc.vel_grad,
            );
            for (s, g) in sc.strain.iter_mut().zip(&sc.vel_grad) {
                *s = strain_rate(g);
            }
        }
        let ParticleSet {
            pos,
            vel,
            kind,
            surface,
            nu_t,
            ..
        } = &mut self.particles;
        let ctx = FlowContext {
            pos,
            vel,
            kind,
            surface,
            n: &sc.n_start,
            neighbours: &self.neighbours,
            reference: &self.reference,
            velocity_gradient: if needs { &sc.vel_grad } else { &[] },
            strain_rate: if needs { &sc.strain } else { &[] },
            nu: prm.nu,
            l0: prm.l0,
            gravity: prm.gravity,
            nu_t_max: (prm.time.nu_max_at_dt_max(prm.l0) - prm.nu).max(0.0),
        };
        let info = self.closure.eddy_viscosity(&ctx, nu_t)?;
        self.closure.advance(&ctx, dt)?;
        Ok(info)
    }

    /// Eqs. 21-23: `u* = u + dt [(nu + nu_t) lap u + g]`, `r* = r + dt u*` for the fluid
    /// (the wall treatment decides what the solid neighbours show the viscous term); moving
    /// bodies are placed at `t + dt` with their velocity and acceleration there.
    fn predictor(&mut self, models: &StepModels, dt: Real) {
        let (prm, sc, p) = (&self.params, &mut self.scratch, &mut self.particles);
        let lap = &self.reference.laplacian;
        viscous_term_into(
            &self.neighbours,
            &p.kind,
            &p.vel,
            prm.nu,
            &p.nu_t,
            lap.re,
            lap.n0,
            lap.lambda,
            models.walls.viscosity,
            WallSurfaceData {
                normal: &p.wall_normal,
                dist: &p.wall_dist,
                l0: prm.l0,
            },
            &mut sc.acc,
        );
        for i in 0..p.len() {
            if p.kind[i] == ParticleKind::Fluid {
                p.vel[i] += dt * (sc.acc[i] + prm.gravity);
                p.pos[i] += dt * p.vel[i];
            }
        }
        let t1 = self.t + dt;
        for b in &self.bodies {
            let (s, v, a) = (
                b.motion.displacement(t1),
                b.motion.velocity(t1),
                b.motion.acceleration(t1),
            );
            for (&q, r0) in b.particles.iter().zip(&b.rest) {
                p.pos[q as usize] = r0 + s;
                p.vel[q as usize] = v;
                sc.accel_wall[q as usize] = a;
            }
        }
    }

    /// The collision model on the list at `r*`; returns the number of colliding pairs.
    fn collision(&mut self, models: &StepModels, dt: Real) -> usize {
        let (prm, p) = (&self.params, &mut self.particles);
        collide(
            &self.neighbours,
            &p.kind,
            &mut p.pos,
            &mut p.vel,
            prm.l0,
            dt,
            &models.collision,
            CollisionFields {
                pressure: &p.pressure,
                rho: prm.rho,
                g: prm.gravity.norm(),
            },
            &mut self.scratch.dv,
        )
    }

    /// The list follows the particles the collision moved (nothing to do without one).
    fn after_collision(&mut self, collisions: usize) {
        if collisions > 0 {
            self.neighbours.update(&self.particles.pos);
        }
    }

    /// `n*` at `r*` (Eq. 5), and the PPE source's own `n*`.
    fn number_density_predicted(&mut self, models: &StepModels) {
        self.scratch.source_density.at_predicted(
            models.source_density,
            &self.neighbours,
            &self.reference,
            &mut self.particles.n,
        );
    }

    /// Free-surface flags at `r*` from `n*` (Eq. 28 and the sub-checks).
    fn free_surface(&mut self, models: &StepModels) {
        let p = &mut self.particles;
        models.surface.flag_into(
            &self.reference,
            &self.neighbours,
            &p.kind,
            &p.n,
            &mut self.scratch.count,
            &mut p.surface,
        );
    }

    /// The PPE (Eq. 24 with the corrected sign) at `r*`; writes the pressure of the
    /// unknowns and of the free surface.
    fn pressure_poisson(&mut self, models: &StepModels, dt: Real) -> Result<PpeInfo, MpsError> {
        let (prm, sc, p) = (&self.params, &mut self.scratch, &mut self.particles);
        models
            .walls
            .source_velocity_into(&p.kind, &p.vel, dt, prm.gravity, &mut sc.vel_star);
        let kernel = models.source_density;
        let input = PpeInput {
            nb: &self.neighbours,
            kind: &p.kind,
            surface: &p.surface,
            vel: &sc.vel_star,
            n_star: sc.source_density.star(kernel, &p.n),
            n_start: sc.source_density.start(kernel, &sc.n_start),
            accel: &sc.accel_wall,
            reference: &self.reference,
            rho: prm.rho,
            dt,
            gravity: prm.gravity,
            step: self.steps,
        };
        self.ppe.solve(&input, &prm.ppe, &mut p.pressure)
    }

    /// Ghost pressures of dummies and dummy-like walls (also output and probes), the
    /// pressure gradient that reads them, then the stored pressures made physical.
    fn pressure_gradient(&mut self, models: &StepModels) {
        let (prm, sc, p) = (&self.params, &mut self.scratch, &mut self.particles);
        models.walls.ghost_pressures(
            &self.neighbours,
            &p.kind,
            &p.surface,
            &sc.accel_wall,
            prm.rho,
            prm.gravity,
            self.reference.number_density.re,
            &mut p.pressure,
            &mut sc.ghost,
        );
        models.gradient.gradient_into(
            &self.neighbours,
            &p.kind,
            &p.pressure,
            &self.reference,
            &mut sc.gradient,
            &mut sc.grad_p,
        );
        models
            .walls
            .physical_pressures(&p.kind, &p.surface, &mut p.pressure);
    }

    /// Eqs. 25-27: `u = u* - dt/rho grad P`, `r = r* + dt (u - u*)` for the fluid.
    fn correction(&mut self, dt: Real) {
        let (rho, sc, p) = (self.params.rho, &self.scratch, &mut self.particles);
        for i in 0..p.len() {
            if p.kind[i] == ParticleKind::Fluid {
                let du = -(dt / rho) * sc.grad_p[i];
                p.vel[i] += du;
                p.pos[i] += dt * du;
            }
        }
    }

    /// Particle shifting on the neighbour list at `r*` (no-op for [`ShiftingSpec::None`]).
    fn shifting(&mut self, spec: ShiftingSpec) {
        if spec == ShiftingSpec::None {
            return;
        }
        let (sc, p, r) = (&mut self.scratch, &mut self.particles, &self.reference);
        sc.shift.resize(p.len(), Vec2::zeros());
        shift_into(
            spec,
            &self.neighbours,
            &p.kind,
            &p.surface,
            self.params.l0,
            r.gradient.re,
            r.gradient.n0,
            r.laplacian.re,
            &mut sc.shift,
        );
        for (x, s) in p.pos.iter_mut().zip(&sc.shift) {
            *x += s;
        }
    }

    fn max_fluid_speed(&self) -> Real {
        let p = &self.particles;
        (0..p.len())
            .filter(|&i| p.kind[i] == ParticleKind::Fluid)
            .map(|i| p.vel[i].norm())
            .fold(0.0, Real::max)
    }

    fn surface_fluid_count(&self) -> usize {
        let p = &self.particles;
        (0..p.len())
            .filter(|&i| p.kind[i] == ParticleKind::Fluid && p.surface[i])
            .count()
    }
}
