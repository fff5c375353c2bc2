//! Landslide-generated wave: a rigid wedge sliding down a 45-degree slope into still water
//! (paper section 5.4, Eq. 36, Figs. 11-13, Table 1; Heinrich 1992; numerics guide 7).
//!
//! The scene is built by the case-file loader from the shipped `mps-cases/cases/landslide.toml`
//! ([`CASE_FILE`], compiled in); [`Landslide::rust_scene`] is the former Rust builder, kept
//! as the bit-identical twin the tests compare with. The probes ([`Layout`] describes the
//! same geometry for them) and metrics below are Rust.
//!
//! * **Geometry.** Still depth h = 0.4 m, bed `y = 0`; a 45-degree slope at the left end,
//!   surface `x + y = h`, so **x = 0 is the still-water shoreline** and the slope toe is at
//!   x = h = 0.4 m; vertical right wall at `x = L ~ 6 m` (the paper's "channel 6 m long",
//!   measured here from the shoreline; `L = (i_right - 1/2) l0` is the nearest half-spacing
//!   plane, 6.015 m at the paper resolution). Particles sit on the lattice
//!   `(i l0, (j + 1/2) l0)` ([`site_diag`]): the slope line then runs half-way between two
//!   site diagonals, the slope is the lattice-aligned staircase of the sites below it
//!   ([`Slope45Channel`]: 1 wall diagonal + 4 dummy diagonals, one more than the largest
//!   `|di| + |dj|` = 4 inside re_lap = 3.1 l0; 1 wall + 3 dummy rows under the bed and behind
//!   the right wall), and every fluid and wall particle next to the submerged slope sees the
//!   lattice number density at both radii.
//! * **Wedge.** Right-isosceles, legs 0.5 m (the paper's 0.5 m x 0.5 m triangle): hypotenuse
//!   on the slope, vertical front face, horizontal top ([`Wedge45`]). Wall particles in the
//!   layer along the front and top faces, dummies inside. Its lower face lies exactly on the
//!   slope surface (its sites are the diagonals `i + j >= rows`, the slope's `i + j < rows`)
//!   and it moves along `e = (1, -1)/sqrt 2`, which keeps every particle on its diagonal: the
//!   wedge never overlaps the slope's wall/dummy layers and no fluid is trapped between the
//!   two, so no fluid particle sees two dummy layers (numerics guide 5, "overlapping solids")
//!   with the present stepper. What remains is the along-slope offset between the wedge and
//!   slope diagonals (they are `l0/sqrt 2` apart), and the slope's wall particles covered by
//!   the wedge stay PPE unknowns; the stepper change that would turn covered slope particles
//!   into dummies is described in the landslide report.
//! * **Motion (Eq. 36, guide F7).** Vertical drop `z(t) = 0.87 t^2 + 0.2321 t - 0.0048` with
//!   the paper's own time (no shift), `z = 0` being the position with the wedge's lowest point
//!   (front toe) at the still-water level. At t = 0 the toe is therefore 4.8 mm above the
//!   water ("just above the initial free surface"), the wedge starts impulsively in air at
//!   0.232 m/s and enters the water at t = 0.0193 s at 0.266 m/s. Displacement
//!   `(z(t) - z(0)) (1, -1)` ([`PolynomialAlongLine`]), set from the law at every step.
//!   **Stop:** the toe reaches the bed at z = h (t = 0.562 s, 1.21 m/s by Eq. 36); the law
//!   instead decelerates linearly over [`STOP_RAMP`] = 0.04 s, starting where
//!   `z + v ramp/2 = h`, so the wedge rests with its toe exactly at the slope toe
//!   (t_rest ~ 0.58 s, deceleration ~ 30 m/s^2). The wedge acceleration enters the dummy
//!   coupling of the PPE and the dummy pressure (Adami et al. 2012).
//! * **Initial state.** Still water at rest with hydrostatic pressure. The paper says the case
//!   was initialised with the Eq. 29 solitary profile and the Eq. 30 velocity: that contradicts
//!   Heinrich's experiment, where the slide generates the wave in water at rest (guide F5);
//!   we start from rest.
//! * **Resolution.** The paper used 2444 particles. `l0 = h/13 = 0.0308 m` gives 2457 fluid
//!   particles (2.326 m^2 of water), the closest whole number of rows; `--resolution F` uses
//!   `round(13 F)` rows. dt_max = 0.003 s (the paper's), Courant 0.2, gravity-wave limit with
//!   `sqrt(g h)`.
//!
//! Measurements ([`LandslideProbe`]), on the connected fluid ([`connected_fluid`]: flood fill
//! from the bed, `n >= 0.5 n0`, so splash is excluded):
//! * **Method A** (number-density profile, guide 7): on the vertical line x, the highest y
//!   where `n(x, y) = sum_j w(|(x, y) - r_j|)` (re = 2.1 l0) rises to `0.5 n0`, scanned from
//!   above in steps of l0/8 and refined by bisection. On a flat lattice surface this level
//!   lies 0.78 l0 above the top particle centres, i.e. [`method_a_lattice_offset`] = 0.28 l0
//!   above the surface plane `y_top + l0/2` of the project's convention; that lattice offset
//!   (computed from the lattice sum, not fitted) is subtracted so still water reads
//!   `eta_A = 0`, like method B.
//! * **Method B**: the highest connected particle with `|x_i - x| < l0/2`, plus l0/2.
//! * Tables: `eta_t0.60`, `eta_t1.00`, `eta_t1.50` (x [m], eta_A [m], eta_B [m]) on the fixed
//!   grid x = -0.5, -0.48, ... m (rows where both methods find water); `gauges` (t, eta_A and
//!   eta_B at [`GAUGE_X`]) every [`OUTPUT_DT`]; `volume` (t, water area, relative change; the
//!   first row is the initial state); `wedge` (every step: drop measured on the wedge
//!   particles, the law's drop, the raw Eq. 36 drop without the stop, and the position error).
//! * **Water area**: `sum_x max(0, y_A(x) - y_solid(x)) dx` over columns of width l0/2, with
//!   `y_solid` the bed/slope surface or, over the wedge, its top face; equal to the area under
//!   eta above the bed minus the submerged wedge area.
//!
//! Metrics: `volume_change_rel` (water area at the last output against the initial state,
//! same method), `wedge_position_error_max` (max over steps of |mean particle displacement -
//! law displacement|: a kinematics check, ~1e-16), `eta_rel_error[t=0.6]` etc. only when
//! `reference-data/heinrich_1992/eta.csv` exists ([`load_reference`]); and, from two runs at
//! resolution 1 and 2, [`eta_self_convergence`] gives `eta_self_convergence_rel[t=0.6]` etc.
//! (a single run omits it).

