//! Semantic checks of a parsed case file and construction of its [`Scene`].
//!
//! Lattice (numerics guide 5, half-spacing conventions): sites `((i + a) l0, (j + b) l0)`
//! with the offset `(a, b)` of `particles.lattice_offset` (`[0.5, 0.5]`: the cell-centred
//! lattice of the tank cases, `site`; `[0, 0.5]`: the lattice of the 45-degree channel,
//! `site_diag`).
//!
//! **Walls.** Each `[[wall]]` polyline has the fluid on its left. Segment `k` has the unit
//! tangent `t_k`, the solid-side normal `n_k` (right of `t_k`) and a line spacing `s_k`: `l0`
//! for axis-aligned segments, `l0/sqrt 2` for 45-degree segments (the lattice diagonals), and
//! `l0` for any other angle (its layers are then not lattice lines; the particles are still
//! lattice sites, so the wall is a staircase of varying thickness). A site `r` lies *behind*
//! segment `k` when `d_k = (r - p_k).n_k > 0` and `r` lies in the segment's slab: between the
//! perpendiculars through its joined ends and, at a free (polyline) end, below the horizontal
//! through the end (above, for a lower free end; for horizontal segments: the vertical through
//! the end). Its layer behind `k` is `ceil(d_k / s_k)`. At a joint where the fluid region is
//! convex (the polyline turns left), a site beyond both slabs and behind both lines is behind
//! the corner with layer `max` of the two (square corners, as the built-in `Tank` and
//! `Slope45Channel`). The layering rule (`walls.layering`):
//! * `per-wall` (default): a site is solid when it is behind some segment or corner with a
//!   layer within that segment's limit (`walls.layers` for axis-aligned and oblique segments,
//!   `walls.diagonal_layers` for 45-degree ones); its layer is the smallest such; layer 1 is
//!   wall (PPE unknowns), deeper layers are dummy. Reproduces `Tank` and `Slope45Channel`.
//! * `reach`: [`fill_solid`](crate::geometry::fill_solid) around the fluid region (sites in
//!   front of every wall and below the highest wall point): every other site within
//!   `walls.layers` spacings (Euclidean) of a fluid-region site is solid, wall if it shares
//!   an edge with the fluid region. Reproduces `SlopeChannel`; also handles concave corners
//!   and steps of any lattice-aligned outline.
//!
//! The physical wall surface stored on the solids (`walls.surface`) is the nearest point of
//! the polylines (`segments`), or of the convex region in front of every wall line
//! (`lines`, [`nearest_in_half_planes`] with exact axis-aligned and 45-degree normals and the
//! segments' lower ends, as the built-in tanks and slope channels compute it).
//!
//! **Fluid.** Regions are filled with the lattice sites whose centres lie inside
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
//!
//! **Bodies.** A body polygon is filled with the sites of its own lattice
//! `v_0 + ((i + a) l0, (j + b) l0)` (`body.lattice_offset`, from its first vertex) inside
//! the polygon; a site within one line spacing of a face not listed in `dry_faces` is wall,
//! the rest dummy. With `lattice = "scene"` the sites are the scene's lattice sites inside the
//! polygon (a reference position), and `[body.start]` translates them along the polynomial
//! motion's direction until vertex `k` is at `zero_height - z(0)` (the landslide wedge: its
//! sites stay on the slope's lattice diagonals while the wedge starts off the lattice).
//! Positions follow the motion law exactly (`mps_core::body`); the particles start with the
//! law's velocity at t = 0 and zero pressure.

use super::error::CaseFileError;
use super::motion::CsvTrajectory;
use super::overlap;
use super::probes::{ElevationProbe, ExtentProbe, Renamed, RunUpLine, SurfaceProfile};
use super::schema::*;
use crate::geometry::{diagonal_layers, nearest_in_half_planes, nearest_on_segment, solid_layers};
use crate::probes::{ColumnProfile, Probe, ProbeTable, Snapshots, WallPressure};
use crate::solitary::{SolitaryVelocity, SolitaryWave};
use crate::solitary_exact::{ExactSolitaryParams, ExactSolitaryWave, ExactWaveError};
use crate::{Case, CaseError, Metric, Scene};
use mps_core::body::{MotionLaw, PolynomialAlongLine, RigidBody};
use mps_core::linalg::LinearSolverKind;
use mps_core::math::{Real, Vec2};
use mps_core::operators::WallViscosity;
use mps_core::ppe::{DensityKernel, SourceTerm};
use mps_core::step::DomainExit;
use mps_core::turbulence::ShearVelocity;
use mps_core::{ClosureSpec, OperatorVariant, ParticleKind, ParticleSet, SolverParams};
use std::collections::HashMap;
use std::path::Path;
use std::sync::OnceLock;

/// Largest number of lattice sites the domain may hold at the run's spacing.
pub const MAX_SITES: Real = 4.0e6;
/// Largest number of lattice sites along one side of the domain.
pub const MAX_SIDE: Real = 1.0e5;
/// Largest coordinate of the domain (m).
pub const MAX_COORD: Real = 1.0e6;

/// Checks the lattice size of the domain at spacing `l0`.
fn lattice_size(c: &Ctx, dmin: Vec2, dmax: Vec2, l0: Real, note: &str) -> R<()> {
    let (w, h) = ((dmax.x - dmin.x) / l0, (dmax.y - dmin.y) / l0);
    let sites = w * h;
    if !(sites <= MAX_SITES && w <= MAX_SIDE && h <= MAX_SIDE) {
        return c.err(
            "particles.spacing",
            format!(
                "spacing {l0} m{note} gives {w:.3e} x {h:.3e} lattice sites in the domain (limits \
                 {MAX_SITES:e} sites, {MAX_SIDE:e} per side): expected a larger spacing or a \
                 smaller domain"
            ),
        );
    }
    Ok(())
}

/// How solid layers are generated behind the walls (module doc).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Layering {
    /// Per-wall lattice distance, square convex corners.
    PerWall,
    /// Euclidean reach around the fluid region (`fill_solid`).
    Reach,
}

/// Where the physical wall surface of the fixed solids lies (`walls.surface`; the nearest
/// point is stored per solid particle for the mirrored wall velocity).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Surface {
    /// The nearest point of the wall polylines.
    Segments,
    /// The nearest point of the convex region in front of every wall line (the segments
    /// extended to full lines, as the built-in tanks and slope channels).
    Lines,
}

/// A fluid region.
#[derive(Clone, Debug, PartialEq)]
pub enum Region {
    /// `[min.x, max.x) x [min.y, max.y)` (m).
    Rectangle {
        /// Lower-left corner (m).
        min: Vec2,
        /// Upper-right corner (m).
        max: Vec2,
    },
    /// A simple polygon (m).
    Polygon(Vec<Vec2>),
}

impl Region {
    fn contains(&self, r: Vec2) -> bool {
        match self {
            Region::Rectangle { min, max } => {
                r.x >= min.x && r.x < max.x && r.y >= min.y && r.y < max.y
            }
            Region::Polygon(v) => inside_polygon(v, r),
        }
    }
    fn bbox(&self) -> (Vec2, Vec2) {
        match self {
            Region::Rectangle { min, max } => (*min, *max),
            Region::Polygon(v) => bbox(v),
        }
    }
}

/// The initial condition.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Initial {
    /// Water at rest, hydrostatic pressure below `level` (m).
    StillWater {
        /// Still-water surface (m).
        level: Real,
        /// Dirichlet level `y_s` of the initial pressure (m); `None`: the highest lattice
        /// row centre below `level`.
        pressure_level: Option<Real>,
    },
    /// Eq. 29 solitary wave over a flat bed.
    Solitary {
        /// Bed height (m).
        bed: Real,
        /// The wave (depth h, height H, crest x0; `g` from the physics).
        wave: SolitaryWave,
        /// Initial surface and velocity field (`initial.velocity`).
        velocity: SolitaryStart,
    },
}

/// How a solitary case starts (`initial.velocity`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum SolitaryStart {
    /// Eq. 29 surface with one of the long-wave velocity fields (`"consistent"`, the default,
    /// or `"paper-eq30"`).
    LongWave(SolitaryVelocity),
    /// Eq. 29 hump released from rest (`"rest"`): zero velocity, an exactly irrotational
    /// state that a potential-flow solver can start from without a projection
    /// (docs/wall-runup-potential-flow.md).
    Rest,
    /// The exact irrotational solitary wave of the same height (`"exact"`): surface and
    /// velocity from [`crate::solitary_exact`] (Clamond & Dutykh 2013), not Eq. 29.
    Exact,
}

