//! The `[physics]` and `[solver]` tables: the solver parameters of the case.
//!
//! `[physics]` sets the density, the kinematic viscosity and gravity `[0, -g]` (the initial
//! conditions are hydrostatic in y). `[solver]` applies the operator variant's preset
//! (`OperatorVariant::apply`), then the file's overrides ([`SolverOverrides`], checked here for
//! case files and for `WithSolver` alike): the PPE source term, its density kernel, the
//! ghost-pressure clip, Fickian shifting and the collision distance (also kept apart, so
//! `Case::adjust_params` applies them over a CLI variant), the PPE tolerance and linear
//! solver, the wall viscosity, the turbulence closure and its constants, the Courant number
//! and largest time step, the collision model and restitution, the free-surface detection
//! (Eq. 28, threshold `beta` on the particle number density, and its two sub-checks of
//! numerics guide 1.7: the neighbour count ratio and the neighbour-centroid deviation), the
//! end time and the output interval.
//!
//! The wave speed of the gravity-wave time-step limit is `solver.wave_speed`, else the
//! celerity of the solitary wave (`sqrt(g (h + H))`), else the shallow-water speed
//! `sqrt(g d)` of the still-water depth `d` (level minus the lowest fluid bottom).

use super::ctx::{Ctx, R};
use super::fluid::{Initial, Region};
use crate::casefile::schema::*;
use mps_core::math::Real;
use mps_core::ppe::{DensityKernel, SourceTerm};
use mps_core::{ClosureSpec, OperatorVariant, SolverParams};

/// The settings of `[solver]` that the case keeps besides its [`SolverParams`].
pub(super) struct SolverTable {
    /// The file's operator variant.
    pub variant: OperatorVariant,
    /// The file's closure.
    pub closure: ClosureSpec,
    /// The PPE overrides of the file.
    pub ppe: PpeOverrides,
    /// End time (s).
    pub end_time: Real,
    /// Surface-probe sampling interval (s; 0 = every step).
    pub output_interval: Real,
}

/// Settings that override the operator variant's, if the file sets them (applied again
/// over a CLI variant by `Case::adjust_params`).
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct PpeOverrides {
    /// Source term.
    pub source: Option<SourceTerm>,
    /// Weight `gamma` of the variant's own source term (when `source` is absent).
    pub source_gamma: Option<Real>,
    /// Density kernel of the source.
    pub density_kernel: Option<DensityKernel>,
    /// Ghost-pressure clip.
    pub ghost_clip: Option<bool>,
    /// Shifting.
    pub shifting: Option<mps_core::shifting::ShiftingSpec>,
    /// Minimum distance of the collision model (in `l0`).
    pub collision_distance: Option<Real>,
}

/// `[physics]`: density, viscosity and gravity into `params`.
pub(super) fn physics(c: &Ctx, ph: &PhysicsSection, params: &mut SolverParams) -> R<()> {
    if let Some(rho) = ph.density {
        params.rho = c.positive("physics.density", rho, "density in kg/m^3")?;
    }
    if let Some(nu) = ph.viscosity {
        params.nu = c.non_negative("physics.viscosity", nu, "kinematic viscosity in m^2/s")?;
    }
    if let Some(g) = ph.gravity {
        let g = c.vector("physics.gravity", g)?;
        if !(g.x == 0.0 && g.y < 0.0) {
            return c.err(
                "physics.gravity",
                format!(
                    "expected [0, -g] with g > 0 in m/s^2 (the initial conditions are \
                         hydrostatic in y), got [{}, {}]",
                    g.x, g.y
                ),
            );
        }
        params.gravity = g;
    }
    Ok(())
}

/// `[solver]` of a case file: the variant's preset, the overrides ([`overrides`]), the
/// closure, the end time (required) and the output interval, into `params`.
pub(super) fn solver(c: &Ctx, s: &SolverOverrides, params: &mut SolverParams) -> R<SolverTable> {
    let variant = s
        .variant
        .map_or_else(OperatorVariant::default, |v| v.value());
    variant.apply(params);
    let ppe = overrides(c, s, params)?;
    let closure = match &s.closure {
        None => ClosureSpec::None,
        Some(cl) => closure_spec(c, cl)?,
    };
    params.closure = closure;
    let Some(end_time) = s.end_time else {
        return c.err("solver", "missing field `end_time`");
    };
    let end_time = c.positive("solver.end_time", end_time, "end time in s")?;
    let output_interval = match s.output_interval {
        Some(v) => c.non_negative("solver.output_interval", v, "interval in s")?,
        None => 0.0,
    };
    Ok(SolverTable {
        variant,
        closure,
        ppe,
        end_time,
        output_interval,
    })
}

