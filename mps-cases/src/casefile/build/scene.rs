//! The particles of a case file at a resolution: walls, fluid, initial pressure, bodies.
//!
//! The solids behind the walls come first (`walls`), then the fluid, then the bodies
//! (`bodies`).
//!
//! **Fluid.** The regions are filled with the lattice sites whose centres lie inside
//! (rectangles half-open `[x0, x1) x [y0, y1)`, polygons by the even-odd rule); sites behind a
//! wall are dropped (the region may extend under a slope); two regions sharing a site are an
//! error, as is a fluid with no site. Still water is filled row by row; under a solitary wave
//! every rectangle's top edge is the still level and is raised to `h + eta(x)` column by column
//! (`fill_solitary`).
//!
//! **Initial pressure.** Hydrostatic `P = rho g (y_s - y)`, clipped at 0, on every fluid,
//! wall and dummy particle (bodies start at 0), with the Dirichlet level `y_s` = the highest
//! lattice row centre below the surface: below `initial.level` for still water (as the
//! still-water and landslide cases), below `h + eta(x)` per lattice column for the solitary
//! wave (`hydrostatic_pressure_columns`, columns clamped to the rectangle's).

use super::bodies::fill_body;
use super::ctx::{Ctx, R};
use super::fluid::{Initial, Region, SolitaryProfile, SolitaryStart};
use super::walls::Walls;
use super::CaseFile;
use super::ProbeDef;
use crate::casefile::overlap;
use crate::geometry::{diagonal_layers, solid_layers};
use crate::solitary_exact::{ExactSolitaryParams, ExactSolitaryWave};
use crate::Scene;
use mps_core::body::RigidBody;
use mps_core::math::{Real, Vec2};
use mps_core::{ParticleKind, ParticleSet, SolverParams};
use std::collections::HashMap;

impl CaseFile {
    /// Lattice site `(i, j)` at spacing `l0` (m).
    pub(super) fn site(&self, i: i64, j: i64, l0: Real) -> Vec2 {
        Vec2::new(
            (i as Real + self.offset.x) * l0,
            (j as Real + self.offset.y) * l0,
        )
    }

    /// Lattice index range covering `[lo, hi]` along one axis with offset `o`.
    pub(super) fn index_range(lo: Real, hi: Real, l0: Real, o: Real) -> (i64, i64) {
        (
            (lo / l0 - o).floor() as i64 - 1,
            (hi / l0 - o).ceil() as i64 + 1,
        )
    }

    /// Builds the scene at resolution factor `resolution` (spacing `spacing / resolution`).
    pub fn build_scene(&self, resolution: Real) -> R<Scene> {
        let r = if resolution == self.resolution {
            self.build_scene_inner()
        } else {
            Self::resolve(
                self.spec.clone(),
                &self.file,
                &self.stem,
                &self.base_dir,
                resolution,
            )
            .and_then(|cf| cf.build_scene_inner())
        };
        r.map_err(|e| match &self.text {
            Some(t) => crate::casefile::with_line(e, t),
            None => e,
        })
    }

    fn build_scene_inner(&self) -> R<Scene> {
        let c = self.ctx();
        let l0 = self.spacing;
        let mut params = self.params.clone();
        params.l0 = l0;
        let re_max = params.radii.laplacian.max(params.radii.number_density);
        let layers = self.layers.unwrap_or_else(|| solid_layers(re_max));
        let diag = self.diag_layers.unwrap_or_else(|| diagonal_layers(re_max));
        let walls = Walls::new(&self.walls, l0, layers, diag, self.oblique);
        let mut p = ParticleSet::new();
        walls.fill(self, l0, &mut p);
        let n_solid = p.len();
        let profile = self.solitary_profile()?;
        self.fill_fluid(&walls, l0, &mut p, profile.as_ref())?;
        let n_fluid = p.len() - n_solid;
        if n_fluid == 0 {
            return c.err(
                "fluid",
                format!(
                    "the fluid regions hold no lattice site at spacing {l0} m (after removing \
                     sites behind walls): expected a region at least one spacing across"
                ),
            );
        }
        self.initial_pressure(&params, l0, &mut p, profile.as_ref());
        let bodies = self.body_particles(&c, l0, &mut p)?;
        // A pressure probe reads the wall particle nearest to its point: without one it
        // would read another particle's pressure (or none) without a word.
        if !p.kind.contains(&ParticleKind::Wall) {
            if let Some(k) = self
                .probes
                .iter()
                .position(|q| matches!(q, ProbeDef::Pressure { .. }))
            {
                return c.err(
                    format!("probe[{k}]"),
                    "a pressure probe reads the nearest wall particle, and the scene has no \
                     wall particle: expected a [[wall]] (or a body) near its point",
                );
            }
        }
        let is_fluid: Vec<bool> = p.kind.iter().map(|&k| k == ParticleKind::Fluid).collect();
        if let Some((n, r)) = overlap::unsupported_fluid(&p.pos, &is_fluid, params.gravity, l0) {
            return c.err(
                "fluid",
                format!(
                    "{n} of {n_fluid} fluid particles have no wall, dummy or body particle \
                     below them along gravity, the first at ({:.6}, {:.6}) m: such fluid falls \
                     until it leaves the domain; expected every fluid region above a wall (is a \
                     region outside the tank?)",
                    r.x, r.y
                ),
            );
        }
        Ok(Scene {
            particles: p,
            params,
            bodies,
            end_time: self.end_time,
        })
    }