/// The surface and velocity a solitary scene is filled with (built once per scene).
enum SolitaryProfile {
    /// Eq. 29 and a long-wave velocity (`None`: at rest).
    LongWave(SolitaryWave, Option<SolitaryVelocity>),
    /// The exact wave.
    Exact(Box<ExactSolitaryWave>),
}

impl SolitaryProfile {
    fn eta(&self, x: Real) -> Real {
        match self {
            SolitaryProfile::LongWave(w, _) => w.eta(x),
            SolitaryProfile::Exact(w) => w.eta(x),
        }
    }

    /// Velocity at `(x, z')`, `z'` above the bed (m).
    fn velocity(&self, x: Real, z: Real) -> Result<Vec2, ExactWaveError> {
        match self {
            SolitaryProfile::LongWave(w, Some(form)) => Ok(w.velocity(x, z, *form)),
            SolitaryProfile::LongWave(_, None) => Ok(Vec2::zeros()),
            SolitaryProfile::Exact(w) => w.velocity(x, z),
        }
    }
}

impl Initial {
    /// The still-water level (m).
    pub fn level(&self) -> Real {
        match *self {
            Initial::StillWater { level, .. } => level,
            Initial::Solitary { bed, wave, .. } => bed + wave.depth,
        }
    }
}

/// A probe definition.
#[derive(Clone, Debug, PartialEq)]
pub enum ProbeDef {
    /// Pressure of the wall particle nearest to a point.
    Pressure {
        /// Table name.
        name: String,
        /// Point (m).
        point: Vec2,
    },
    /// Pressure along a vertical line at given times.
    PressureProfile {
        /// Table name.
        name: String,
        /// Line x (m).
        x: Real,
        /// Times (s).
        times: Vec<Real>,
    },
    /// Surface elevation at gauges over time.
    Elevation {
        /// Table name.
        name: String,
        /// Gauge positions (m).
        gauges: Vec<Real>,
    },
    /// Run-up on a wall or slope segment.
    RunUp {
        /// Table name.
        name: String,
        /// Segment start (m).
        a: Vec2,
        /// Segment end (m).
        b: Vec2,
        /// Contact band (spacings).
        band: Real,
    },
    /// Surface profile at given times.
    SurfaceProfile {
        /// Table name prefix.
        name: String,
        /// Times (s).
        times: Vec<Real>,
        /// Range (m).
        range: (Real, Real),
        /// Point spacing (m).
        dx: Real,
    },
    /// Fluid extent over time.
    Extent {
        /// Table name.
        name: String,
    },
    /// Fluid snapshots at given times.
    Snapshots {
        /// Table name prefix.
        name: String,
        /// Times (s).
        times: Vec<Real>,
    },
}

/// A moving body.
#[derive(Clone, Debug)]
pub struct BodyDef {
    /// Polygon at t = 0 (m).
    pub polygon: Vec<Vec2>,
    /// Per face: rests on a wall (no wall layer).
    pub dry: Vec<bool>,
    /// Lattice offset from vertex 0 (spacings).
    pub offset: Vec2,
    /// Whether the body's sites are the scene's lattice sites inside `polygon`.
    pub scene_lattice: bool,
    /// Translation from `polygon` to the t = 0 position (m; zero without `start`).
    pub shift: Vec2,
    /// The motion law.
    pub motion: MotionDef,
}

/// A motion law of a body.
#[derive(Clone, Debug)]
pub enum MotionDef {
    /// Polynomial drop along a line (Eq. 36).
    Polynomial(PolynomialAlongLine),
    /// CSV trajectory.
    Csv(CsvTrajectory),
}

impl MotionDef {
    fn boxed(&self) -> Box<dyn MotionLaw> {
        match self {
            MotionDef::Polynomial(m) => Box::new(m.clone()),
            MotionDef::Csv(m) => Box::new(m.clone()),
        }
    }
}

/// A checked case file, ready to build scenes at any resolution.
#[derive(Debug, Clone)]
pub struct CaseFile {
    /// The file label of errors.
    pub file: String,
    /// Case name (`metrics.csv` column `case`).
    pub name: String,
    /// Title.
    pub title: String,
    /// Spacing (m) at [`Self::resolution`].
    pub spacing: Real,
    /// The resolution factor this file's coordinates are resolved at (1 when loaded).
    pub resolution: Real,
    /// Sweep members: label and the overrides merged into the file (`[[sweep]]`).
    pub sweep: Vec<(String, toml::Table)>,
    /// The checked members of the sweep (label, case), filled by the loader.
    pub members: Vec<(String, CaseFile)>,
    /// Suffix of this case's metric names (`[label]` for a sweep member, else empty).
    pub suffix: String,
    /// The file as a TOML table without its `[[sweep]]` (the base of the members).
    pub(crate) raw: Option<toml::Table>,
    /// The parsed file (resolved again at other resolutions).
    spec: CaseFileSpec,
    pub(crate) stem: String,
    pub(crate) base_dir: std::path::PathBuf,
    /// Lattice offset (spacings).
    pub offset: Vec2,
    /// Solver parameters except `l0` (set per resolution), closure and variant applied.
    pub params: SolverParams,
    /// The file's operator variant (the CLI may override it).
    pub variant: OperatorVariant,
    /// The file's closure (the CLI may override it).
    pub closure: ClosureSpec,
    /// Source term that overrides the variant's, if the file sets one.
    pub source: Option<SourceTerm>,
    /// Density kernel of the source that overrides the variant's, if the file sets one.
    pub density_kernel: Option<DensityKernel>,
    /// Ghost-pressure clip that overrides the variant's, if the file sets one.
    pub ghost_clip: Option<bool>,
    /// Shifting that overrides the variant's, if the file sets one.
    pub shifting: Option<mps_core::shifting::ShiftingSpec>,
    /// End time (s).
    pub end_time: Real,
    /// Surface-probe sampling interval (s; 0 = every step).
    pub output_interval: Real,
    /// Layering rule.
    pub layering: Layering,
    /// Wall-surface rule.
    pub surface: Surface,
    /// Layers behind axis-aligned walls (`None`: from the radii).
    pub layers: Option<i64>,
    /// Layers behind 45-degree walls (`None`: from the radii).
    pub diag_layers: Option<i64>,
    /// Wall polylines (m).
    pub walls: Vec<Vec<Vec2>>,
    /// Fluid regions.
    pub fluid: Vec<Region>,
    /// Bodies.
    pub bodies: Vec<BodyDef>,
    /// Initial condition.
    pub initial: Initial,
    /// Probes.
    pub probes: Vec<ProbeDef>,
    /// The file's text (for the line numbers of scene-building errors).
    pub(crate) text: Option<String>,
    id: OnceLock<&'static str>,
    title_static: OnceLock<&'static str>,
}

/// Error builder bound to one file, and the spacing and lattice offset that resolve
/// resolution-dependent coordinates ([`Coord`]).
struct Ctx<'a> {
    file: &'a str,
    l0: Real,
    off: Vec2,
}

type R<T> = Result<T, CaseFileError>;