use crate::casefile::{self, CaseFile};
use crate::geometry::{
    diagonal_layers, hydrostatic_pressure, site_diag, solid_layers, Slope45Channel, Wedge45,
};
use crate::measure::connected_fluid;
use crate::probes::{Probe, ProbeTable};
use crate::{Case, CaseError, Metric, Scene};
use mps_core::body::{MotionLaw, PolynomialAlongLine, RigidBody};
use mps_core::io::checkpoint::{DecodeError, Decoder, Encoder};
use mps_core::math::{Real, Vec2};
use mps_core::weight::{LatticeSums, Standard, WeightFn};
use mps_core::{ParticleKind, ParticleSet, Simulation, SolverParams};
use std::path::{Path, PathBuf};

/// Still-water depth h (m).
pub const DEPTH: Real = 0.4;
/// Channel length from the shoreline to the right wall (m).
pub const LENGTH: Real = 6.0;
/// Wedge leg (m).
pub const WEDGE_LEG: Real = 0.5;
/// Rows in the depth at the paper resolution (`l0 = h/13`, 2457 fluid particles).
pub const ROWS_PAPER: i64 = 13;
/// Eq. 36 coefficients of the vertical drop (m, m/s, m/s^2), ascending powers.
pub const EQ36: [Real; 3] = [-0.0048, 0.2321, 0.87];
/// Duration of the stop ramp (s).
pub const STOP_RAMP: Real = 0.04;
/// Default end time (s).
pub const END_TIME: Real = 1.5;
/// Times of the surface profiles (s), paper Fig. 12 and Table 1.
pub const PROFILE_TIMES: [Real; 3] = [0.6, 1.0, 1.5];
/// Gauge positions (m from the shoreline).
pub const GAUGE_X: [Real; 4] = [0.8, 1.2, 2.0, 3.0];
/// Output interval of the gauges and the water area (s).
pub const OUTPUT_DT: Real = 0.02;
/// Spacing of the profile grid (m).
pub const PROFILE_DX: Real = 0.02;
/// First x of the profile grid (m) (up the slope, for the run-up tongue).
pub const PROFILE_X0: Real = -0.5;
/// Last x of the profile grid (m).
pub const PROFILE_X1: Real = 5.9;
/// Height of the right wall above the bed (m).
pub const RIGHT_WALL_HEIGHT: Real = 1.0;
/// Number-density level of method A, as a fraction of n0.
pub const METHOD_A_LEVEL: Real = 0.5;

/// Name of the profile table at time `t`: `eta_t0.60`.
pub fn profile_name(t: Real) -> String {
    format!("eta_t{t:.2}")
}

/// Metric key with the time suffix: `name[t=0.6]`.
pub fn time_key(name: &str, t: Real) -> String {
    format!("{name}[t={t:.1}]")
}

/// The Eq. 36 law as run: paper time, drop 0 with the toe at the still-water level, ramp stop
/// with the toe at the bed (drop = h).
pub fn motion_law() -> PolynomialAlongLine {
    PolynomialAlongLine::new(EQ36.to_vec(), Vec2::new(1.0, -1.0))
        .and_then(|m| m.with_stop(DEPTH, STOP_RAMP))
        .expect("Eq. 36 reaches the bed")
}

