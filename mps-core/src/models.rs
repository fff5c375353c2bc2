//! The model families of the projection step, each one type that decides its own behaviour
//! (house rule 3), chosen from [`SolverParams`] in one place, [`StepModels::select`]:
//!
//! * [`SurfaceTest`]: the free-surface test, Eq. 28 and its sub-checks (`crate::free_surface`);
//! * [`WallTreatment`]: how wall and dummy particles enter the PPE (hydrostatic dummies, the
//!   Neumann coupling of surface walls; `crate::ppe` module header), the pressure gradient
//!   (ghost pressures, Adami, Hu & Adams 2012; `crate::boundary`) and the viscous term
//!   (mirrored wall velocity, Morris, Fox & Zhu 1997; [`WallViscosity`]);
//! * [`PressureGradient`]: Eq. 6 and its variants ([`GradientForm`]), optionally with the
//!   corrective matrix of Khayyer & Gotoh (2011);
//! * [`SourceDensity`]: the number densities the PPE source reads, with the weight of
//!   [`DensityKernel`] (Eq. 4 or Wendland C2);
//! * the stabilisers: collision ([`CollisionParams`], `crate::collision`) and shifting
//!   ([`ShiftingSpec`], `crate::shifting`), each with an explicit `None`.
//!
//! The turbulence closure is a family too; it keeps its own builder
//! ([`crate::turbulence::ClosureSpec::build`]) because it carries per-particle state.
//! [`StepModels`] is rebuilt from the parameters at every step (the values are a handful of
//! words), so a change of `Simulation::params` between steps takes effect as it always did.

use crate::boundary::{clip_dummy_like_pressure, extrapolate_dummy_pressure};
use crate::collision::CollisionParams;
use crate::free_surface::SurfaceTest;
use crate::grid::Neighbours;
use crate::math::{Real, Vec2};
use crate::operators::{
    corrected_pressure_gradient_into, min_pressure_into, number_density_into,
    number_density_pair_into, pressure_gradient_ext_into, GradientForm, WallViscosity,
};
use crate::params::SolverParams;
use crate::particles::ParticleKind;
use crate::ppe::{DensityKernel, WallSurface};
use crate::shifting::ShiftingSpec;
use crate::weight::{LatticeSums, Reference, WendlandC2};

/// The model of every family the step calls, selected from the parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepModels {
    /// Free-surface test (Eq. 28 and its sub-checks).
    pub surface: SurfaceTest,
    /// Wall and dummy particles in the PPE, the gradient and the viscous term.
    pub walls: WallTreatment,
    /// Pressure-gradient model of the correction (Eqs. 6, 25).
    pub gradient: PressureGradient,
    /// Weight of the number density in the PPE source's density terms.
    pub source_density: DensityKernel,
    /// Collision model (stabiliser after the predictor).
    pub collision: CollisionParams,
    /// Particle shifting (stabiliser after the correction).
    pub shifting: ShiftingSpec,
}

impl StepModels {
    /// The one place where parameter fields become models.
    pub fn select(p: &SolverParams) -> Self {
        Self {
            surface: SurfaceTest {
                beta: p.beta,
                count_ratio: p.surface_count_ratio,
                npcd: p.surface_npcd,
            },
            walls: WallTreatment {
                surface: p.ppe.wall_surface,
                hydrostatic_dummies: p.ppe.dummy_hydrostatic,
                ghost_clip: p.ghost_clip,
                viscosity: p.wall_viscosity,
            },
            gradient: PressureGradient {
                form: p.gradient,
                corrective: p.corrective_gradient,
                with_dummies: p.gradient_dummies,
            },
            source_density: p.ppe.density_kernel,
            collision: p.collision,
            shifting: p.shifting,
        }
    }
}

/// Wall treatment: which solid particles the PPE couples hydrostatically, how their pressure
/// is continued from the fluid for the gradient, and which velocity they show the viscous
/// term. Whether dummies are neighbours of the gradient is [`PressureGradient::with_dummies`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WallTreatment {
    /// Wall particles on the free-surface test: Dirichlet P = 0 or dummy-like Neumann
    /// (`PpeParams::wall_surface`).
    pub surface: WallSurface,
    /// Dummies coupled hydrostatically in the PPE (`PpeParams::dummy_hydrostatic`).
    pub hydrostatic_dummies: bool,
    /// Ghost pressures clipped at 0 before the gradient reads them
    /// (`SolverParams::ghost_clip`).
    pub ghost_clip: bool,
    /// Velocity the solid particles show the viscous term (`SolverParams::wall_viscosity`).
    pub viscosity: WallViscosity,
}