impl Ctx<'_> {
    fn err<T>(&self, path: impl Into<String>, msg: impl Into<String>) -> R<T> {
        Err(CaseFileError::new(self.file, path, msg))
    }
    fn positive(&self, path: &str, v: Real, what: &str) -> R<Real> {
        if v.is_finite() && v > 0.0 {
            Ok(v)
        } else {
            self.err(path, format!("expected a positive {what}, got {v}"))
        }
    }
    fn non_negative(&self, path: &str, v: Real, what: &str) -> R<Real> {
        if v.is_finite() && v >= 0.0 {
            Ok(v)
        } else {
            self.err(path, format!("expected a {what} >= 0, got {v}"))
        }
    }
    fn finite(&self, path: &str, v: Real, what: &str) -> R<Real> {
        if v.is_finite() {
            Ok(v)
        } else {
            self.err(path, format!("expected a finite {what}, got {v}"))
        }
    }
    /// A point (m) at this context's spacing.
    fn point(&self, path: &str, p: Point) -> R<Vec2> {
        let q = [p[0].at(self.l0, self.off.x), p[1].at(self.l0, self.off.y)];
        if p.iter()
            .all(|c| c.value.is_finite() && c.spacings.is_finite())
            && q[0].is_finite()
            && q[1].is_finite()
        {
            Ok(Vec2::new(q[0], q[1]))
        } else {
            self.err(
                path,
                format!("expected finite coordinates [x, y] in m, got {p:?}"),
            )
        }
    }
    /// A coordinate along x (`axis` 0) or y (1), m.
    fn coord(&self, path: &str, c: Coord, axis: usize, what: &str) -> R<Real> {
        let o = if axis == 0 { self.off.x } else { self.off.y };
        let v = c.at(self.l0, o);
        if c.value.is_finite() && c.spacings.is_finite() && v.is_finite() {
            Ok(v)
        } else {
            self.err(path, format!("expected a finite {what}, got {c:?}"))
        }
    }
    /// A vector of plain numbers.
    fn vector(&self, path: &str, p: Pair) -> R<Vec2> {
        if p[0].is_finite() && p[1].is_finite() {
            Ok(Vec2::new(p[0], p[1]))
        } else {
            self.err(
                path,
                format!("expected finite components [x, y], got {p:?}"),
            )
        }
    }
    /// Fields of a kinded table that are set but do not apply to the kind.
    fn only(&self, path: &str, kind: &str, set: &[(&str, bool)], allowed: &[&str]) -> R<()> {
        for (name, is_set) in set {
            if *is_set && !allowed.contains(name) {
                return self.err(
                    format!("{path}.{name}"),
                    format!(
                        "does not apply to kind = \"{kind}\" (its fields: kind, {})",
                        allowed.join(", ")
                    ),
                );
            }
        }
        Ok(())
    }
    fn require<T: Clone>(&self, path: &str, v: &Option<T>, kind: &str) -> R<T> {
        match v {
            Some(x) => Ok(x.clone()),
            None => self.err(path, format!("missing: required for kind = \"{kind}\"")),
        }
    }
}

fn bbox(v: &[Vec2]) -> (Vec2, Vec2) {
    let mut lo = Vec2::new(Real::INFINITY, Real::INFINITY);
    let mut hi = Vec2::new(Real::NEG_INFINITY, Real::NEG_INFINITY);
    for p in v {
        lo = lo.inf(p);
        hi = hi.sup(p);
    }
    (lo, hi)
}

/// Even-odd point-in-polygon test.
fn inside_polygon(v: &[Vec2], r: Vec2) -> bool {
    let mut inside = false;
    let n = v.len();
    let mut j = n - 1;
    for i in 0..n {
        let (a, b) = (v[i], v[j]);
        if (a.y > r.y) != (b.y > r.y) {
            let x = a.x + (r.y - a.y) * (b.x - a.x) / (b.y - a.y);
            if r.x < x {
                inside = !inside;
            }
        }
        j = i;
    }
    inside
}

fn signed_area(v: &[Vec2]) -> Real {
    let n = v.len();
    (0..n)
        .map(|i| {
            let (a, b) = (v[i], v[(i + 1) % n]);
            a.x * b.y - b.x * a.y
        })
        .sum::<Real>()
        * 0.5
}

/// Line spacing and orientation class of a direction: (spacing factor, is 45 degrees).
fn orientation(t: Vec2) -> (Real, bool) {
    let eps = 1e-9;
    if t.x.abs() < eps || t.y.abs() < eps {
        (1.0, false)
    } else if (t.x.abs() - t.y.abs()).abs() < eps {
        (std::f64::consts::FRAC_1_SQRT_2, true)
    } else {
        (1.0, false)
    }
}

impl CaseFile {
    /// Checks a parsed file. `file` labels errors, `stem` is the default case name,
    /// `base_dir` resolves relative paths.
    pub fn from_spec(spec: CaseFileSpec, file: &str, stem: &str, base_dir: &Path) -> R<Self> {
        Self::resolve(spec, file, stem, base_dir, 1.0)
    }

    /// The spacing `l0` (m) of `spec` at resolution factor `resolution`.
    fn spacing_at(c: &Ctx, spec: &CaseFileSpec, resolution: Real) -> R<Real> {
        if !(resolution.is_finite() && resolution > 0.0) {
            return c.err(
                "",
                format!("expected a positive resolution factor, got {resolution}"),
            );
        }
        match spec.particles.spacing {
            Spacing::Plain(v) => {
                Ok(c.positive("particles.spacing", v, "spacing in m")? / resolution)
            }
            Spacing::Cells { length, cells } => {
                let length = c.positive("particles.spacing.length", length, "length in m")?;
                let cells = c.positive("particles.spacing.cells", cells, "number of spacings")?;
                let n = (cells * resolution).round();
                if !(n >= 1.0 && n <= MAX_SIDE) {
                    return c.err(
                        "particles.spacing.cells",
                        format!(
                            "resolution {resolution} gives round({cells} x {resolution}) = {n} \
                             spacings in {length} m: expected 1 to {MAX_SIDE:e}"
                        ),
                    );
                }
                Ok(length / n)
            }
        }
    }