/// The overrides of `[solver]` that set [`SolverParams`] fields over the variant's preset:
/// the PPE ([`ppe_overrides`], tolerance, linear solver), the wall viscosity, the Courant
/// number and largest time step, the collision model and the free-surface detection
/// (Eq. 28 and its two sub-checks, numerics guide 1.7). Case files and
/// [`WithSolver`](super::WithSolver) share it.
pub(super) fn overrides(
    c: &Ctx,
    s: &SolverOverrides,
    params: &mut SolverParams,
) -> R<PpeOverrides> {
    let ppe = ppe_overrides(c, s, params)?;
    if let Some(t) = s.ppe_tol {
        if !(t.is_finite() && t > 0.0 && t < 1.0) {
            return c.err(
                "solver.ppe_tol",
                format!("expected a relative tolerance 0 < tol < 1, got {t}"),
            );
        }
        params.ppe.solver.rel_tol = t;
    }
    if let Some(k) = s.ppe_solver {
        params.ppe.solver.kind = k.value();
    }
    if let Some(r) = s.ppe_reuse {
        if r == 0 {
            return c.err(
                "solver.ppe_reuse",
                "expected at least 1 solve per preconditioner, got 0".to_string(),
            );
        }
        params.ppe.solver.ic_reuse = r as usize;
        params.ppe.solver.amg.reuse = r as usize;
    }
    if let Some(w) = s.wall_viscosity {
        params.wall_viscosity = w.value();
    }
    if let Some(cr) = s.courant {
        if !(cr.is_finite() && cr > 0.0 && cr <= 1.0) {
            return c.err(
                "solver.courant",
                format!("expected a Courant number 0 < Cr <= 1, got {cr}"),
            );
        }
        params.time.courant = cr;
    }
    if let Some(dt) = s.dt_max {
        params.time.dt_max = c.positive("solver.dt_max", dt, "time step in s")?;
    }
    if let Some(m) = s.collision {
        params.collision.model = m.value();
    }
    if let Some(e) = s.collision_restitution {
        if !(e.is_finite() && (0.0..=1.0).contains(&e)) {
            return c.err(
                "solver.collision_restitution",
                format!("expected a coefficient of restitution 0 <= e <= 1, got {e}"),
            );
        }
        params.collision.restitution = e;
    }
    if let Some(k) = s.neighbour_skin {
        if !(k.is_finite() && (0.0..2.0).contains(&k)) {
            return c.err(
                "solver.neighbour_skin",
                format!("expected a Verlet skin 0 <= skin < 2 (in spacings l0), got {k}"),
            );
        }
        params.skin = k;
    }
    if let Some(b) = s.surface_beta {
        if !(b.is_finite() && b > 0.0 && b < 1.0) {
            return c.err(
                "solver.surface_beta",
                format!("expected a threshold 0 < beta < 1 (Eq. 28), got {b}"),
            );
        }
        params.beta = b;
    }
    if let Some(r) = s.surface_count_ratio {
        if !(r.is_finite() && (0.0..=1.0).contains(&r)) {
            return c.err(
                "solver.surface_count_ratio",
                format!(
                    "expected a fraction of the lattice neighbour count in [0, 1] (0 = off), \
                     got {r}"
                ),
            );
        }
        params.surface_count_ratio = (r > 0.0).then_some(r);
    }
    if let Some(t) = s.surface_npcd {
        let t = c.non_negative(
            "solver.surface_npcd",
            t,
            "centroid deviation in l0 (0 = off)",
        )?;
        params.surface_npcd = (t > 0.0).then_some(t);
    }
    Ok(ppe)
}

/// The PPE source term (`solver.source`, `source_gamma`, `source_ecs`), its density kernel,
/// the ghost-pressure clip, shifting and the collision distance (the settings the variant's
/// preset sets): into `params` and returned. `source_gamma` without
/// `source` is the weight of the variant's own source.
fn ppe_overrides(c: &Ctx, s: &SolverOverrides, params: &mut SolverParams) -> R<PpeOverrides> {
    let source_name = s.source.and_then(|n| n.value());
    if let Some(gm) = s.source_gamma {
        if !(gm.is_finite() && (0.0..=1.0).contains(&gm)) {
            return c.err(
                "solver.source_gamma",
                format!("expected a weight 0 <= gamma <= 1, got {gm}"),
            );
        }
    }
    if s.source_ecs.is_some() && source_name != Some("higher-order") {
        return c.err(
            "solver.source_ecs",
            "applies only to source = \"higher-order\"",
        );
    }
    let source = match source_name {
        None => None,
        Some("number-density") => Some(SourceTerm::NumberDensity {
            gamma: s.source_gamma.unwrap_or(0.2),
        }),
        Some("mixed") => Some(SourceTerm::Mixed {
            gamma: s.source_gamma.unwrap_or(0.01),
        }),
        Some(_) => Some(SourceTerm::HigherOrder {
            gamma: s.source_gamma.unwrap_or(0.01),
            ecs: s.source_ecs.unwrap_or(true),
        }),
    };
    let source_gamma = if source.is_none() {
        s.source_gamma
    } else {
        None
    };
    let density_kernel = s.density_kernel.and_then(|k| k.value());
    let shifting = match s.shifting {
        None => None,
        Some(a) => {
            let a = c.non_negative("solver.shifting", a, "Fickian coefficient A (0 = off)")?;
            Some(mps_core::shifting::ShiftingSpec::fickian(a))
        }
    };
    let collision_distance = match s.collision_distance {
        None => None,
        Some(a) => Some(c.positive("solver.collision_distance", a, "minimum distance in l0")?),
    };
    let ppe = PpeOverrides {
        source,
        source_gamma,
        density_kernel,
        ghost_clip: s.ghost_clip,
        shifting,
        collision_distance,
    };
    ppe.apply(params);
    Ok(ppe)
}

