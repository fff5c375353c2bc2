//! Solver parameters: [`SolverParams`] (every setting of a run, with unit and paper symbol)
//! and the two operator sets of the paper's section 5.1 ([`OperatorVariant`]), which set the
//! model families of [`crate::models`] as a preset.
//!
//! The step reads its model choices from these plain fields through
//! [`crate::models::StepModels::select`], the one place where a field becomes a model.

use crate::clock::TimeControl;
use crate::collision::CollisionParams;
use crate::error::MpsError;
use crate::math::{Real, Vec2};
use crate::operators::{GradientForm, WallViscosity};
use crate::ppe::{DensityKernel, LaplacianForm, PpeParams, SourceTerm, WallSurface};
use crate::shifting::ShiftingSpec;
use crate::turbulence::ClosureSpec;
use crate::weight::Radii;

/// The two operator sets the paper compares (section 5.1).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum OperatorVariant {
    /// Koshizuka & Oka (1996) / Koshizuka et al. (1998): standard gradient, Laplacian and
    /// number-density source (gamma = 0.2, textbook value).
    Standard,
    /// Khayyer & Gotoh: HL Laplacian (2010, normalised), HS source (2009) with ECS (2011)
    /// and a small number-density term, corrective-matrix gradient (2011) in difference
    /// form; walls on the surface test coupled as Neumann walls, virtual P = 0 neighbours
    /// for the rows under the surface, collision at 0.9 l0 and Fickian shifting (Lind et
    /// al. 2012). See [`OperatorVariant::apply`] and the README's deviations.
    #[default]
    HigherOrder,
}

impl OperatorVariant {
    /// CLI/report slug.
    pub fn slug(self) -> &'static str {
        match self {
            OperatorVariant::Standard => "standard",
            OperatorVariant::HigherOrder => "higher-order",
        }
    }

    /// Parses a slug.
    pub fn from_slug(s: &str) -> Result<Self, MpsError> {
        match s {
            "standard" => Ok(OperatorVariant::Standard),
            "higher-order" => Ok(OperatorVariant::HigherOrder),
            o => Err(MpsError::InvalidParams(format!(
                "unknown operator variant '{o}' (expected standard or higher-order)"
            ))),
        }
    }

    /// Sets the gradient, Laplacian and source term of `p` to this variant.
    pub fn apply(self, p: &mut SolverParams) {
        match self {
            OperatorVariant::Standard => {
                p.gradient = GradientForm::Standard;
                p.ppe.laplacian = LaplacianForm::Standard;
                p.ppe.source = SourceTerm::NumberDensity { gamma: 0.2 };
                p.ppe.density_kernel = DensityKernel::Standard;
                p.ppe.dummy_hydrostatic = true;
                p.ppe.wall_surface = WallSurface::Dirichlet;
                p.ppe.surface_virtual = false;
                p.ghost_clip = true;
                p.collision.alpha = 0.5;
                p.shifting = ShiftingSpec::None;
            }
            OperatorVariant::HigherOrder => {
                // Measured in the still-water tank (numerics notes in the README): the P^
                // shift of the Eq. 6 / CMPS brackets pushes the rows next to the surface
                // outward, so the gradient is the plain difference with the corrective
                // matrix (exact for linear fields on any neighbourhood). The difference form
                // lacks the P^ repulsion and needs another stabiliser: the collision distance
                // 0.9 l0 (PolyMPS range 0.7-0.9, TinyMPS 0.85) and light Fickian shifting.
                p.gradient = GradientForm::Difference;
                p.ppe.laplacian = LaplacianForm::HigherOrder;
                p.ppe.source = SourceTerm::default();
                // The density-invariance term reads n with the Wendland C2 weight: with
                // Eq. 4 it stays ~1% off in the landslide's water area at every resolution
                // (a bias that does not shrink with l0), with C2 it is 0.2-0.6%
                // (docs/still-water.md).
                p.ppe.density_kernel = DensityKernel::WendlandC2;
                p.ppe.dummy_hydrostatic = true;
                p.ppe.wall_surface = WallSurface::Neumann;
                p.ppe.surface_virtual = true;
                // Unclipped ghost pressures on dry walls (crate::boundary): the clip pushed
                // the contact-line particles off the side walls.
                p.ghost_clip = false;
                p.collision.alpha = 0.9;
                // A = 0.005 (was 0.02): with the unclipped ghost pressures the still tank
                // stays at rest to 2 s; stronger shifting starts a growing disorder earlier
                // (onset 0.5 s at A = 0.05, 1.0 s at 0.02, 1.9 s at 0.01), none at all
                // starts it at 0.4 s (docs/still-water.md, "Shifting strength").
                p.shifting = ShiftingSpec::fickian(0.005);
            }
        }
    }
}

