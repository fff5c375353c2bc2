//! The `[physics]` and `[solver]` tables: the solver parameters of the case.
//!
//! `[physics]` sets the density, the kinematic viscosity and gravity `[0, -g]` (the initial
//! conditions are hydrostatic in y). `[solver]` applies the operator variant's preset
//! (`OperatorVariant::apply`), then the file's overrides: the PPE source term, its density
//! kernel, the ghost-pressure clip and Fickian shifting (also kept apart, so
//! `Case::adjust_params` applies them over a CLI variant), the linear solver, the wall
//! viscosity, the turbulence closure and its constants, the Courant number and largest time
//! step, the collision model, the free-surface detection (Eq. 28, threshold `beta` on the
//! particle number density, and its two sub-checks of numerics guide 1.7: the neighbour
//! count ratio and the neighbour-centroid deviation), the end time and the output interval.
//!
//! The wave speed of the gravity-wave time-step limit is `solver.wave_speed`, else the
//! celerity of the solitary wave (`sqrt(g (h + H))`), else the shallow-water speed
//! `sqrt(g d)` of the still-water depth `d` (level minus the lowest fluid bottom).

use super::ctx::{Ctx, R};
use super::fluid::{Initial, Region};
use crate::casefile::schema::*;
use mps_core::linalg::LinearSolverKind;
use mps_core::math::Real;
use mps_core::operators::WallViscosity;
use mps_core::ppe::{DensityKernel, SourceTerm};
use mps_core::turbulence::ShearVelocity;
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