impl PpeOverrides {
    /// Sets the overridden fields of `params` (over the variant's preset).
    pub(crate) fn apply(&self, params: &mut SolverParams) {
        if let Some(src) = self.source {
            params.ppe.source = src;
        }
        if let Some(g) = self.source_gamma {
            params.ppe.source = params.ppe.source.with_gamma(g);
        }
        if let Some(k) = self.density_kernel {
            params.ppe.density_kernel = k;
        }
        if let Some(g) = self.ghost_clip {
            params.ghost_clip = g;
        }
        if let Some(sh) = self.shifting {
            params.shifting = sh;
        }
        if let Some(a) = self.collision_distance {
            params.collision.alpha = a;
        }
    }
}

/// The wave speed of the gravity-wave limit (m/s): given, or from the initial condition
/// (module doc).
pub(super) fn wave_speed(
    c: &Ctx,
    s: &SolverOverrides,
    initial: &Initial,
    fluid: &[Region],
    g: Real,
) -> R<Real> {
    Ok(match s.wave_speed {
        Some(v) => c.non_negative("solver.wave_speed", v, "wave speed in m/s")?,
        None => match *initial {
            Initial::Solitary { wave, .. } => wave.celerity(),
            Initial::StillWater { level, .. } => {
                let bottom = fluid
                    .iter()
                    .map(|r| r.bbox().0.y)
                    .fold(Real::INFINITY, Real::min);
                (g * (level - bottom).max(0.0)).sqrt()
            }
        },
    })
}

/// `[solver.closure]`: the closure kind and the constants that apply to it.
pub(super) fn closure_spec(c: &Ctx, cl: &ClosureSection) -> R<ClosureSpec> {
    let path = "solver.closure";
    let mut spec = ClosureSpec::from_slug(cl.kind.value())
        .or_else(|e| c.err(format!("{path}.kind"), e.to_string()))?;
    let set = [
        ("nu_t", cl.nu_t.is_some()),
        ("kappa", cl.kappa.is_some()),
        ("shear_velocity", cl.shear_velocity.is_some()),
        ("c_mu", cl.c_mu.is_some()),
        ("sigma_k", cl.sigma_k.is_some()),
        ("sigma_eps", cl.sigma_eps.is_some()),
        ("c1", cl.c1.is_some()),
        ("c2", cl.c2.is_some()),
        ("k0", cl.k0.is_some()),
        ("nu_t0", cl.nu_t0.is_some()),
        ("limiter", cl.limiter.is_some()),
    ];
    match &mut spec {
        ClosureSpec::None => c.only(path, "none", &set, &[])?,
        ClosureSpec::ConstantEddy { nu_t } => {
            c.only(path, "constant", &set, &["nu_t"])?;
            if let Some(v) = cl.nu_t {
                *nu_t = c.non_negative(&format!("{path}.nu_t"), v, "eddy viscosity in m^2/s")?;
            }
        }
        ClosureSpec::MixingLength {
            kappa,
            shear_velocity,
        } => {
            c.only(path, "mixing-length", &set, &["kappa", "shear_velocity"])?;
            if let Some(v) = cl.kappa {
                *kappa = c.positive(&format!("{path}.kappa"), v, "von Karman constant")?;
            }
            if let Some(v) = cl.shear_velocity {
                *shear_velocity = v.value();
            }
        }
        ClosureSpec::KEpsilon {
            c_mu,
            sigma_k,
            sigma_eps,
            c1,
            c2,
            k0,
            nu_t0,
            limiter,
        } => {
            c.only(
                path,
                "k-epsilon",
                &set,
                &[
                    "c_mu",
                    "sigma_k",
                    "sigma_eps",
                    "c1",
                    "c2",
                    "k0",
                    "nu_t0",
                    "limiter",
                ],
            )?;
            for (name, src, dst) in [
                ("c_mu", cl.c_mu, c_mu),
                ("sigma_k", cl.sigma_k, sigma_k),
                ("sigma_eps", cl.sigma_eps, sigma_eps),
                ("c1", cl.c1, c1),
                ("c2", cl.c2, c2),
                ("k0", cl.k0, k0),
                ("nu_t0", cl.nu_t0, nu_t0),
            ] {
                if let Some(v) = src {
                    *dst = c.positive(&format!("{path}.{name}"), v, "constant")?;
                }
            }
            if let Some(v) = cl.limiter {
                *limiter = v;
            }
        }
    }
    if let Err(e) = spec.validate() {
        return c.err(path, e.to_string());
    }
    Ok(spec)
}