impl WallTreatment {
    /// The velocity the PPE source reads: `u*` of the predictor. With hydrostatic dummies the
    /// wall's Neumann condition for gravity is imposed by the dummies, so the source must see
    /// `u*` without its gravity increment `dt g`, or gravity would be counted twice at the
    /// walls (in the interior the uniform `g dt` has no divergence anyway).
    pub fn source_velocity_into(
        &self,
        kind: &[ParticleKind],
        vel: &[Vec2],
        dt: Real,
        gravity: Vec2,
        out: &mut [Vec2],
    ) {
        out.copy_from_slice(vel);
        if self.hydrostatic_dummies {
            for (u, &k) in out.iter_mut().zip(kind) {
                if k == ParticleKind::Fluid {
                    *u -= dt * gravity;
                }
            }
        }
    }

    /// Pressure of the dummies and dummy-like walls by hydrostatic extrapolation from the
    /// fluid (`crate::boundary`), clipped at 0 or kept as ghost values (`ghost_clip`).
    #[allow(clippy::too_many_arguments)]
    pub fn ghost_pressures(
        &self,
        nb: &Neighbours,
        kind: &[ParticleKind],
        surface: &[bool],
        accel: &[Vec2],
        rho: Real,
        gravity: Vec2,
        re: Real,
        pressure: &mut [Real],
        scratch: &mut [Real],
    ) {
        extrapolate_dummy_pressure(
            nb,
            kind,
            surface,
            self.surface,
            accel,
            rho,
            gravity,
            re,
            self.ghost_clip,
            pressure,
            scratch,
        );
    }

    /// After the gradient has read the ghost values: the stored pressures of dummies and
    /// dummy-like walls become physical (clipped at 0; already so with `ghost_clip`).
    pub fn physical_pressures(
        &self,
        kind: &[ParticleKind],
        surface: &[bool],
        pressure: &mut [Real],
    ) {
        if !self.ghost_clip {
            clip_dummy_like_pressure(kind, surface, self.surface, pressure);
        }
    }
}

/// Pressure gradient of the correction step: Eq. 6 in the form `form`, over dummies or not,
/// optionally multiplied by the corrective matrix (Khayyer & Gotoh 2011).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PressureGradient {
    /// The pair term (`SolverParams::gradient`).
    pub form: GradientForm,
    /// Apply the corrective matrix (`SolverParams::corrective_gradient`).
    pub corrective: bool,
    /// Sum over dummy particles too (`SolverParams::gradient_dummies`).
    pub with_dummies: bool,
}

/// Buffers of [`PressureGradient::gradient_into`] (resized, reused).
#[derive(Default)]
pub struct GradientScratch {
    p_hat: Vec<Real>,
}

impl PressureGradient {
    /// `<grad P>_i` of every fluid particle (zero for solids) into `out`.
    pub fn gradient_into(
        &self,
        nb: &Neighbours,
        kind: &[ParticleKind],
        pressure: &[Real],
        reference: &Reference,
        scratch: &mut GradientScratch,
        out: &mut [Vec2],
    ) {
        let np = kind.len();
        let (re_g, n0_g) = (reference.gradient.re, reference.gradient.n0);
        scratch.p_hat.resize(np, 0.0);
        // P^ (Eq. 7) is read only by the shifted brackets.
        if self.form != GradientForm::Difference {
            min_pressure_into(nb, kind, pressure, re_g, &mut scratch.p_hat);
        }
        let gradient = if self.corrective {
            corrected_pressure_gradient_into
        } else {
            pressure_gradient_ext_into
        };
        gradient(
            nb,
            kind,
            pressure,
            &scratch.p_hat,
            re_g,
            n0_g,
            self.form,
            self.with_dummies,
            out,
        );
    }
}