/// Settings that override the operator variant's, if the file sets them.
pub(super) struct PpeOverrides {
    /// Source term.
    pub source: Option<SourceTerm>,
    /// Density kernel of the source.
    pub density_kernel: Option<DensityKernel>,
    /// Ghost-pressure clip.
    pub ghost_clip: Option<bool>,
    /// Shifting.
    pub shifting: Option<mps_core::shifting::ShiftingSpec>,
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

/// `[solver]`: the variant's preset and the file's overrides into `params`.
pub(super) fn solver(c: &Ctx, s: &SolverSection, params: &mut SolverParams) -> R<SolverTable> {
    let variant = match &s.variant {
        None => OperatorVariant::default(),
        Some(v) => OperatorVariant::from_slug(v).or_else(|_| {
            c.err(
                "solver.variant",
                format!("expected \"standard\" or \"higher-order\", got \"{v}\""),
            )
        })?,
    };
    variant.apply(params);
    let ppe = ppe_overrides(c, s, params)?;
    if let Some(k) = &s.ppe_solver {
        params.ppe.solver.kind = match LinearSolverKind::from_slug(k) {
            Some(kind) => kind,
            None => {
                let names = LinearSolverKind::ALL.map(|k| format!("\"{}\"", k.slug()));
                return c.err(
                    "solver.ppe_solver",
                    format!("expected one of {}, got \"{k}\"", names.join(", ")),
                );
            }
        };
    }
    if let Some(w) = &s.wall_viscosity {
        params.wall_viscosity = match w.as_str() {
            "mirror" => WallViscosity::MIRROR,
            "plain" => WallViscosity::Plain,
            o => {
                return c.err(
                    "solver.wall_viscosity",
                    format!("expected \"mirror\" or \"plain\", got \"{o}\""),
                )
            }
        };
    }
    let closure = match &s.closure {
        None => ClosureSpec::None,
        Some(cl) => closure_spec(c, cl)?,
    };
    params.closure = closure;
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
    if let Some(m) = &s.collision {
        params.collision.model = match mps_core::collision::CollisionModel::from_slug(m) {
            Some(model) => model,
            None => {
                let names = mps_core::collision::CollisionModel::SLUGS.map(|k| format!("\"{k}\""));
                return c.err(
                    "solver.collision",
                    format!("expected one of {}, got \"{m}\"", names.join(", ")),
                );
            }
        };
    }
    // Free-surface detection (Eq. 28 and its two sub-checks, numerics guide 1.7).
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
                    format!("expected a fraction of the lattice neighbour count in [0, 1] (0 = off), got {r}"),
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
    let end_time = c.positive("solver.end_time", s.end_time, "end time in s")?;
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

/// The PPE source term (`solver.source`, `source_gamma`, `source_ecs`), its density kernel,
/// the ghost-pressure clip and shifting: into `params` and returned.
fn ppe_overrides(c: &Ctx, s: &SolverSection, params: &mut SolverParams) -> R<PpeOverrides> {
    let source_name = s.source.as_deref().unwrap_or("variant");
    if let Some(gm) = s.source_gamma {
        if !(gm.is_finite() && (0.0..=1.0).contains(&gm)) {
            return c.err(
                "solver.source_gamma",
                format!("expected a weight 0 <= gamma <= 1, got {gm}"),
            );
        }
        if source_name == "variant" {
            return c.err(
                "solver.source_gamma",
                "does not apply to source = \"variant\" (set solver.source too)",
            );
        }
    }
    if s.source_ecs.is_some() && source_name != "higher-order" {
        return c.err(
            "solver.source_ecs",
            "applies only to source = \"higher-order\"",
        );
    }
    let source = match source_name {
        "variant" => None,
        "number-density" => Some(SourceTerm::NumberDensity {
            gamma: s.source_gamma.unwrap_or(0.2),
        }),
        "mixed" => Some(SourceTerm::Mixed {
            gamma: s.source_gamma.unwrap_or(0.01),
        }),
        "higher-order" => Some(SourceTerm::HigherOrder {
            gamma: s.source_gamma.unwrap_or(0.01),
            ecs: s.source_ecs.unwrap_or(true),
        }),
        o => {
            return c.err(
                "solver.source",
                format!(
                    "expected one of \"variant\", \"number-density\", \"mixed\", \
                         \"higher-order\", got \"{o}\""
                ),
            )
        }
    };
    if let Some(src) = source {
        params.ppe.source = src;
    }
    let density_kernel = match s.density_kernel.as_deref() {
        None | Some("variant") => None,
        Some(k) => match DensityKernel::from_slug(k) {
            Some(k) => Some(k),
            None => {
                let names = DensityKernel::ALL.map(|k| format!("\"{}\"", k.slug()));
                return c.err(
                    "solver.density_kernel",
                    format!(
                        "expected one of \"variant\", {}, got \"{k}\"",
                        names.join(", ")
                    ),
                );
            }
        },
    };
    if let Some(k) = density_kernel {
        params.ppe.density_kernel = k;
    }
    let ghost_clip = s.ghost_clip;
    if let Some(g) = ghost_clip {
        params.ghost_clip = g;
    }
    let shifting = match s.shifting {
        None => None,
        Some(a) => {
            let a = c.non_negative("solver.shifting", a, "Fickian coefficient A (0 = off)")?;
            Some(mps_core::shifting::ShiftingSpec::fickian(a))
        }
    };
    if let Some(sh) = shifting {
        params.shifting = sh;
    }
    Ok(PpeOverrides {
        source,
        density_kernel,
        ghost_clip,
        shifting,
    })
}

/// The wave speed of the gravity-wave limit (m/s): given, or from the initial condition
/// (module doc).
pub(super) fn wave_speed(
    c: &Ctx,
    s: &SolverSection,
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
fn closure_spec(c: &Ctx, cl: &ClosureSection) -> R<ClosureSpec> {
    let path = "solver.closure";
    let mut spec = ClosureSpec::from_slug(&cl.kind).or_else(|_| {
        c.err(
            format!("{path}.kind"),
            format!(
                "expected one of {}, got \"{}\"",
                ClosureSpec::NAMES
                    .iter()
                    .map(|n| format!("\"{n}\""))
                    .collect::<Vec<_>>()
                    .join(", "),
                cl.kind
            ),
        )
    })?;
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
            if let Some(v) = &cl.shear_velocity {
                *shear_velocity = match v.as_str() {
                    "local" => ShearVelocity::Local,
                    "bed-log-law" => ShearVelocity::BedLogLaw,
                    o => {
                        return c.err(
                            format!("{path}.shear_velocity"),
                            format!("expected \"local\" or \"bed-log-law\", got \"{o}\""),
                        )
                    }
                };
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