/// Every solver parameter (house rule 6: plain fields, `Default`, units and symbols).
#[derive(Clone, Debug)]
pub struct SolverParams {
    /// Initial particle spacing `l0` (m).
    pub l0: Real,
    /// Fluid density `rho` (kg/m^3).
    pub rho: Real,
    /// Molecular kinematic viscosity `nu` (m^2/s); water at 20 C.
    pub nu: Real,
    /// Gravity `g` (m/s^2).
    pub gravity: Vec2,
    /// Effective radii as multiples of `l0`.
    pub radii: Radii,
    /// Free-surface threshold `beta` of Eq. 28.
    pub beta: Real,
    /// Neighbour-count surface criterion: also flag particles with fewer than this fraction
    /// of the lattice neighbour count `N0` (`None` = Eq. 28 alone).
    pub surface_count_ratio: Option<Real>,
    /// Neighbour-particle centroid deviation sub-check (Tsukamoto et al. 2016; numerics guide
    /// 1.7): a particle flagged by Eq. 28 (and not cleared by the count check) is interior
    /// when its centroid deviation is below this fraction of `l0` (`None` = off; PolyMPS 0.2).
    pub surface_npcd: Option<Real>,
    /// Pressure-gradient model.
    pub gradient: GradientForm,
    /// Apply the corrective matrix (Khayyer & Gotoh 2011) to the pressure gradient, making
    /// it first-order consistent at the free surface and next to walls.
    pub corrective_gradient: bool,
    /// Include dummy particles (hydrostatically extrapolated pressure) in the gradient.
    pub gradient_dummies: bool,
    /// Clip the extrapolated wall and dummy pressures at 0 before the pressure gradient reads
    /// them (PolyMPS; the standard variant). `false` (the higher-order variant) keeps the linear continuation of the fluid's
    /// pressure there (Adami, Hu & Adams 2012), negative on dry walls above the water line,
    /// which keeps the corrected gradient exact for hydrostatics at the contact line
    /// (`crate::boundary`); stored pressures are clipped after the gradient either way.
    pub ghost_clip: bool,
    /// Wall treatment of the viscous term (plain solid velocities or the mirrored wall
    /// velocity of Morris et al. 1997, which needs the wall surface of the solid particles).
    pub wall_viscosity: WallViscosity,
    /// Pressure Poisson equation.
    pub ppe: PpeParams,
    /// Collision model.
    pub collision: CollisionParams,
    /// Particle shifting after the correction (not in the paper; `shifting`).
    pub shifting: ShiftingSpec,
    /// Time-step control.
    pub time: TimeControl,
    /// Turbulence closure.
    pub closure: ClosureSpec,
    /// Verlet skin of the neighbour list as a multiple of `l0`.
    pub skin: Real,
    /// Lower-left corner of the domain (m); what happens to a fluid particle that leaves it
    /// is [`SolverParams::domain_exit`] (outside at the start is always an error).
    pub domain_min: Vec2,
    /// Upper-right corner of the domain (m).
    pub domain_max: Vec2,
    /// What a fluid particle leaving the domain during the run does: removed and counted
    /// (default) or the end of the run.
    pub domain_exit: DomainExit,
}