/// Geometry of one resolution.
#[derive(Clone, Copy, Debug)]
pub struct Layout {
    /// Spacing (m).
    pub l0: Real,
    /// The channel.
    pub channel: Slope45Channel,
    /// The wedge in its lattice reference position (toe at `h + l0/2`).
    pub wedge: Wedge45,
    /// Shift of the wedge from the reference to its t = 0 position (m).
    pub shift: Vec2,
}

impl Layout {
    /// The layout for `rows` rows in the depth, radii `re_max` (multiple of l0).
    pub fn new(rows: i64, re_max: Real) -> Self {
        let l0 = DEPTH / rows as Real;
        let layers = solid_layers(re_max);
        let diag_layers = diagonal_layers(re_max);
        let i_right = (LENGTH / l0 + 0.5).round() as i64;
        let z0 = motion_law().drop_at(0.0).0;
        let channel = Slope45Channel {
            rows,
            i_right,
            layers,
            diag_layers,
            right_top: (RIGHT_WALL_HEIGHT / l0).ceil() as i64,
            slope_top: ((DEPTH - z0 + WEDGE_LEG + 0.1) / l0).ceil() as i64,
        };
        let wedge = Wedge45 {
            rows,
            i_front: -1,
            leg: WEDGE_LEG,
        };
        // Toe at t = 0: h - z(0) (4.8 mm above the water); reference toe: h + l0/2.
        let sigma = wedge.toe_y(l0) - (DEPTH - z0);
        Self {
            l0,
            channel,
            wedge,
            shift: sigma * Vec2::new(1.0, -1.0),
        }
    }

    /// Front face x and top face y of the wedge after a displacement `d` from t = 0 (m).
    pub fn wedge_faces(&self, d: Vec2) -> (Real, Real) {
        (
            self.wedge.front_x(self.l0) + self.shift.x + d.x,
            self.wedge.top_y(self.l0) + self.shift.y + d.y,
        )
    }

    /// Height of the toe at t = 0 (m).
    pub fn initial_toe_y(&self) -> Real {
        self.wedge.toe_y(self.l0) + self.shift.y
    }

    /// Top of the solid (bed, slope or wedge top) at `x` for wedge displacement `d` (m).
    pub fn solid_top(&self, x: Real, d: Vec2) -> Real {
        let (xf, yt) = self.wedge_faces(d);
        let b = self.channel.bottom(self.l0, x);
        if x <= xf && x >= xf - WEDGE_LEG {
            b.max(yt)
        } else {
            b
        }
    }
}

fn rows(resolution: Real) -> Result<i64, CaseError> {
    let n = (ROWS_PAPER as Real * resolution).round() as i64;
    if n < 4 {
        return Err(CaseError::InvalidOption(format!(
            "resolution {resolution} gives fewer than 4 particle rows in the depth"
        )));
    }
    Ok(n)
}

/// The landslide case.
#[derive(Clone, Debug)]
pub struct Landslide {
    /// Folder of the Heinrich (1992) reference data (`eta.csv`).
    pub reference_dir: PathBuf,
}

impl Default for Landslide {
    fn default() -> Self {
        Self {
            reference_dir: default_reference_dir(),
        }
    }
}

/// `reference-data/heinrich_1992` of the workspace.
pub fn default_reference_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../reference-data/heinrich_1992")
}

impl Case for Landslide {
    fn id(&self) -> &'static str {
        "landslide"
    }
    fn title(&self) -> &'static str {
        "Landslide-generated wave: wedge on a 45-degree slope (paper section 5.4)"
    }
    fn build(&self, resolution: Real) -> Result<Scene, CaseError> {
        rows(resolution)?;
        Ok(Self::case_file()?.build_scene(resolution)?)
    }
    fn probes(&self, scene: &Scene) -> Vec<Box<dyn Probe>> {
        self.probes_of(scene)
    }
    fn metrics(&self, params: &SolverParams, end: Real, tables: &[ProbeTable]) -> Vec<Metric> {
        self.metrics_of(params, end, tables)
    }
}

/// The shipped case file `mps-cases/cases/landslide.toml` (compiled in): the scene of
/// [`Landslide`] is built from it by the case-file loader.
pub const CASE_FILE: &str = include_str!("../cases/landslide.toml");

impl Landslide {
    /// The shipped case file, loaded.
    pub fn case_file() -> Result<CaseFile, CaseError> {
        Ok(casefile::shipped("landslide.toml", CASE_FILE)?)
    }