    /// Checks `spec` with every resolution-dependent coordinate resolved at resolution
    /// factor `resolution`.
    fn resolve(
        spec: CaseFileSpec,
        file: &str,
        stem: &str,
        base_dir: &Path,
        resolution: Real,
    ) -> R<Self> {
        let c0 = Ctx {
            file,
            l0: 1.0,
            off: Vec2::new(0.5, 0.5),
        };
        let spacing = Self::spacing_at(&c0, &spec, resolution)?;
        let off = spec.particles.lattice_offset.unwrap_or([0.5, 0.5]);
        let offset = c0.vector("particles.lattice_offset", off)?;
        if !(0.0..1.0).contains(&offset.x) || !(0.0..1.0).contains(&offset.y) {
            return c0.err(
                "particles.lattice_offset",
                format!("expected offsets in [0, 1) spacings, got {off:?}"),
            );
        }
        let c = Ctx {
            file,
            l0: spacing,
            off: offset,
        };
        // [case]
        let name = spec.case.name.clone().unwrap_or_else(|| stem.to_string());
        if name.is_empty()
            || !name
                .chars()
                .all(|ch| ch.is_ascii_alphanumeric() || "-_.".contains(ch))
        {
            return c.err(
                "case.name",
                format!(
                    "expected a non-empty name of letters, digits, '-', '_' or '.', got '{name}'"
                ),
            );
        }
        let title = spec.case.title.clone().unwrap_or_else(|| name.clone());
        // [domain]
        let dmin = c.point("domain.min", spec.domain.min)?;
        let dmax = c.point("domain.max", spec.domain.max)?;
        for (path, p) in [("domain.min", dmin), ("domain.max", dmax)] {
            if p.x.abs() > MAX_COORD || p.y.abs() > MAX_COORD {
                return c.err(
                    path,
                    format!("expected coordinates within +-{MAX_COORD:e} m, got {p:?}"),
                );
            }
        }
        if !(dmax.x > dmin.x && dmax.y > dmin.y) {
            return c.err(
                "domain.max",
                format!("expected max > min in x and y, got min {dmin:?}, max {dmax:?}"),
            );
        }
        let inside = |path: &str, p: Vec2| -> R<()> {
            if p.x >= dmin.x && p.x <= dmax.x && p.y >= dmin.y && p.y <= dmax.y {
                Ok(())
            } else {
                c.err(
                    path,
                    format!(
                        "point ({}, {}) lies outside the domain [{}, {}] x [{}, {}] m",
                        p.x, p.y, dmin.x, dmax.x, dmin.y, dmax.y
                    ),
                )
            }
        };
        // [particles] (spacing and offset above)
        let note = if resolution == 1.0 {
            String::new()
        } else {
            format!(" (resolution {resolution})")
        };
        lattice_size(&c, dmin, dmax, spacing, &note)?;
        // [physics]
        let mut params = SolverParams {
            l0: spacing,
            domain_exit: match spec.domain.strict {
                Some(true) => DomainExit::Stop,
                Some(false) | None => DomainExit::Remove,
            },
            ..Default::default()
        };
        if let Some(rho) = spec.physics.density {
            params.rho = c.positive("physics.density", rho, "density in kg/m^3")?;
        }
        if let Some(nu) = spec.physics.viscosity {
            params.nu = c.non_negative("physics.viscosity", nu, "kinematic viscosity in m^2/s")?;
        }
        if let Some(g) = spec.physics.gravity {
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
        let g = -params.gravity.y;
        // [solver]
        let s = &spec.solver;
        let variant = match &s.variant {
            None => OperatorVariant::default(),
            Some(v) => OperatorVariant::from_slug(v).or_else(|_| {
                c.err(
                    "solver.variant",
                    format!("expected \"standard\" or \"higher-order\", got \"{v}\""),
                )
            })?,
        };
        variant.apply(&mut params);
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
            Some(cl) => closure_spec(&c, cl)?,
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
                    let names =
                        mps_core::collision::CollisionModel::SLUGS.map(|k| format!("\"{k}\""));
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
        // [walls]
        let layering = match spec.walls.layering.as_deref() {
            None | Some("per-wall") => Layering::PerWall,
            Some("reach") => Layering::Reach,
            Some(o) => {
                return c.err(
                    "walls.layering",
                    format!("expected \"per-wall\" or \"reach\", got \"{o}\""),
                )
            }
        };
        let surface = match spec.walls.surface.as_deref() {
            None | Some("segments") => Surface::Segments,
            Some("lines") => Surface::Lines,
            Some(o) => {
                return c.err(
                    "walls.surface",
                    format!("expected \"segments\" or \"lines\", got \"{o}\""),
                )
            }
        };
        for (path, v) in [
            ("walls.layers", spec.walls.layers),
            ("walls.diagonal_layers", spec.walls.diagonal_layers),
        ] {
            if let Some(n) = v {
                if !(1..=32).contains(&n) {
                    return c.err(path, format!("expected 1 to 32 layers, got {n}"));
                }
            }
        }
        let mut walls = Vec::new();
        for (k, w) in spec.wall.iter().enumerate() {
            let path = format!("wall[{k}].points");
            if w.points.len() < 2 {
                return c.err(
                    &path,
                    format!("expected at least two points, got {}", w.points.len()),
                );
            }
            let mut pts: Vec<Vec2> = Vec::new();
            for (m, p) in w.points.iter().enumerate() {
                let pp = format!("{path}[{m}]");
                let v = c.point(&pp, *p)?;
                inside(&pp, v)?;
                if let Some(&last) = pts.last() {
                    if (v - last).norm() <= 1e-9 * spacing {
                        return c.err(
                            &pp,
                            "repeats the previous point: expected a segment of positive length",
                        );
                    }
                }
                pts.push(v);
            }
            walls.push(pts);
        }
        if surface == Surface::Lines {
            for (k, w) in walls.iter().enumerate() {
                for m in 1..w.len().saturating_sub(1) {
                    let (ta, tb) = (w[m] - w[m - 1], w[m + 1] - w[m]);
                    if ta.x * tb.y - ta.y * tb.x <= 0.0 {
                        return c.err(
                            format!("wall[{k}].points[{m}]"),
                            "walls.surface = \"lines\" needs a convex fluid region: expected \
                             every polyline to turn left (fluid side) at each point",
                        );
                    }
                }
            }
        }
        // [[fluid]]
        if spec.fluid.is_empty() {
            return c.err(
                "fluid",
                "expected at least one [[fluid]] region (the fluid is empty)",
            );
        }
        let mut fluid = Vec::new();
        for (k, f) in spec.fluid.iter().enumerate() {
            let path = format!("fluid[{k}]");
            let set = [
                ("min", f.min.is_some()),
                ("max", f.max.is_some()),
                ("vertices", f.vertices.is_some()),
            ];
            match f.kind.as_str() {
                "rectangle" => {
                    c.only(&path, "rectangle", &set, &["min", "max"])?;
                    let lo = c.point(
                        &format!("{path}.min"),
                        c.require(&format!("{path}.min"), &f.min, "rectangle")?,
                    )?;
                    let hi = c.point(
                        &format!("{path}.max"),
                        c.require(&format!("{path}.max"), &f.max, "rectangle")?,
                    )?;
                    if !(hi.x > lo.x && hi.y > lo.y) {
                        return c.err(
                            format!("{path}.max"),
                            format!("expected max > min in x and y, got min {lo:?}, max {hi:?}"),
                        );
                    }
                    inside(&format!("{path}.min"), lo)?;
                    inside(&format!("{path}.max"), hi)?;
                    fluid.push(Region::Rectangle { min: lo, max: hi });
                }
                "polygon" => {
                    c.only(&path, "polygon", &set, &["vertices"])?;
                    let vs = c.require(&format!("{path}.vertices"), &f.vertices, "polygon")?;
                    let v = polygon(&c, &format!("{path}.vertices"), &vs, &inside)?;
                    fluid.push(Region::Polygon(v));
                }
                o => {
                    return c.err(
                        format!("{path}.kind"),
                        format!("expected \"rectangle\" or \"polygon\", got \"{o}\""),
                    )
                }
            }
        }
        // [[body]]
        let mut bodies = Vec::new();
        for (k, b) in spec.body.iter().enumerate() {
            let path = format!("body[{k}]");
            let poly = polygon(&c, &format!("{path}.polygon"), &b.polygon, &inside)?;
            let mut dry = vec![false; poly.len()];
            for (m, &f) in b.dry_faces.iter().enumerate() {
                if f < 0 || f as usize >= poly.len() {
                    return c.err(
                        format!("{path}.dry_faces[{m}]"),
                        format!(
                            "expected a face index 0..{} (face k joins vertex k and k + 1), got {f}",
                            poly.len() - 1
                        ),
                    );
                }
                dry[f as usize] = true;
            }
            let offset = c.vector(
                &format!("{path}.lattice_offset"),
                b.lattice_offset.unwrap_or([0.5, 0.5]),
            )?;
            let motion = motion(&c, &format!("{path}.motion"), &b.motion, base_dir)?;
            let scene_lattice = match b.lattice.as_deref() {
                None | Some("body") => false,
                Some("scene") => true,
                Some(o) => {
                    return c.err(
                        format!("{path}.lattice"),
                        format!("expected \"body\" or \"scene\", got \"{o}\""),
                    )
                }
            };
            if scene_lattice && b.lattice_offset.is_some() {
                return c.err(
                    format!("{path}.lattice_offset"),
                    "does not apply to lattice = \"scene\" (the scene's offset is used)",
                );
            }
            let shift = match (&b.start, &motion) {
                (None, _) => Vec2::zeros(),
                (Some(st), MotionDef::Polynomial(law)) => {
                    let k = st.vertex.unwrap_or(0);
                    if k < 0 || k as usize >= poly.len() {
                        return c.err(
                            format!("{path}.start.vertex"),
                            format!("expected a vertex index 0..{}, got {k}", poly.len() - 1),
                        );
                    }
                    let zh = c.finite(&format!("{path}.start.zero_height"), st.zero_height, "height in m")?;
                    // Along the direction e, scaled to unit drop: the vertex ends at
                    // zero_height - z(0).
                    let e = b.motion.direction.unwrap_or([0.0, -1.0]);
                    let sigma = poly[k as usize].y - (zh - law.drop_at(0.0).0);
                    sigma * Vec2::new(e[0] / -e[1], e[1] / -e[1])
                }
                (Some(_), MotionDef::Csv(_)) => {
                    return c.err(
                        format!("{path}.start"),
                        "applies only to motion.kind = \"polynomial\" (a CSV trajectory starts at the polygon)",
                    )
                }
            };
            bodies.push(BodyDef {
                polygon: poly,
                dry,
                offset,
                scene_lattice,
                shift,
                motion,
            });
        }
        // [initial]
        let i = &spec.initial;
        let kind = i.kind.as_deref().unwrap_or("still-water");
        let set = [
            ("level", i.level.is_some()),
            ("pressure_level", i.pressure_level.is_some()),
            ("bed", i.bed.is_some()),
            ("depth", i.depth.is_some()),
            ("height", i.height.is_some()),
            ("crest", i.crest.is_some()),
            ("velocity", i.velocity.is_some()),
        ];
        let initial = match kind {
            "still-water" => {
                c.only("initial", kind, &set, &["level", "pressure_level"])?;
                let level = match i.level {
                    Some(l) => {
                        let l = c.coord("initial.level", l, 1, "level in m")?;
                        if !(dmin.y..=dmax.y).contains(&l) {
                            return c.err(
                                "initial.level",
                                format!(
                                    "expected a level inside the domain ({} to {} m), got {l}",
                                    dmin.y, dmax.y
                                ),
                            );
                        }
                        l
                    }
                    None => fluid
                        .iter()
                        .map(|r| r.bbox().1.y)
                        .fold(Real::NEG_INFINITY, Real::max),
                };
                let pressure_level = match i.pressure_level {
                    Some(y) => Some(c.coord("initial.pressure_level", y, 1, "level in m")?),
                    None => None,
                };
                Initial::StillWater {
                    level,
                    pressure_level,
                }
            }
            "solitary" => {
                c.only(
                    "initial",
                    kind,
                    &set,
                    &["bed", "depth", "height", "crest", "velocity"],
                )?;
                let bed = match i.bed {
                    Some(b) => c.coord("initial.bed", b, 1, "bed height in m")?,
                    None => 0.0,
                };
                let depth = c.positive(
                    "initial.depth",
                    c.require("initial.depth", &i.depth, kind)?,
                    "still depth h in m",
                )?;
                let height = c.positive(
                    "initial.height",
                    c.require("initial.height", &i.height, kind)?,
                    "wave height H in m",
                )?;
                // A travelling solitary wave breaks near H/h = 0.78; a hump released from rest
                // is no solitary wave (it splits into two waves of about H/2), so only the
                // moving forms are bounded.
                let at_rest = i.velocity.as_deref() == Some("rest");
                if !at_rest && height >= 0.8 * depth {
                    return c.err(
                        "initial.height",
                        format!("expected H/h < 0.8 (solitary waves break near 0.78; a hump with initial.velocity = \"rest\" may be higher), got H = {height} m, h = {depth} m"),
                    );
                }
                let exact_max = crate::solitary_exact::MAX_RATIO;
                if i.velocity.as_deref() == Some("exact") && height >= exact_max * depth {
                    return c.err(
                        "initial.height",
                        format!("expected H/h < {exact_max} with initial.velocity = \"exact\" (the exact-wave solver's range; the highest solitary wave is H/h = 0.833), got H = {height} m, h = {depth} m"),
                    );
                }
                let k = (3.0 * height / (4.0 * depth.powi(3))).sqrt();
                if !(k.is_finite() && k > 0.0) {
                    return c.err(
                        "initial.depth",
                        format!("h = {depth} m, H = {height} m give no finite wave number k = sqrt(3 H / (4 h^3))"),
                    );
                }
                let crest = c.finite(
                    "initial.crest",
                    c.require("initial.crest", &i.crest, kind)?,
                    "crest position x0 in m",
                )?;
                let velocity = match i.velocity.as_deref() {
                    None | Some("consistent") => {
                        SolitaryStart::LongWave(SolitaryVelocity::Consistent)
                    }
                    Some("paper-eq30") => SolitaryStart::LongWave(SolitaryVelocity::PaperEq30),
                    Some("rest") => SolitaryStart::Rest,
                    Some("exact") => SolitaryStart::Exact,
                    Some(o) => {
                        return c.err(
                            "initial.velocity",
                            format!(
                                "expected \"consistent\", \"paper-eq30\", \"rest\" or \"exact\", got \"{o}\""
                            ),
                        )
                    }
                };
                for (k, r) in fluid.iter().enumerate() {
                    match r {
                        Region::Rectangle { max, .. } => {
                            if (max.y - (bed + depth)).abs() > 1e-9 * (1.0 + depth) {
                                return c.err(
                                    format!("fluid[{k}].max"),
                                    format!(
                                        "under a solitary wave a rectangle's top must be the still level \
                                         bed + depth = {} m, got {} m",
                                        bed + depth,
                                        max.y
                                    ),
                                );
                            }
                        }
                        Region::Polygon(_) => {
                            return c.err(
                                format!("fluid[{k}].kind"),
                                "expected \"rectangle\": the solitary wave raises the top edge of rectangles only",
                            )
                        }
                    }
                }
                Initial::Solitary {
                    bed,
                    wave: SolitaryWave {
                        depth,
                        height,
                        x0: crest,
                        g,
                    },
                    velocity,
                }
            }
            o => {
                return c.err(
                    "initial.kind",
                    format!("expected \"still-water\" or \"solitary\", got \"{o}\""),
                )
            }
        };
        // Wave speed of the gravity-wave limit: given, or from the initial condition.
        params.time.wave_speed = match s.wave_speed {
            Some(v) => c.non_negative("solver.wave_speed", v, "wave speed in m/s")?,
            None => match initial {
                Initial::Solitary { wave, .. } => wave.celerity(),
                Initial::StillWater { level, .. } => {
                    let bottom = fluid
                        .iter()
                        .map(|r| r.bbox().0.y)
                        .fold(Real::INFINITY, Real::min);
                    (g * (level - bottom).max(0.0)).sqrt()
                }
            },
        };
        params.domain_min = dmin;
        params.domain_max = dmax;
        if let Err(e) = params.validate() {
            return c.err("solver", e.to_string());
        }
        // [[probe]]
        let mut probes = Vec::new();
        let mut names: Vec<String> = Vec::new();
        for (k, p) in spec.probe.iter().enumerate() {
            let path = format!("probe[{k}]");
            probes.push(probe(&c, &path, p, &inside)?);
            if p.name.is_empty()
                || !p
                    .name
                    .chars()
                    .all(|ch| ch.is_ascii_alphanumeric() || "-_.".contains(ch))
            {
                return c.err(
                    format!("{path}.name"),
                    format!(
                        "expected a file-name-safe name (letters, digits, '-', '_', '.'), got '{}'",
                        p.name
                    ),
                );
            }
            if names.contains(&p.name) || p.name == "diagnostics" {
                return c.err(
                    format!("{path}.name"),
                    format!("the name '{}' is already used (each probe writes probes/<name>.csv; 'diagnostics' is reserved)", p.name),
                );
            }
            names.push(p.name.clone());
        }
        let (layers, diag_layers) = (spec.walls.layers, spec.walls.diagonal_layers);
        let sweep = spec
            .sweep
            .iter()
            .map(|m| (m.label.clone(), m.set.clone()))
            .collect();
        Ok(Self {
            file: file.to_string(),
            name,
            title,
            spacing,
            resolution,
            sweep,
            members: Vec::new(),
            suffix: String::new(),
            raw: None,
            spec,
            stem: stem.to_string(),
            base_dir: base_dir.to_path_buf(),
            offset,
            params,
            variant,
            closure,
            source,
            density_kernel,
            ghost_clip,
            shifting,
            end_time,
            output_interval,
            layering,
            surface,
            layers,
            diag_layers,
            walls,
            fluid,
            bodies,
            initial,
            probes,
            text: None,
            id: OnceLock::new(),
            title_static: OnceLock::new(),
        })
    }

    fn ctx(&self) -> Ctx<'_> {
        Ctx {
            file: &self.file,
            l0: self.spacing,
            off: self.offset,
        }
    }