/// What happens to a fluid particle that leaves the domain during a run (a splash droplet
/// thrown over a wall, or a leak).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum DomainExit {
    /// The particle is removed at the end of the step that took it out, and counted
    /// ([`crate::domain::Escapes`]): the fluid mass shrinks by one particle's share, and the
    /// count is reported.
    #[default]
    Remove,
    /// The run stops with [`MpsError::ParticleEscaped`].
    Stop,
}

impl Default for SolverParams {
    fn default() -> Self {
        let mut p = Self {
            l0: 0.01,
            rho: 1000.0,
            nu: 1.0e-6,
            gravity: Vec2::new(0.0, -9.81),
            radii: Radii::default(),
            beta: 0.97,
            surface_count_ratio: Some(0.85),
            surface_npcd: Some(0.2),
            gradient: GradientForm::PaperEq6,
            corrective_gradient: true,
            gradient_dummies: true,
            ghost_clip: true,
            wall_viscosity: WallViscosity::MIRROR,
            ppe: PpeParams::default(),
            collision: CollisionParams::default(),
            shifting: ShiftingSpec::None,
            time: TimeControl::default(),
            closure: ClosureSpec::None,
            skin: 0.3,
            domain_min: Vec2::new(-1e3, -1e3),
            domain_max: Vec2::new(1e3, 1e3),
            domain_exit: DomainExit::Remove,
        };
        OperatorVariant::HigherOrder.apply(&mut p);
        p
    }
}

impl SolverParams {
    /// Checks every parameter; the error names the field.
    pub fn validate(&self) -> Result<(), MpsError> {
        let bad = |f: &str, v: Real, want: &str| {
            Err(MpsError::InvalidParams(format!(
                "{f} = {v} is invalid: expected {want}"
            )))
        };
        if !(self.l0.is_finite() && self.l0 > 0.0) {
            return bad("l0", self.l0, "a positive spacing in m");
        }
        if !(self.rho.is_finite() && self.rho > 0.0) {
            return bad("rho", self.rho, "a positive density in kg/m^3");
        }
        if !(self.nu.is_finite() && self.nu >= 0.0) {
            return bad("nu", self.nu, ">= 0 m^2/s");
        }
        for (f, v) in [
            ("radii.number_density", self.radii.number_density),
            ("radii.gradient", self.radii.gradient),
            ("radii.laplacian", self.radii.laplacian),
        ] {
            if !(v.is_finite() && v > 1.0) {
                return bad(f, v, "a multiple of l0 greater than 1");
            }
        }
        if !(self.beta > 0.0 && self.beta < 1.0) {
            return bad("beta", self.beta, "0 < beta < 1");
        }
        if !(self.time.dt_max > 0.0 && self.time.dt_max.is_finite()) {
            return bad("time.dt_max", self.time.dt_max, "a positive time in s");
        }
        if !(self.time.courant > 0.0 && self.time.courant <= 1.0) {
            return bad("time.courant", self.time.courant, "0 < Cr <= 1");
        }
        if !(self.time.diffusion_number > 0.0) {
            return bad("time.diffusion_number", self.time.diffusion_number, "> 0");
        }
        if !(self.skin >= 0.0 && self.skin < 2.0) {
            return bad("skin", self.skin, "0 <= skin < 2 (multiple of l0)");
        }
        if let WallViscosity::Mirror { min_distance } = self.wall_viscosity {
            if !(min_distance.is_finite() && min_distance > 0.0) {
                return bad(
                    "wall_viscosity.min_distance",
                    min_distance,
                    "a positive multiple of l0",
                );
            }
        }
        if !(self.collision.alpha >= 0.0 && self.collision.alpha < 1.0) {
            return bad("collision.alpha", self.collision.alpha, "0 <= alpha_c < 1");
        }
        if !(self.ppe.solver.rel_tol > 0.0 && self.ppe.solver.rel_tol < 1.0) {
            return bad("ppe.solver.rel_tol", self.ppe.solver.rel_tol, "0 < tol < 1");
        }
        self.closure.validate()
    }
}