    /// The scene built directly with the Rust geometry builders: the naive twin of the
    /// shipped file, kept for the test that the two are bit-identical
    /// (`tests/builtin_files.rs`).
    pub fn rust_scene(&self, resolution: Real) -> Result<Scene, CaseError> {
        let rows = rows(resolution)?;
        let mut params = SolverParams {
            l0: DEPTH / rows as Real,
            ..Default::default()
        };
        let l0 = params.l0;
        let re_max = params.radii.laplacian.max(params.radii.number_density);
        let lay = Layout::new(rows, re_max);
        let mut p = ParticleSet::new();
        lay.channel.build(l0, &mut p);
        lay.channel.fill_still_water(l0, &mut p);
        let g = -params.gravity.y;
        hydrostatic_pressure(&mut p, params.rho, g, |_| DEPTH - 0.5 * l0);
        let law = motion_law();
        let idx = lay.wedge.build(l0, lay.shift, &mut p);
        let v0 = law.velocity(0.0);
        for &q in &idx {
            p.vel[q as usize] = v0;
            p.pressure[q as usize] = 0.0;
        }
        let rest: Vec<Vec2> = idx.iter().map(|&q| p.pos[q as usize]).collect();
        let pad = (lay.channel.layers as Real + 2.0) * l0;
        let x_left = site_diag(
            rows - lay.channel.slope_top - lay.channel.diag_layers,
            0,
            l0,
        )
        .x;
        params.domain_min = Vec2::new(x_left - pad, -pad);
        params.domain_max = Vec2::new(lay.channel.right_wall_x(l0) + pad, 4.0);
        params.time.dt_max = 0.003;
        params.time.wave_speed = (g * DEPTH).sqrt();
        Ok(Scene {
            particles: p,
            params,
            bodies: vec![RigidBody {
                particles: idx,
                rest,
                motion: Box::new(law),
            }],
            end_time: END_TIME,
        })
    }

    fn probes_of(&self, scene: &Scene) -> Vec<Box<dyn Probe>> {
        // The field at 1 s for the paper's Fig. 13.
        vec![
            Box::new(LandslideProbe::new(scene)),
            Box::new(crate::probes::Snapshots::new(vec![1.0])),
        ]
    }
    fn metrics_of(&self, _params: &SolverParams, _end: Real, tables: &[ProbeTable]) -> Vec<Metric> {
        let mut out = Vec::new();
        if let Some(v) = tables.iter().find(|t| t.name == "volume") {
            let a = v.column("area").unwrap_or_default();
            if a.len() >= 2 && a[0] > 0.0 && a.iter().all(|x| x.is_finite()) {
                out.push(Metric::plain(
                    "volume_change_rel",
                    (a[a.len() - 1] - a[0]) / a[0],
                    "1",
                    "water area (method A surface minus bed, slope and wedge) at the last output vs t = 0",
                ));
            }
        }
        if let Some(w) = tables.iter().find(|t| t.name == "wedge") {
            let e = w.column("error").unwrap_or_default();
            if !e.is_empty() && e.iter().all(|x| x.is_finite()) {
                out.push(Metric::plain(
                    "wedge_position_error_max",
                    e.iter().copied().fold(0.0, Real::max),
                    "m",
                    "max over steps of |mean wedge-particle displacement - Eq. 36 law (with stop)|",
                ));
            }
        }
        if let Ok(reference) = load_reference(&self.reference_dir) {
            out.extend(eta_rel_errors(&reference, tables));
        }
        out
    }
}

/// Number density at `y` on the vertical line through `x` from `pts` (kernel radius `re`).
fn nd(pts: &[Vec2], x: Real, y: Real, re: Real) -> Real {
    pts.iter()
        .map(|p| Standard::w(((p.x - x).powi(2) + (p.y - y).powi(2)).sqrt(), re))
        .sum()
}

/// Method A on the points `pts` (already restricted to `|x_j - x| < re`): the highest y where
/// the number density reaches `level` (absolute), or `None`.
///
/// The density at a height sums over the points of a window of heights around it (those
/// within `re` of the window, in the order of `pts`), refilled as the scan moves down: a point
/// farther than `re` from the evaluation height adds an exact `0.0` (`Standard::w`), so the
/// sum has the bits of the sum over every point (test
/// `method_a_window_equals_the_sum_over_every_point`) and each evaluation reads a few rows of
/// the column instead of all of them.
pub fn method_a_crossing(pts: &[Vec2], x: Real, re: Real, level: Real, l0: Real) -> Option<Real> {
    if pts.is_empty() {
        return None;
    }
    let (lo, hi) = pts
        .iter()
        .fold((Real::INFINITY, Real::NEG_INFINITY), |(a, b), p| {
            (a.min(p.y), b.max(p.y))
        });
    let step = l0 / 8.0;
    // Heights a window serves, and the margin by which its points reach beyond it: a point
    // outside satisfies |y_j - y| >= re (1 + 1e-6) for every height y of the window, so its
    // computed distance is at least re despite rounding.
    let span = re;
    let reach = re * (1.0 + 1e-6);
    let mut near: Vec<Vec2> = Vec::new();
    let mut window_lo = Real::INFINITY;
    let mut y = hi + re;
    while y > lo - re {
        let y_next = y - step;
        if y_next < window_lo {
            // The window [y_next - span, y] holds the scan's next heights and the whole
            // bisection interval of any crossing found in them (which keeps only the points
            // within `re` of that interval).
            window_lo = y_next - span;
            let (bottom, top) = (window_lo - reach, y + reach);
            near.clear();
            near.extend(pts.iter().copied().filter(|p| p.y > bottom && p.y < top));
        }
        if nd(&near, x, y_next, re) >= level {
            // The bisection's heights lie in [y_next, y]: its own, smaller window.
            let (bottom, top) = (y_next - reach, y + reach);
            near.retain(|p| p.y > bottom && p.y < top);
            let (mut a, mut b) = (y_next, y); // n(a) >= level > n(b)
            for _ in 0..40 {
                let m = 0.5 * (a + b);
                if nd(&near, x, m, re) >= level {
                    a = m;
                } else {
                    b = m;
                }
            }
            return Some(0.5 * (a + b));
        }
        y = y_next;
    }
    None
}