    /// The initial pressure on every fluid, wall and dummy particle (module doc).
    fn initial_pressure(
        &self,
        params: &SolverParams,
        l0: Real,
        p: &mut ParticleSet,
        profile: Option<&SolitaryProfile>,
    ) {
        let rho_g = params.rho * -params.gravity.y;
        match self.initial {
            Initial::StillWater {
                level,
                pressure_level,
            } => {
                let y_s = pressure_level.unwrap_or_else(|| self.row_below(level, l0));
                for k in 0..p.len() {
                    p.pressure[k] = (rho_g * (y_s - p.pos[k].y)).max(0.0);
                }
            }
            Initial::Solitary { .. } => {
                let (i0, tops) = match profile {
                    Some(prof) => self.solitary_tops(l0, prof),
                    None => (0, Vec::new()),
                };
                if !tops.is_empty() {
                    let n = tops.len() as i64;
                    for k in 0..p.len() {
                        let r = p.pos[k];
                        let col = (r.x / l0 - self.offset.x + 0.5).floor() as i64;
                        let ci = (col - i0).clamp(0, n - 1) as usize;
                        p.pressure[k] = (rho_g * (tops[ci] - r.y)).max(0.0);
                    }
                }
            }
        }
    }

    /// Appends the particles of every body; returns the bodies, or the error of a body that
    /// overlaps the particles placed before it.
    fn body_particles(&self, c: &Ctx, l0: Real, p: &mut ParticleSet) -> R<Vec<RigidBody>> {
        let mut bodies = Vec::new();
        for (k, b) in self.bodies.iter().enumerate() {
            let law = b.motion.boxed();
            let v0 = law.velocity(0.0);
            let first = p.len();
            let idx = fill_body(b, l0, self.offset, p);
            let others: Vec<(Vec2, bool)> = (0..first)
                .map(|q| (p.pos[q], p.kind[q] == ParticleKind::Fluid))
                .collect();
            if let Some(msg) = overlap::body_error(&p.pos[first..], &others, l0) {
                return c.err(format!("body[{k}]"), msg);
            }
            for &q in &idx {
                p.vel[q as usize] = v0;
                p.pressure[q as usize] = 0.0;
            }
            let rest = idx.iter().map(|&q| p.pos[q as usize]).collect();
            bodies.push(RigidBody {
                particles: idx,
                rest,
                motion: law,
            });
        }
        Ok(bodies)
    }

    /// Highest lattice row centre strictly below `y` (m).
    fn row_below(&self, y: Real, l0: Real) -> Real {
        if !y.is_finite() {
            return Real::NAN;
        }
        // The estimate is off by at most one row through rounding; the bounded loops fix it
        // (and cannot run away for levels far outside the lattice's range).
        let mut j = (y / l0 - self.offset.y).ceil() as i64 - 1;
        for _ in 0..4 {
            if self.site(0, j, l0).y >= y {
                j = j.saturating_sub(1);
            } else if self.site(0, j.saturating_add(1), l0).y < y {
                j = j.saturating_add(1);
            }
        }
        self.site(0, j, l0).y
    }

    /// The surface and velocity of a solitary initial condition (`None` for still water).
    fn solitary_profile(&self) -> R<Option<SolitaryProfile>> {
        let Initial::Solitary { wave, velocity, .. } = self.initial else {
            return Ok(None);
        };
        Ok(Some(match velocity {
            SolitaryStart::LongWave(form) => SolitaryProfile::LongWave(wave, Some(form)),
            SolitaryStart::Rest => SolitaryProfile::LongWave(wave, None),
            SolitaryStart::Exact => {
                let w = ExactSolitaryWave::new(
                    wave.depth,
                    wave.height,
                    wave.x0,
                    wave.g,
                    &ExactSolitaryParams::default(),
                )
                .or_else(|e| self.ctx().err("initial.velocity", e.to_string()))?;
                SolitaryProfile::Exact(Box::new(w))
            }
        }))
    }