/// The number densities the PPE source reads at the start of the step (`n^k`, ECS term) and
/// at `r*` (`n*`), with the weight of its [`DensityKernel`]. With [`DensityKernel::Standard`]
/// they are the Eq. 4 densities of the step; with [`DensityKernel::WendlandC2`] they are
/// summed in the same pass over the pairs and rescaled to the units of the Eq. 4 `n0`
/// (`n_C2 n0 / n0_C2`), so the source formulas read them unchanged.
#[derive(Default)]
pub struct SourceDensity {
    start: Vec<Real>,
    star: Vec<Real>,
    /// Lattice `n0` of the C2 weight (computed once, at the first step that needs it).
    n0_c2: Option<Real>,
}

impl SourceDensity {
    /// Eq. 4 number density at the start of the step into `n`, and the source's own.
    pub fn at_start(
        &mut self,
        kernel: DensityKernel,
        nb: &Neighbours,
        reference: &Reference,
        n: &mut [Real],
    ) {
        Self::densities(kernel, nb, reference, &mut self.n0_c2, n, &mut self.start);
    }

    /// Eq. 4 number density at `r*` into `n`, and the source's own.
    pub fn at_predicted(
        &mut self,
        kernel: DensityKernel,
        nb: &Neighbours,
        reference: &Reference,
        n: &mut [Real],
    ) {
        Self::densities(kernel, nb, reference, &mut self.n0_c2, n, &mut self.star);
    }

    /// The source's `n^k`, given the step's Eq. 4 `n^k`.
    pub fn start<'a>(&'a self, kernel: DensityKernel, eq4: &'a [Real]) -> &'a [Real] {
        match kernel {
            DensityKernel::Standard => eq4,
            DensityKernel::WendlandC2 => &self.start,
        }
    }

    /// The source's `n*`, given the step's Eq. 4 `n*`.
    pub fn star<'a>(&'a self, kernel: DensityKernel, eq4: &'a [Real]) -> &'a [Real] {
        match kernel {
            DensityKernel::Standard => eq4,
            DensityKernel::WendlandC2 => &self.star,
        }
    }