/// Height of the method-A level above the surface plane `y_top + l0/2` of a flat lattice
/// surface (m): the average over a line through a column and one half-way between two.
pub fn method_a_lattice_offset(l0: Real, re: Real, level: Real) -> Real {
    let mut sum = 0.0;
    for xg in [0.0, 0.5 * l0] {
        let m = (re / l0).ceil() as i64 + 2;
        let pts: Vec<Vec2> = (-m..=m)
            .flat_map(|i| (0..m + 2).map(move |j| Vec2::new(i as Real * l0, -(j as Real) * l0)))
            .filter(|p| (p.x - xg).abs() < re)
            .collect();
        sum += method_a_crossing(&pts, xg, re, level, l0).unwrap_or(0.5 * l0) - 0.5 * l0;
    }
    0.5 * sum
}

/// Fluid points binned by column of width `l0`.
struct Columns {
    x0: Real,
    w: Real,
    bins: Vec<Vec<Vec2>>,
    x_min: Real,
}

impl Columns {
    fn new(pts: impl Iterator<Item = Vec2>, l0: Real, x0: Real, x1: Real) -> Self {
        let n = ((x1 - x0) / l0).ceil().max(1.0) as usize + 1;
        let mut bins = vec![Vec::new(); n];
        let mut x_min = Real::INFINITY;
        for p in pts {
            let b = ((p.x - x0) / l0).floor().clamp(0.0, (n - 1) as Real) as usize;
            bins[b].push(p);
            x_min = x_min.min(p.x);
        }
        Self {
            x0,
            w: l0,
            bins,
            x_min,
        }
    }
    fn near(&self, x: Real, half: Real) -> Vec<Vec2> {
        let a = ((x - half - self.x0) / self.w).floor().max(0.0) as usize;
        let b =
            (((x + half - self.x0) / self.w).floor().max(0.0) as usize).min(self.bins.len() - 1);
        let mut v = Vec::new();
        if a > b {
            return v;
        }
        for bin in &self.bins[a..=b] {
            v.extend(bin.iter().copied().filter(|p| (p.x - x).abs() < half));
        }
        v
    }
}

/// The surface measurements of one state.
struct Surface {
    cols: Columns,
    l0: Real,
    re: Real,
    level: Real,
    offset: Real,
    lay: Layout,
}

impl Surface {
    /// Calibrated method-A surface height (m).
    fn y_a(&self, x: Real) -> Option<Real> {
        let pts = self.cols.near(x, self.re);
        method_a_crossing(&pts, x, self.re, self.level, self.l0).map(|y| y - self.offset)
    }
    /// Method-B surface height (m).
    fn y_b(&self, x: Real) -> Option<Real> {
        self.cols
            .near(x, 0.5 * self.l0)
            .iter()
            .map(|p| p.y)
            .fold(None, |a: Option<Real>, y| Some(a.map_or(y, |a| a.max(y))))
            .map(|y| y + 0.5 * self.l0)
    }
    /// Water area for wedge displacement `d` (m^2).
    fn area(&self, d: Vec2) -> Real {
        if !self.cols.x_min.is_finite() {
            return 0.0;
        }
        let dx = 0.5 * self.l0;
        let x_r = self.lay.channel.right_wall_x(self.l0);
        let x_lo = self.cols.x_min - self.re;
        let n = ((x_r - x_lo) / dx).ceil() as usize;
        let mut a = 0.0;
        for k in 0..n {
            let x = x_lo + (k as Real + 0.5) * dx;
            if x >= x_r {
                break;
            }
            if let Some(y) = self.y_a(x) {
                a += (y - self.lay.solid_top(x, d)).max(0.0) * dx;
            }
        }
        a
    }
}

/// Probe of the landslide case (see the module doc): tables `wedge`, `gauges`, `volume` and
/// `eta_t0.60`, `eta_t1.00`, `eta_t1.50`.
pub struct LandslideProbe {
    lay: Layout,
    law: PolynomialAlongLine,
    re: Real,
    level: Real,
    offset: Real,
    out_times: Vec<Real>,
    next_out: usize,
    next_prof: usize,
    wedge: ProbeTable,
    gauges: ProbeTable,
    volume: ProbeTable,
    profiles: Vec<ProbeTable>,
    a0: Real,
}