    /// Lattice columns of the solitary rectangles: first column index and, per column, the
    /// highest row centre below `h + eta(x)` (the Dirichlet level; `y0 - l0/2` if none).
    fn solitary_tops(&self, l0: Real, wave: &SolitaryProfile) -> (i64, Vec<Real>) {
        let Initial::Solitary { bed, wave: w, .. } = self.initial else {
            return (0, Vec::new());
        };
        let (mut i_lo, mut i_hi) = (i64::MAX, i64::MIN);
        let mut y0 = Real::INFINITY;
        for r in &self.fluid {
            if let Region::Rectangle { min, max } = r {
                let (a, b) = Self::index_range(min.x, max.x, l0, self.offset.x);
                for i in a..=b {
                    let x = self.site(i, 0, l0).x;
                    if x >= min.x && x < max.x {
                        i_lo = i_lo.min(i);
                        i_hi = i_hi.max(i);
                    }
                }
                y0 = y0.min(min.y);
            }
        }
        if i_lo > i_hi {
            return (0, Vec::new());
        }
        let tops = (i_lo..=i_hi)
            .map(|i| {
                let x = self.site(i, 0, l0).x;
                let top = self.row_below(bed + w.depth + wave.eta(x), l0);
                if top >= y0 {
                    top
                } else {
                    y0 - 0.5 * l0
                }
            })
            .collect();
        (i_lo, tops)
    }

    fn fill_fluid(
        &self,
        walls: &Walls,
        l0: Real,
        p: &mut ParticleSet,
        profile: Option<&SolitaryProfile>,
    ) -> R<()> {
        let c = self.ctx();
        let mut owner: HashMap<(i64, i64), usize> = HashMap::new();
        let mut empty = None;
        let start = p.len();
        for (k, r) in self.fluid.iter().enumerate() {
            let before = p.len();
            let (lo, hi) = r.bbox();
            let (i0, i1) = Self::index_range(lo.x, hi.x, l0, self.offset.x);
            let mut claim = |i: i64, j: i64, p: &mut ParticleSet, vel: Vec2| -> R<()> {
                let s = self.site(i, j, l0);
                if walls.behind(s) {
                    return Ok(());
                }
                if let Some(&o) = owner.get(&(i, j)) {
                    return c.err(
                        format!("fluid[{k}]"),
                        format!(
                            "overlaps fluid[{o}] (both hold the lattice site at ({:.4}, {:.4}) m): \
                             expected disjoint regions",
                            s.x, s.y
                        ),
                    );
                }
                owner.insert((i, j), k);
                p.push(s, vel, ParticleKind::Fluid);
                Ok(())
            };
            match (self.initial, r, profile) {
                (
                    Initial::Solitary { bed, wave: w, .. },
                    Region::Rectangle { min, max },
                    Some(wave),
                ) => {
                    // Column by column, as `fill_solitary`.
                    let (j0, _) = Self::index_range(min.y, min.y, l0, self.offset.y);
                    for i in i0..=i1 {
                        let x = self.site(i, 0, l0).x;
                        if !(x >= min.x && x < max.x) {
                            continue;
                        }
                        let column = wave.column(x);
                        let surf = bed + w.depth + column.eta();
                        let mut j = j0;
                        loop {
                            let s = self.site(i, j, l0);
                            // (The domain bound only guards against a non-finite surface.)
                            if !(s.y < surf) || s.y > self.params.domain_max.y {
                                break;
                            }
                            if s.y >= min.y {
                                let v = column
                                    .velocity(s.y - bed)
                                    .or_else(|e| c.err("initial.velocity", e.to_string()))?;
                                claim(i, j, p, v)?;
                            }
                            j += 1;
                        }
                    }
                }
                _ => {
                    let (j0, j1) = Self::index_range(lo.y, hi.y, l0, self.offset.y);
                    for j in j0..=j1 {
                        for i in i0..=i1 {
                            if r.contains(self.site(i, j, l0)) {
                                claim(i, j, p, Vec2::zeros())?;
                            }
                        }
                    }
                }
            }
            if p.len() == before {
                empty.get_or_insert(k);
            }
        }
        // A region left without a site while others have some was dropped whole (it lies
        // behind a wall, i.e. outside the tank, or is thinner than a spacing): say so rather
        // than run without it. (No site at all is the caller's error.)
        if let Some(k) = empty.filter(|_| p.len() > start) {
            return c.err(
                format!("fluid[{k}]"),
                format!(
                    "the region holds no lattice site at spacing {l0} m after removing the sites \
                     behind walls: expected a region inside the tank, at least one spacing across"
                ),
            );
        }
        Ok(())
    }
}