    fn densities(
        kernel: DensityKernel,
        nb: &Neighbours,
        reference: &Reference,
        n0_c2: &mut Option<Real>,
        n: &mut [Real],
        own: &mut Vec<Real>,
    ) {
        let re = reference.number_density.re;
        match kernel {
            DensityKernel::Standard => number_density_into(nb, re, n),
            DensityKernel::WendlandC2 => {
                own.resize(n.len(), 0.0);
                number_density_pair_into::<WendlandC2>(nb, re, n, own);
                let l0 = reference.l0;
                let n0w = *n0_c2
                    .get_or_insert_with(|| LatticeSums::from_lattice::<WendlandC2>(l0, re).n0);
                let scale = reference.number_density.n0 / n0w;
                for v in own.iter_mut() {
                    *v *= scale;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::weight::{Radii, Standard};

    /// A 15 x 15 fluid lattice of spacing `l0`, positions jittered by up to `jitter l0 / 2`
    /// (fixed LCG), and its neighbour list at the Laplacian radius.
    fn block(jitter: Real) -> (Vec<Vec2>, Vec<ParticleKind>, Neighbours, Reference) {
        let l0 = 0.01;
        let mut g = crate::math::Lcg(17);
        let mut rnd = || g.next_f64() - 0.5;
        let mut pos = Vec::new();
        for j in 0..15 {
            for i in 0..15 {
                pos.push(Vec2::new(
                    (i as Real + jitter * rnd()) * l0,
                    (j as Real + jitter * rnd()) * l0,
                ));
            }
        }
        let kind = vec![ParticleKind::Fluid; pos.len()];
        let r = Reference::from_lattice::<Standard>(l0, &Radii::default());
        let mut nb = Neighbours::new(r.laplacian.re, 0.0);
        nb.rebuild(&pos);
        (pos, kind, nb, r)
    }

    #[test]
    fn the_variants_select_their_models() {
        let mut p = SolverParams::default();
        crate::params::OperatorVariant::Standard.apply(&mut p);
        let m = StepModels::select(&p);
        assert_eq!(m.gradient.form, GradientForm::Standard);
        assert_eq!(m.walls.surface, WallSurface::Dirichlet);
        assert!(m.walls.ghost_clip && m.walls.hydrostatic_dummies);
        assert_eq!(m.source_density, DensityKernel::Standard);
        assert_eq!(m.shifting, ShiftingSpec::None);
        crate::params::OperatorVariant::HigherOrder.apply(&mut p);
        let m = StepModels::select(&p);
        assert_eq!(m.gradient.form, GradientForm::Difference);
        assert!(m.gradient.corrective);
        assert_eq!(m.walls.surface, WallSurface::Neumann);
        assert!(!m.walls.ghost_clip);
        assert_eq!(m.source_density, DensityKernel::WendlandC2);
        assert!(matches!(m.shifting, ShiftingSpec::Fickian { .. }));
    }

    #[test]
    fn source_density_standard_is_the_eq4_density_and_c2_is_n0_on_the_lattice() {
        let (pos, _, nb, r) = block(0.0);
        let np = pos.len();
        let mut eq4 = vec![0.0; np];
        number_density_into(&nb, r.number_density.re, &mut eq4);
        let mut sd = SourceDensity::default();
        let mut n = vec![0.0; np];
        sd.at_start(DensityKernel::Standard, &nb, &r, &mut n);
        assert_eq!(n, eq4);
        assert!(std::ptr::eq(sd.start(DensityKernel::Standard, &n), &n[..]));
        sd.at_predicted(DensityKernel::WendlandC2, &nb, &r, &mut n);
        assert_eq!(
            n, eq4,
            "the Eq. 4 density is the same whatever the source's kernel"
        );
        // An interior particle of the exact lattice has the full lattice sum, so the C2
        // density rescaled to Eq. 4 units is the Eq. 4 n0 (up to summation round-off).
        let centre = 7 * 15 + 7;
        let c2 = sd.star(DensityKernel::WendlandC2, &n)[centre];
        let n0 = r.number_density.n0;
        assert!((c2 - n0).abs() <= 1e-12 * n0, "{c2} vs {n0}");
        assert!((eq4[centre] - n0).abs() <= 1e-12 * n0);
    }

    #[test]
    fn corrected_difference_gradient_is_exact_for_a_linear_pressure() {
        // The corrective matrix makes the difference gradient first-order consistent on any
        // neighbourhood (Khayyer & Gotoh 2011), also next to the block's edges; the uncorrected
        // form is exact only inside the lattice. 1e-9 relative: round-off of the 2 x 2 inverse
        // and of sums of ~12 terms of size b l0.
        let (pos, kind, nb, r) = block(0.2);
        let b = Vec2::new(3.0e3, -9.81e3);
        let pressure: Vec<Real> = pos.iter().map(|x| 5.0e3 + b.dot(x)).collect();
        let model = PressureGradient {
            form: GradientForm::Difference,
            corrective: true,
            with_dummies: true,
        };
        let mut scratch = GradientScratch::default();
        let mut g = vec![Vec2::zeros(); pos.len()];
        model.gradient_into(&nb, &kind, &pressure, &r, &mut scratch, &mut g);
        for (i, gi) in g.iter().enumerate() {
            assert!((gi - b).norm() <= 1e-9 * b.norm(), "particle {i}: {gi:?}");
        }
        let plain = PressureGradient {
            corrective: false,
            ..model
        };
        plain.gradient_into(&nb, &kind, &pressure, &r, &mut scratch, &mut g);
        let corner_error = (g[0] - b).norm() / b.norm();
        assert!(
            corner_error > 0.1,
            "the corner lacks neighbours: {corner_error}"
        );
    }

    #[test]
    fn hydrostatic_walls_take_gravity_out_of_the_source_velocity() {
        let kind = [ParticleKind::Fluid, ParticleKind::Wall, ParticleKind::Dummy];
        let vel = [Vec2::new(1.0, 2.0); 3];
        let g = Vec2::new(0.0, -9.81);
        let mut out = [Vec2::zeros(); 3];
        let mut walls = StepModels::select(&SolverParams::default()).walls;
        walls.source_velocity_into(&kind, &vel, 0.01, g, &mut out);
        assert_eq!(out[0], vel[0] - 0.01 * g);
        assert_eq!(&out[1..], &vel[1..]);
        walls.hydrostatic_dummies = false;
        walls.source_velocity_into(&kind, &vel, 0.01, g, &mut out);
        assert_eq!(out, vel);
    }
}