impl LandslideProbe {
    /// A probe for `scene` (built by [`Landslide::build`]); measures the initial water area.
    pub fn new(scene: &Scene) -> Self {
        let prm = &scene.params;
        let l0 = prm.l0;
        let rows = (DEPTH / l0).round() as i64;
        let lay = Layout::new(rows, prm.radii.laplacian.max(prm.radii.number_density));
        let re = prm.radii.number_density * l0;
        let n0 = LatticeSums::from_lattice::<Standard>(l0, re).n0;
        let level = METHOD_A_LEVEL * n0;
        let offset = method_a_lattice_offset(l0, re, level);
        let mut cols = vec![("t", "s")];
        let names: Vec<String> = GAUGE_X
            .iter()
            .map(|x| format!("eta_A_x{x:.2}"))
            .chain(GAUGE_X.iter().map(|x| format!("eta_B_x{x:.2}")))
            .collect();
        for n in &names {
            cols.push((n.as_str(), "m"));
        }
        let n_out = (END_TIME / OUTPUT_DT).round() as usize;
        let mut probe = Self {
            lay,
            law: motion_law(),
            re,
            level,
            offset,
            out_times: (1..=n_out).map(|k| k as Real * OUTPUT_DT).collect(),
            next_out: 0,
            next_prof: 0,
            wedge: ProbeTable::new(
                "wedge",
                &[
                    ("t", "s"),
                    ("drop", "m"),
                    ("drop_law", "m"),
                    ("drop_eq36", "m"),
                    ("error", "m"),
                    ("speed", "m/s"),
                ],
            ),
            gauges: ProbeTable::new("gauges", &cols),
            volume: ProbeTable::new(
                "volume",
                &[("t", "s"), ("area", "m^2"), ("rel_change", "1")],
            ),
            profiles: PROFILE_TIMES
                .iter()
                .map(|&t| {
                    ProbeTable::new(
                        &profile_name(t),
                        &[("x", "m"), ("eta_A", "m"), ("eta_B", "m")],
                    )
                })
                .collect(),
            a0: 0.0,
        };
        let p = &scene.particles;
        let fluid = (0..p.len())
            .filter(|&i| p.kind[i] == ParticleKind::Fluid)
            .map(|i| p.pos[i]);
        let s = probe.surface(fluid);
        probe.a0 = s.area(Vec2::zeros());
        probe.volume.rows.push(vec![0.0, probe.a0, 0.0]);
        probe
    }

    fn surface(&self, pts: impl Iterator<Item = Vec2>) -> Surface {
        let l0 = self.lay.l0;
        let x0 = PROFILE_X0.min(-1.5) - 2.0 * self.re;
        let x1 = self.lay.channel.right_wall_x(l0) + 2.0 * self.re;
        Surface {
            cols: Columns::new(pts, l0, x0, x1),
            l0,
            re: self.re,
            level: self.level,
            offset: self.offset,
            lay: self.lay,
        }
    }

    /// The initial water area (m^2).
    pub fn initial_area(&self) -> Real {
        self.a0
    }

    /// The method-A lattice offset subtracted (m).
    pub fn method_a_offset(&self) -> Real {
        self.offset
    }

    fn wedge_displacement(sim: &Simulation) -> (Vec2, Real) {
        let Some(b) = sim.bodies.first() else {
            return (Vec2::zeros(), 0.0);
        };
        let p = &sim.particles;
        let mut d = Vec2::zeros();
        let mut v = 0.0;
        for (&q, r0) in b.particles.iter().zip(&b.rest) {
            d += p.pos[q as usize] - r0;
            v += p.vel[q as usize].norm();
        }
        let n = b.particles.len().max(1) as Real;
        (d / n, v / n)
    }
}