    /// Lattice site `(i, j)` at spacing `l0` (m).
    fn site(&self, i: i64, j: i64, l0: Real) -> Vec2 {
        Vec2::new(
            (i as Real + self.offset.x) * l0,
            (j as Real + self.offset.y) * l0,
        )
    }

    /// Lattice index range covering `[lo, hi]` along one axis with offset `o`.
    fn index_range(lo: Real, hi: Real, l0: Real, o: Real) -> (i64, i64) {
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
            Some(t) => super::with_line(e, t),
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
        let walls = Walls::new(&self.walls, l0, layers, diag);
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
        // Initial pressure on every fluid, wall and dummy particle.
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
                let (i0, tops) = match &profile {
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
        // Bodies.
        let mut bodies = Vec::new();
        for (k, b) in self.bodies.iter().enumerate() {
            let law = b.motion.boxed();
            let v0 = law.velocity(0.0);
            let first = p.len();
            let idx = fill_body(b, l0, self.offset, &mut p);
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
        Ok(Scene {
            particles: p,
            params,
            bodies,
            end_time: self.end_time,
        })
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
        for (k, r) in self.fluid.iter().enumerate() {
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
                        let surf = bed + w.depth + wave.eta(x);
                        let mut j = j0;
                        loop {
                            let s = self.site(i, j, l0);
                            // (The domain bound only guards against a non-finite surface.)
                            if !(s.y < surf) || s.y > self.params.domain_max.y {
                                break;
                            }
                            if s.y >= min.y {
                                let v = wave
                                    .velocity(s.x, s.y - bed)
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
        }
        Ok(())
    }
}

/// Fills a body polygon on its lattice; returns the particle indices.
fn fill_body(b: &BodyDef, l0: Real, scene_offset: Vec2, p: &mut ParticleSet) -> Vec<u32> {
    let v = &b.polygon;
    let n = v.len();
    let ccw = signed_area(v) > 0.0;
    // Wetted faces: (point, inward normal, line spacing).
    let faces: Vec<(Vec2, Vec2, Real)> = (0..n)
        .filter(|&k| !b.dry[k])
        .map(|k| {
            let (a, c) = (v[k], v[(k + 1) % n]);
            let t = (c - a).normalize();
            let inward = if ccw {
                Vec2::new(-t.y, t.x)
            } else {
                Vec2::new(t.y, -t.x)
            };
            (a, inward, orientation(t).0 * l0)
        })
        .collect();
    // The lattice: the body's own from vertex 0, or the scene's (`scene_offset`).
    let (v0, off) = match b.scene_lattice {
        true => (Vec2::zeros(), scene_offset),
        false => (v[0], b.offset),
    };
    let (lo, hi) = bbox(v);
    let (i0, i1) = CaseFile::index_range(lo.x - v0.x, hi.x - v0.x, l0, off.x);
    let (j0, j1) = CaseFile::index_range(lo.y - v0.y, hi.y - v0.y, l0, off.y);
    let mut idx = Vec::new();
    let first = p.len();
    for j in j0..=j1 {
        for i in i0..=i1 {
            let site = Vec2::new((i as Real + off.x) * l0, (j as Real + off.y) * l0);
            let r = if b.scene_lattice { site } else { v0 + site };
            if !inside_polygon(v, r) {
                continue;
            }
            let wall = faces
                .iter()
                .any(|&(a, nrm, s)| (r - a).dot(&nrm) <= s * (1.0 + 1e-9));
            idx.push(p.len() as u32);
            let kind = if wall {
                ParticleKind::Wall
            } else {
                ParticleKind::Dummy
            };
            p.push(r + b.shift, Vec2::zeros(), kind);
        }
    }
    if b.scene_lattice {
        // Wall surface: the nearest point of the wetted faces at t = 0, exact (no rounding)
        // on axis-aligned faces.
        let w: Vec<Vec2> = v.iter().map(|&q| q + b.shift).collect();
        p.set_wall_points(first, |r| {
            (0..n)
                .filter(|&k| !b.dry[k])
                .map(|k| nearest_on_segment_exact(r, w[k], w[(k + 1) % n]))
                .min_by(|a, c| (a - r).norm().total_cmp(&(c - r).norm()))
        });
    } else {
        // Wall surface: the nearest point of the wetted faces (none: unknown).
        p.set_wall_points(first, |r| {
            (0..n)
                .filter(|&k| !b.dry[k])
                .map(|k| nearest_on_segment(r, v[k], v[(k + 1) % n]))
                .min_by(|a, c| (a - r).norm().total_cmp(&(c - r).norm()))
        });
    }
    idx
}

/// [`nearest_on_segment`], computed without rounding for vertical and horizontal segments
/// (the projection keeps the other coordinate of `r`).
fn nearest_on_segment_exact(r: Vec2, a: Vec2, b: Vec2) -> Vec2 {
    if a.x == b.x {
        Vec2::new(a.x, r.y.clamp(a.y.min(b.y), a.y.max(b.y)))
    } else if a.y == b.y {
        Vec2::new(r.x.clamp(a.x.min(b.x), a.x.max(b.x)), a.y)
    } else {
        nearest_on_segment(r, a, b)
    }
}

/// One wall segment (module doc).
#[derive(Clone, Copy, Debug)]
struct Seg {
    p: Vec2,
    /// End point (m).
    b: Vec2,
    t: Vec2,
    n: Vec2,
    len: Real,
    spacing: Real,
    limit: i64,
    /// Free start / end: `Some(end point)` when the polyline ends there.
    free_start: Option<Vec2>,
    free_end: Option<Vec2>,
    horizontal: bool,
}

/// Tolerance of slab and side tests, relative to the spacing.
const TOL: Real = 1e-9;

impl Seg {
    /// Distance behind the line (m) and whether `r` lies in the slab.
    fn slab(&self, r: Vec2, l0: Real) -> (Real, bool) {
        let q = r - self.p;
        let d = q.dot(&self.n);
        let tau = q.dot(&self.t);
        let eps = TOL * l0;
        let cap = |end: Vec2, other: Vec2| -> bool {
            if self.horizontal {
                (r.x - end.x) * (other.x - end.x).signum() >= -eps
            } else {
                (r.y - end.y) * (other.y - end.y).signum() >= -eps
            }
        };
        let end = self.p + self.t * self.len;
        let ok_start = match self.free_start {
            Some(e) => cap(e, end),
            None => tau >= -eps,
        };
        let ok_end = match self.free_end {
            Some(e) => cap(e, self.p),
            None => tau <= self.len + eps,
        };
        (d, ok_start && ok_end)
    }
    fn layer(&self, d: Real) -> i64 {
        (d / self.spacing - TOL).ceil() as i64
    }
}

/// All wall segments and convex corners of a scene.
struct Walls {
    segs: Vec<Seg>,
    /// Convex joints: (segment ending at the joint, segment starting there).
    corners: Vec<(usize, usize)>,
    layers: i64,
    l0: Real,
    y_top: Real,
    lo: Vec2,
    hi: Vec2,
}

impl Walls {
    fn new(polys: &[Vec<Vec2>], l0: Real, layers: i64, diag: i64) -> Self {
        let mut segs = Vec::new();
        let mut corners = Vec::new();
        let mut pts = Vec::new();
        for poly in polys {
            let first = segs.len();
            let m = poly.len() - 1;
            for k in 0..m {
                let (a, b) = (poly[k], poly[k + 1]);
                let e = b - a;
                let len = e.norm();
                let t = e / len;
                let (f, is45) = orientation(t);
                segs.push(Seg {
                    p: a,
                    b,
                    t,
                    n: Vec2::new(t.y, -t.x),
                    len,
                    spacing: f * l0,
                    limit: if is45 { diag } else { layers },
                    free_start: (k == 0).then_some(a),
                    free_end: (k == m - 1).then_some(b),
                    horizontal: t.y.abs() < 1e-9,
                });
                if k > 0 {
                    let (ta, tb) = (segs[first + k - 1].t, t);
                    if ta.x * tb.y - ta.y * tb.x > 1e-9 {
                        corners.push((first + k - 1, first + k));
                    }
                }
            }
            pts.extend(poly.iter().copied());
        }
        let (lo, hi) = if pts.is_empty() {
            (Vec2::zeros(), Vec2::zeros())
        } else {
            bbox(&pts)
        };
        Self {
            segs,
            corners,
            layers,
            l0,
            y_top: hi.y,
            lo,
            hi,
        }
    }

    /// `(behind some wall, smallest valid layer)` of site `r`.
    fn classify(&self, r: Vec2) -> (bool, Option<i64>) {
        let eps = TOL * self.l0;
        let mut behind = false;
        let mut best: Option<i64> = None;
        let mut take = |l: i64| best = Some(best.map_or(l, |b: i64| b.min(l)));
        let info: Vec<(Real, bool)> = self.segs.iter().map(|s| s.slab(r, self.l0)).collect();
        for (s, &(d, in_slab)) in self.segs.iter().zip(&info) {
            if in_slab && d > eps {
                behind = true;
                let l = s.layer(d);
                if l <= s.limit {
                    take(l);
                }
            }
        }
        for &(a, b) in &self.corners {
            let (sa, sb) = (&self.segs[a], &self.segs[b]);
            let qa = r - sa.p;
            let qb = r - sb.p;
            let (ta, tb) = (qa.dot(&sa.t), qb.dot(&sb.t));
            let (da, db) = (info[a].0, info[b].0);
            if ta > sa.len + eps && tb < -eps && da > eps && db > eps {
                behind = true;
                let (la, lb) = (sa.layer(da), sb.layer(db));
                if la <= sa.limit && lb <= sb.limit {
                    take(la.max(lb));
                }
            }
        }
        (behind, best)
    }

    fn behind(&self, r: Vec2) -> bool {
        !self.segs.is_empty() && self.classify(r).0
    }

    /// Appends the wall and dummy particles, row by row (j outer, i inner).
    fn fill(&self, cf: &CaseFile, l0: Real, p: &mut ParticleSet) {
        if self.segs.is_empty() {
            return;
        }
        let margin = (self
            .layers
            .max(self.segs.iter().map(|s| s.limit).max().unwrap_or(0))
            + 1) as Real
            * l0;
        let (i0, i1) =
            CaseFile::index_range(self.lo.x - margin, self.hi.x + margin, l0, cf.offset.x);
        let (j0, j1) =
            CaseFile::index_range(self.lo.y - margin, self.hi.y + margin, l0, cf.offset.y);
        let first = p.len();
        match cf.layering {
            Layering::PerWall => {
                for j in j0..=j1 {
                    for i in i0..=i1 {
                        let r = cf.site(i, j, l0);
                        if let (_, Some(l)) = self.classify(r) {
                            let kind = if l == 1 {
                                ParticleKind::Wall
                            } else {
                                ParticleKind::Dummy
                            };
                            p.push(r, Vec2::zeros(), kind);
                        }
                    }
                }
            }
            Layering::Reach => {
                let l = self.layers;
                // Fluid-region flags on the box widened by the reach.
                let (w, h) = (
                    (i1 - i0 + 1 + 2 * l) as usize,
                    (j1 - j0 + 1 + 2 * l) as usize,
                );
                let mut fluid = vec![false; w * h];
                for jj in 0..h {
                    for ii in 0..w {
                        let r = cf.site(i0 - l + ii as i64, j0 - l + jj as i64, l0);
                        fluid[jj * w + ii] = r.y < self.y_top && !self.classify(r).0;
                    }
                }
                let is_fluid = |i: i64, j: i64| -> bool {
                    let (ii, jj) = (i - i0 + l, j - j0 + l);
                    ii >= 0
                        && jj >= 0
                        && (ii as usize) < w
                        && (jj as usize) < h
                        && fluid[jj as usize * w + ii as usize]
                };
                for j in j0..=j1 {
                    for i in i0..=i1 {
                        let r = cf.site(i, j, l0);
                        if r.y >= self.y_top {
                            continue;
                        }
                        let Some(kind) = crate::geometry::solid_site_kind(i, j, l, is_fluid) else {
                            continue;
                        };
                        p.push(r, Vec2::zeros(), kind);
                    }
                }
            }
        }
        match cf.surface {
            // Wall surface: the nearest point of the wall polylines (the physical walls).
            Surface::Segments => p.set_wall_points(first, |r| {
                self.segs
                    .iter()
                    .map(|s| nearest_on_segment(r, s.p, s.p + s.t * s.len))
                    .min_by(|a, c| (a - r).norm().total_cmp(&(c - r).norm()))
            }),
            // The nearest point of the convex region in front of every wall line.
            Surface::Lines => {
                let planes = self.planes();
                p.set_wall_points(first, |r| nearest_in_half_planes(r, &planes))
            }
        }
    }

    /// The half-planes of the fluid side of every segment, in polyline order: the segment's
    /// lower end (left end, if horizontal) and its unit normal toward the fluid, exact for
    /// axis-aligned (`(+-1, 0)`, `(0, +-1)`) and 45-degree (`(+-sqrt(1/2), +-sqrt(1/2))`)
    /// segments, so that lattice-aligned walls give bit-identical surfaces at any spacing.
    fn planes(&self) -> Vec<(Vec2, Vec2)> {
        let eps = 1e-9;
        let s2 = (0.5 as Real).sqrt();
        self.segs
            .iter()
            .map(|s| {
                let (a, b) = (s.p, s.b);
                let p = if a.y < b.y || (a.y == b.y && a.x <= b.x) {
                    a
                } else {
                    b
                };
                let t = s.t;
                let n = if t.x.abs() < eps {
                    Vec2::new(-t.y.signum(), 0.0)
                } else if t.y.abs() < eps {
                    Vec2::new(0.0, t.x.signum())
                } else if (t.x.abs() - t.y.abs()).abs() < eps {
                    Vec2::new(-t.y.signum() * s2, t.x.signum() * s2)
                } else {
                    Vec2::new(-t.y, t.x)
                };
                (p, n)
            })
            .collect()
    }
}

fn polygon(
    c: &Ctx,
    path: &str,
    vs: &[Point],
    inside: &dyn Fn(&str, Vec2) -> R<()>,
) -> R<Vec<Vec2>> {
    if vs.len() < 3 {
        return c.err(
            path,
            format!("expected at least three vertices, got {}", vs.len()),
        );
    }
    let mut v = Vec::new();
    for (m, p) in vs.iter().enumerate() {
        let pp = format!("{path}[{m}]");
        let q = c.point(&pp, *p)?;
        inside(&pp, q)?;
        v.push(q);
    }
    let (lo, hi) = bbox(&v);
    let scale = (hi - lo).norm();
    if !(signed_area(&v).abs() > 1e-12 * scale * scale) {
        return c.err(
            path,
            "expected a polygon of positive area, got a degenerate one",
        );
    }
    Ok(v)
}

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

fn motion(c: &Ctx, path: &str, m: &MotionSpec, base_dir: &Path) -> R<MotionDef> {
    let set = [
        ("coefficients", m.coefficients.is_some()),
        ("direction", m.direction.is_some()),
        ("stop_drop", m.stop_drop.is_some()),
        ("stop_ramp", m.stop_ramp.is_some()),
        ("file", m.file.is_some()),
    ];
    match m.kind.as_str() {
        "polynomial" => {
            c.only(
                path,
                "polynomial",
                &set,
                &["coefficients", "direction", "stop_drop", "stop_ramp"],
            )?;
            let coeffs = c.require(
                &format!("{path}.coefficients"),
                &m.coefficients,
                "polynomial",
            )?;
            if coeffs.is_empty() || coeffs.len() > 16 {
                return c.err(
                    format!("{path}.coefficients"),
                    format!("expected 1 to 16 coefficients, got {}", coeffs.len()),
                );
            }
            for (k, v) in coeffs.iter().enumerate() {
                c.finite(&format!("{path}.coefficients[{k}]"), *v, "coefficient")?;
            }
            let dir = c.vector(
                &format!("{path}.direction"),
                c.require(&format!("{path}.direction"), &m.direction, "polynomial")?,
            )?;
            let mut law = PolynomialAlongLine::new(coeffs, dir).or_else(|e| {
                c.err(
                    format!("{path}.direction"),
                    format!("expected a direction pointing downward: {e}"),
                )
            })?;
            match (m.stop_drop, m.stop_ramp) {
                (None, None) => {}
                (Some(z), Some(ramp)) => {
                    let z = c.finite(&format!("{path}.stop_drop"), z, "drop in m")?;
                    let ramp =
                        c.positive(&format!("{path}.stop_ramp"), ramp, "ramp duration in s")?;
                    law = law.with_stop(z, ramp).or_else(|e| {
                        c.err(
                            format!("{path}.stop_drop"),
                            format!("cannot stop there: {e}"),
                        )
                    })?;
                }
                (Some(_), None) => {
                    return c.err(
                        format!("{path}.stop_ramp"),
                        "missing: required with stop_drop",
                    )
                }
                (None, Some(_)) => {
                    return c.err(
                        format!("{path}.stop_drop"),
                        "missing: required with stop_ramp",
                    )
                }
            }
            Ok(MotionDef::Polynomial(law))
        }
        "csv" => {
            c.only(path, "csv", &set, &["file"])?;
            let f = c.require(&format!("{path}.file"), &m.file, "csv")?;
            let full = base_dir.join(&f);
            let text = std::fs::read_to_string(&full).or_else(|e| {
                c.err(
                    format!("{path}.file"),
                    format!("cannot read '{}': {e}", full.display()),
                )
            })?;
            let traj = CsvTrajectory::parse(&text)
                .or_else(|e| c.err(format!("{path}.file"), format!("'{}': {e}", full.display())))?;
            Ok(MotionDef::Csv(traj))
        }
        o => c.err(
            format!("{path}.kind"),
            format!("expected \"polynomial\" or \"csv\", got \"{o}\""),
        ),
    }
}

fn times(c: &Ctx, path: &str, t: &Option<Vec<f64>>, kind: &str) -> R<Vec<Real>> {
    let mut v = c.require(path, t, kind)?;
    if v.is_empty() {
        return c.err(path, "expected at least one time in s");
    }
    for (k, x) in v.iter().enumerate() {
        c.non_negative(&format!("{path}[{k}]"), *x, "time in s")?;
    }
    v.sort_by(|a, b| a.total_cmp(b));
    Ok(v)
}

fn probe(c: &Ctx, path: &str, p: &ProbeSpec, inside: &dyn Fn(&str, Vec2) -> R<()>) -> R<ProbeDef> {
    let set = [
        ("point", p.point.is_some()),
        ("x", p.x.is_some()),
        ("gauges", p.gauges.is_some()),
        ("times", p.times.is_some()),
        ("segment", p.segment.is_some()),
        ("band", p.band.is_some()),
        ("range", p.range.is_some()),
        ("dx", p.dx.is_some()),
    ];
    let name = p.name.clone();
    let kind = p.kind.as_str();
    let f = |s: &str| format!("{path}.{s}");
    Ok(match kind {
        "pressure" => {
            c.only(path, kind, &set, &["name", "point"])?;
            let q = c.point(&f("point"), c.require(&f("point"), &p.point, kind)?)?;
            inside(&f("point"), q)?;
            ProbeDef::Pressure { name, point: q }
        }
        "pressure-profile" => {
            c.only(path, kind, &set, &["name", "x", "times"])?;
            let x = c.coord(&f("x"), c.require(&f("x"), &p.x, kind)?, 0, "x in m")?;
            ProbeDef::PressureProfile {
                name,
                x,
                times: times(c, &f("times"), &p.times, kind)?,
            }
        }
        "elevation" => {
            c.only(path, kind, &set, &["name", "gauges"])?;
            let g = c.require(&f("gauges"), &p.gauges, kind)?;
            if g.is_empty() || g.len() > 1000 {
                return c.err(
                    f("gauges"),
                    format!("expected 1 to 1000 gauge positions, got {}", g.len()),
                );
            }
            for (k, x) in g.iter().enumerate() {
                c.finite(&format!("{path}.gauges[{k}]"), *x, "x in m")?;
            }
            ProbeDef::Elevation { name, gauges: g }
        }
        "runup" => {
            c.only(path, kind, &set, &["name", "segment", "band"])?;
            let s = c.require(&f("segment"), &p.segment, kind)?;
            if s.len() != 2 {
                return c.err(
                    f("segment"),
                    format!("expected two points [[x0, y0], [x1, y1]], got {}", s.len()),
                );
            }
            let a = c.point(&format!("{path}.segment[0]"), s[0])?;
            let b = c.point(&format!("{path}.segment[1]"), s[1])?;
            if !((b - a).norm() > 0.0) {
                return c.err(f("segment"), "expected two distinct points");
            }
            let band = match p.band {
                Some(v) => c.positive(&f("band"), v, "band in spacings")?,
                None => 1.5,
            };
            ProbeDef::RunUp { name, a, b, band }
        }
        "surface-profile" => {
            c.only(path, kind, &set, &["name", "times", "range", "dx"])?;
            let r = c.require(&f("range"), &p.range, kind)?;
            let (x0, x1) = (
                c.finite(&f("range"), r[0], "x in m")?,
                c.finite(&f("range"), r[1], "x in m")?,
            );
            if !(x1 > x0) {
                return c.err(
                    f("range"),
                    format!("expected [x_start, x_end] with x_end > x_start, got {r:?}"),
                );
            }
            let dx = c.positive(&f("dx"), c.require(&f("dx"), &p.dx, kind)?, "spacing in m")?;
            if (x1 - x0) / dx > 1e5 {
                return c.err(
                    f("dx"),
                    format!(
                        "expected at most 1e5 profile points, got {:.3e}",
                        (x1 - x0) / dx
                    ),
                );
            }
            ProbeDef::SurfaceProfile {
                name,
                times: times(c, &f("times"), &p.times, kind)?,
                range: (x0, x1),
                dx,
            }
        }
        "extent" => {
            c.only(path, kind, &set, &["name"])?;
            ProbeDef::Extent { name }
        }
        "snapshots" => {
            c.only(path, kind, &set, &["name", "times"])?;
            ProbeDef::Snapshots {
                name,
                times: times(c, &f("times"), &p.times, kind)?,
            }
        }
        o => {
            return c.err(
                f("kind"),
                format!(
                    "expected one of \"pressure\", \"pressure-profile\", \"elevation\", \"runup\", \
                     \"surface-profile\", \"extent\", \"snapshots\", got \"{o}\""
                ),
            )
        }
    })
}

impl Case for CaseFile {
    fn id(&self) -> &'static str {
        self.id
            .get_or_init(|| Box::leak(self.name.clone().into_boxed_str()))
    }
    fn title(&self) -> &'static str {
        self.title_static
            .get_or_init(|| Box::leak(self.title.clone().into_boxed_str()))
    }
    fn build(&self, resolution: Real) -> Result<Scene, CaseError> {
        Ok(self.build_scene(resolution)?)
    }
    fn sweep(&self) -> Vec<(String, Box<dyn Case>)> {
        self.members
            .iter()
            .map(|(label, m)| {
                let c: Box<dyn Case> = Box::new(m.clone());
                (format!("[{label}]"), c)
            })
            .collect()
    }
    fn adjust_params(&self, params: &mut SolverParams) {
        if let Some(s) = self.source {
            params.ppe.source = s;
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
    }
    fn probes(&self, scene: &Scene) -> Vec<Box<dyn Probe>> {
        let level = self.initial.level();
        let l0 = scene.params.l0;
        let dt = self.output_interval;
        self.probes
            .iter()
            .map(|p| -> Box<dyn Probe> {
                match p {
                    ProbeDef::Pressure { name, point } => {
                        Box::new(WallPressure::new(name, point.x, point.y))
                    }
                    ProbeDef::PressureProfile { name, x, times } => {
                        Box::new(ColumnProfile::new(name, *x, times.clone()))
                    }
                    ProbeDef::Elevation { name, gauges } => {
                        Box::new(ElevationProbe::new(name, gauges.clone(), level, dt))
                    }
                    ProbeDef::RunUp { name, a, b, band } => {
                        Box::new(RunUpLine::new(name, *a, *b, band * l0, level, dt))
                    }
                    ProbeDef::SurfaceProfile {
                        name,
                        times,
                        range,
                        dx,
                    } => Box::new(SurfaceProfile::new(name, times.clone(), *range, *dx, level)),
                    ProbeDef::Extent { name } => Box::new(ExtentProbe::new(name, dt)),
                    ProbeDef::Snapshots { name, times } => Box::new(Renamed {
                        inner: Snapshots::new(times.clone()),
                        from: "snapshot_".into(),
                        to: format!("{name}_"),
                    }),
                }
            })
            .collect()
    }
    fn metrics(&self, _params: &SolverParams, _end: Real, tables: &[ProbeTable]) -> Vec<Metric> {
        let src = format!("case file {}", self.file);
        let sfx = &self.suffix;
        let col = |name: &str, c: &str| -> Vec<Real> {
            tables
                .iter()
                .find(|t| t.name == name)
                .and_then(|t| t.column(c))
                .unwrap_or_default()
        };
        let finite_max = |v: &[Real]| -> Option<(usize, Real)> {
            v.iter()
                .copied()
                .enumerate()
                .filter(|(_, x)| x.is_finite())
                .fold(None, |a, (i, x)| match a {
                    Some((_, b)) if b >= x => a,
                    _ => Some((i, x)),
                })
        };
        let mut out = Vec::new();
        for p in &self.probes {
            match p {
                ProbeDef::Pressure { name, .. } => {
                    let v = col(name, "p");
                    if !v.is_empty() {
                        let mean = v.iter().sum::<Real>() / v.len() as Real;
                        out.push(Metric::plain(
                            &format!("{name}_mean{sfx}"),
                            mean,
                            "Pa",
                            &src,
                        ));
                        if let Some((_, m)) = finite_max(&v) {
                            out.push(Metric::plain(&format!("{name}_max{sfx}"), m, "Pa", &src));
                        }
                    }
                }
                ProbeDef::Elevation { name, gauges } => {
                    for x in gauges {
                        let v = col(name, &format!("eta_x{x:.2}"));
                        if let Some((_, m)) = finite_max(&v) {
                            out.push(Metric::plain(
                                &format!("{name}_max[x={x:.2}]{sfx}"),
                                m,
                                "m",
                                &src,
                            ));
                        }
                    }
                }
                ProbeDef::RunUp { name, .. } => {
                    let r = col(name, "runup");
                    let t = col(name, "t");
                    if let Some((k, m)) = finite_max(&r) {
                        out.push(Metric::plain(&format!("{name}_max{sfx}"), m, "m", &src));
                        out.push(Metric::plain(
                            &format!("{name}_t_max{sfx}"),
                            t[k],
                            "s",
                            &src,
                        ));
                    }
                }
                ProbeDef::Extent { name } => {
                    if let Some((_, m)) = finite_max(&col(name, "x_max")) {
                        out.push(Metric::plain(&format!("{name}_x_max{sfx}"), m, "m", &src));
                    }
                }
                _ => {}
            }
        }
        out
    }
}