impl Probe for LandslideProbe {
    fn stop_times(&self) -> Vec<Real> {
        let mut t = self.out_times.clone();
        t.extend(PROFILE_TIMES);
        t
    }
    fn sample(&mut self, sim: &Simulation) {
        let t = sim.t;
        let (d, speed) = Self::wedge_displacement(sim);
        let law_d = self.law.displacement(t);
        let z_eq36 = self.law.poly(t).0 - self.law.poly(0.0).0;
        self.wedge
            .rows
            .push(vec![t, -d.y, -law_d.y, z_eq36, (d - law_d).norm(), speed]);
        let out_due =
            self.next_out < self.out_times.len() && t >= self.out_times[self.next_out] - 1e-9;
        let prof_due =
            self.next_prof < PROFILE_TIMES.len() && t >= PROFILE_TIMES[self.next_prof] - 1e-9;
        if !(out_due || prof_due) {
            return;
        }
        let ok = connected_fluid(sim);
        let p = &sim.particles;
        let s = self.surface((0..p.len()).filter(|&i| ok[i]).map(|i| p.pos[i]));
        if out_due {
            while self.next_out < self.out_times.len() && t >= self.out_times[self.next_out] - 1e-9
            {
                self.next_out += 1;
            }
            let mut row = vec![t];
            row.extend(
                GAUGE_X
                    .iter()
                    .map(|&x| s.y_a(x).map_or(Real::NAN, |y| y - DEPTH)),
            );
            row.extend(
                GAUGE_X
                    .iter()
                    .map(|&x| s.y_b(x).map_or(Real::NAN, |y| y - DEPTH)),
            );
            let a = s.area(d);
            let rows = (row, vec![t, a, (a - self.a0) / self.a0]);
            self.gauges.rows.push(rows.0);
            self.volume.rows.push(rows.1);
        }
        while self.next_prof < PROFILE_TIMES.len() && t >= PROFILE_TIMES[self.next_prof] - 1e-9 {
            let n = ((PROFILE_X1 - PROFILE_X0) / PROFILE_DX).round() as usize;
            let mut rows = Vec::new();
            for k in 0..=n {
                let x = PROFILE_X0 + k as Real * PROFILE_DX;
                if let (Some(a), Some(b)) = (s.y_a(x), s.y_b(x)) {
                    rows.push(vec![x, a - DEPTH, b - DEPTH]);
                }
            }
            self.profiles[self.next_prof].rows = rows;
            self.next_prof += 1;
        }
    }
    fn finish(self: Box<Self>) -> Vec<ProbeTable> {
        let mut v = vec![self.wedge, self.gauges, self.volume];
        v.extend(self.profiles);
        v
    }
    fn save_state(&self, w: &mut Encoder) {
        w.u64(self.next_out as u64);
        w.u64(self.next_prof as u64);
        w.f64(self.a0);
        for t in [&self.wedge, &self.gauges, &self.volume]
            .into_iter()
            .chain(&self.profiles)
        {
            t.encode(w);
        }
    }
    fn load_state(&mut self, r: &mut Decoder) -> Result<(), DecodeError> {
        self.next_out = r.u64()? as usize;
        self.next_prof = r.u64()? as usize;
        self.a0 = r.f64()?;
        for t in [&mut self.wedge, &mut self.gauges, &mut self.volume]
            .into_iter()
            .chain(&mut self.profiles)
        {
            t.restore(r)?;
        }
        Ok(())
    }
}

/// `(x, eta)` pairs of a profile table's `eta_A` column.
fn profile(tables: &[ProbeTable], t: Real) -> Option<Vec<(Real, Real)>> {
    let tab = tables.iter().find(|tb| tb.name == profile_name(t))?;
    let x = tab.column("x")?;
    let e = tab.column("eta_A")?;
    Some(
        x.into_iter()
            .zip(e)
            .filter(|(x, e)| x.is_finite() && e.is_finite())
            .collect(),
    )
}

/// Self-convergence of the method-A profiles between a coarse run (resolution 1) and a fine
/// run (resolution 2): for each profile time, `RMS(eta_coarse - eta_fine) / max |eta_fine|`
/// over the grid points both runs have, named `eta_self_convergence_rel[t=0.6]` etc. Times
/// without common points or with a flat fine profile are omitted.
pub fn eta_self_convergence(coarse: &[ProbeTable], fine: &[ProbeTable]) -> Vec<Metric> {
    let mut out = Vec::new();
    for &t in &PROFILE_TIMES {
        let (Some(c), Some(f)) = (profile(coarse, t), profile(fine, t)) else {
            continue;
        };
        let mut s = 0.0;
        let mut n = 0usize;
        let mut peak: Real = 0.0;
        for &(x, ef) in &f {
            if let Some(&(_, ec)) = c.iter().find(|(xc, _)| (xc - x).abs() < 1e-6) {
                s += (ec - ef).powi(2);
                n += 1;
                peak = peak.max(ef.abs());
            }
        }
        if n == 0 || peak <= 0.0 {
            continue;
        }
        out.push(Metric::plain(
            &time_key("eta_self_convergence_rel", t),
            (s / n as Real).sqrt() / peak,
            "1",
            "RMS(eta_A(res 1) - eta_A(res 2)) / max|eta_A(res 2)| on the common profile grid",
        ));
    }
    out
}

/// One reference sample of Heinrich (1992).
#[derive(Clone, Debug, PartialEq)]
pub struct ReferencePoint {
    /// Time after the start of the slide (s).
    pub t: Real,
    /// Position from the shoreline (m).
    pub x: Real,
    /// Surface elevation above still water (m).
    pub eta: Real,
    /// Figure/table and transcriber.
    pub source: String,
}

/// Why the reference data could not be used.
#[derive(thiserror::Error, Debug)]
pub enum ReferenceError {
    /// `eta.csv` does not exist: reference data missing (the normal state, see SOURCE.md).
    #[error("reference data missing: {0} does not exist (see SOURCE.md in that folder)")]
    Missing(PathBuf),
    /// The file could not be read.
    #[error("{0}: {1}")]
    Io(PathBuf, String),
    /// A malformed line.
    #[error("{path}:{line}: {msg}")]
    Parse {
        /// The file.
        path: PathBuf,
        /// 1-based line number.
        line: usize,
        /// What is wrong.
        msg: String,
    },
}

/// Splits a CSV line (double-quoted fields may hold commas; `""` is a quote).
fn split_csv(line: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut cur = String::new();
    let mut quoted = false;
    let mut chars = line.chars().peekable();
    while let Some(c) = chars.next() {
        match (c, quoted) {
            ('"', true) if chars.peek() == Some(&'"') => {
                cur.push('"');
                chars.next();
            }
            ('"', _) => quoted = !quoted,
            (',', false) => out.push(std::mem::take(&mut cur)),
            _ => cur.push(c),
        }
    }
    out.push(cur);
    out.into_iter().map(|s| s.trim().to_string()).collect()
}

/// Loads `dir/eta.csv` (columns `t`, `x`, `eta`, `source`, any order; a header name may
/// carry a unit, `t [s]`; `#` lines are comments). x is measured from the still-water
/// shoreline (this case's origin; SOURCE.md asks the transcriber to state it).
pub fn load_reference(dir: &Path) -> Result<Vec<ReferencePoint>, ReferenceError> {
    let path = dir.join("eta.csv");
    if !path.exists() {
        return Err(ReferenceError::Missing(path));
    }
    let text = std::fs::read_to_string(&path)
        .map_err(|e| ReferenceError::Io(path.clone(), e.to_string()))?;
    let perr = |line: usize, msg: String| ReferenceError::Parse {
        path: path.clone(),
        line,
        msg,
    };
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty() && !l.trim_start().starts_with('#'));
    let (hl, header) = lines.next().ok_or_else(|| perr(1, "empty file".into()))?;
    let names: Vec<String> = split_csv(header)
        .into_iter()
        .map(|h| {
            h.split('[')
                .next()
                .unwrap_or("")
                .trim()
                .to_ascii_lowercase()
        })
        .collect();
    let col = |n: &str| {
        names
            .iter()
            .position(|h| h == n)
            .ok_or_else(|| perr(hl + 1, format!("missing column '{n}' in header {names:?}")))
    };
    let (ct, cx, ce, cs) = (col("t")?, col("x")?, col("eta")?, col("source")?);
    let mut out = Vec::new();
    for (k, line) in lines {
        let f = split_csv(line);
        let num = |c: usize, n: &str| -> Result<Real, ReferenceError> {
            let s = f
                .get(c)
                .ok_or_else(|| perr(k + 1, format!("missing field '{n}'")))?;
            let v: Real = s
                .parse()
                .map_err(|_| perr(k + 1, format!("'{s}' is not a number ({n})")))?;
            if v.is_finite() {
                Ok(v)
            } else {
                Err(perr(k + 1, format!("{n} is not finite")))
            }
        };
        out.push(ReferencePoint {
            t: num(ct, "t")?,
            x: num(cx, "x")?,
            eta: num(ce, "eta")?,
            source: f.get(cs).cloned().unwrap_or_default(),
        });
    }
    if out.is_empty() {
        return Err(perr(hl + 1, "no data rows".into()));
    }
    Ok(out)
}

/// `eta_rel_error[t=..]`: for each profile time with reference points,
/// `RMS(eta_A - eta_ref) / max |eta_ref|`, eta_A interpolated linearly at the reference x
/// (points outside the simulated profile or across a gap wider than 2 grid steps are left out).
pub fn eta_rel_errors(reference: &[ReferencePoint], tables: &[ProbeTable]) -> Vec<Metric> {
    let mut out = Vec::new();
    for &t in &PROFILE_TIMES {
        let refs: Vec<&ReferencePoint> = reference
            .iter()
            .filter(|r| (r.t - t).abs() < 1e-6)
            .collect();
        let Some(prof) = profile(tables, t) else {
            continue;
        };
        let (mut s, mut n, mut peak) = (0.0, 0usize, 0.0 as Real);
        for r in &refs {
            let k = prof.partition_point(|(x, _)| *x < r.x);
            if k == 0 || k >= prof.len() {
                continue;
            }
            let ((x0, e0), (x1, e1)) = (prof[k - 1], prof[k]);
            if x1 - x0 > 2.0 * PROFILE_DX + 1e-9 {
                continue;
            }
            let e = e0 + (e1 - e0) * (r.x - x0) / (x1 - x0);
            s += (e - r.eta).powi(2);
            n += 1;
            peak = peak.max(r.eta.abs());
        }
        if n == 0 || peak <= 0.0 {
            continue;
        }
        let src = refs.first().map(|r| r.source.as_str()).unwrap_or("");
        out.push(Metric::plain(
            &time_key("eta_rel_error", t),
            (s / n as Real).sqrt() / peak,
            "1",
            &format!("Heinrich (1992) eta.csv ({src}): RMS(eta_A - eta_ref)/max|eta_ref|"),
        ));
    }
    out
}
