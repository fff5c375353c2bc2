//! Solitary-wave (tsunami) run-up on a 45-degree slope (paper section 5.3, Eqs. 29, 30, 33-35,
//! Figs. 7-10).
//!
//! The scenes of the sweep members are built by the case-file loader from the shipped
//! `mps-cases/cases/solitary-slope.toml` ([`CASE_FILE`], compiled in;
//! [`SolitarySlope::case_file`]); [`SolitarySlope::rust_scene`] is the former Rust builder,
//! kept as the bit-identical twin the tests compare with and as the builder of the
//! still-water check ([`SolitarySlope::still_water`], not a registered case). The probes and
//! metrics below are Rust.
//!
//! A flat channel 3 m long ends at the toe of an impermeable 45-degree slope. Wave height
//! H = 0.2 m, still depth h = 0.5, 0.6, ..., 1.0 m (H/h = 0.4 ... 0.2), one run per depth
//! ([`SolitarySlopeSweep`], CLI case `solitary-slope`; [`SolitarySlope`] is one member, metric
//! suffix `[h=0.50]`).
//!
//! * **Resolution.** The paper's spacing is 0.033 m (~2500 particles on average). We take
//!   `l0 = 1/30 m = 0.0333 m`, which divides every depth (h = 0.5 ... 1.0 m is 15 ... 30 rows)
//!   and the 3 m channel (90 columns). `--resolution F` uses `l0 = 0.1 m / round(3 F)`, so
//!   every h stays a whole number of rows. Fluid particles: ~1770 (h = 0.5) ... ~3700
//!   (h = 1.0), ~2700 on average.
//! * **Geometry** ([`SlopeChannel`]: left wall, bed and slope up to 2 m above the bed, one
//!   wall layer and `solid_layers(re_max)` - 1 dummy layers, all on the lattice). The slope is a
//!   lattice-aligned staircase: the wall layer is the lattice diagonal of sites sharing an
//!   edge with the fluid region `{y > 0, y > x - x_toe}`, dummy diagonals behind it; with the
//!   half-spacing convention of the bed (wall centres `l0/2` outside the surface) the physical
//!   slope surface is `y = x - x_toe` with **`x_toe = 3 m - l0/2`** (2.983 m): a 45-degree
//!   line midway between the wall and the first fluid diagonal must pass `l0/2` off the lattice
//!   columns, so the toe sits half a spacing before the nominal 3 m. The toe column of fluid
//!   particles is centred on `x_toe`. Every fluid particle of the initial lattice next to the
//!   bed, the slope or the toe corner sees the interior n0 (tests); the still-water run over
//!   the slope ([`SolitarySlope::still_water`]) measures the staircase's effect on the flow.
//! * **Wave.** Eq. 29 `eta = H sech^2(k (x - x0))`, `k = sqrt(3 H / (4 h^3))`, crest at
//!   `x0 = 1.2 m` for every h (as in the solitary-wall case, so the h = 0.5 m run starts from the
//!   same wave as the wall case's H/h = 0.40 run). The wave is long compared with the channel:
//!   `eta/H` at the left wall is 0.25, 0.42, 0.56, 0.67, 0.75, 0.81 and at the toe 0.08, 0.19,
//!   0.32, 0.44, 0.55, 0.64 for h = 0.5 ... 1.0 (the paper's set-up has the same limitation).
//!   Velocity: [`SolitaryVelocity::Consistent`] by default (numerics guide F4); the paper's
//!   Eq. 30 is [`SolitaryVelocity::PaperEq30`]. Fluid fills the lattice sites of the fluid
//!   region below `h + eta(x)` ([`fill_solitary`], then the sites inside the slope are
//!   dropped; the particles over the slope keep the flat-bed wave velocity). Initial pressure
//!   hydrostatic below the highest centre of each column ([`hydrostatic_pressure_columns`],
//!   also on the submerged slope walls).
//! * **Time step.** dt_max = 0.003 s (the paper's), Cr = 0.2, `wave_speed = sqrt(g (h + H))`
//!   (the wave limit is 0.0035-0.0046 s, so 0.003 s binds until the run-up jet does).
//! * **End time** 2.0 s (`slope_t_runup_max` is reported so this can be checked).
//!
//! Measurements:
//! * **Run-up** (table `runup`, probe [`SlopeProbe`]; numerics guide 6, paper Fig. 8). At every
//!   step: the connected fluid ([`connected_fluid`]: flood fill from the deepest fluid
//!   particle through links `<= 1.5 l0`, `n_i >= 0.5 n0`); of these, the particles over the
//!   slope (`x_i > x_toe`) whose centre lies within 1.5 l0 (normal distance) of the slope
//!   surface `y = x - x_toe`; the highest of them is the contact particle and its top is the
//!   contact elevation, `z_contact = y_i + l0/2` (the wall case's convention; the particle's
//!   cell top, where the film surface meets the slope). At rest the contact particles are the
//!   top-row particles of the first two fluid diagonals (normal distances 0.35 and 1.06 l0),
//!   so `z_contact = h` exactly. (The guide's vertical projection of the shoreline particle
//!   onto the bed, `x_i - x_toe`, gives `h - l0` at rest on this staircase, so it is not used.)
//!   `z_contact_2` requires a second film layer: another connected particle more than 0.5 l0
//!   farther from the slope (within 2.5 l0 of it) and within 0.75 l0 along it. **Run-up `R = max_t z_contact - h`**, vertical, against Mueller's
//!   Eq. 33 with `beta = pi/4` and Eq. 34's L ([`mueller_r_over_h`], [`wavelength_eq34`]).
//!
//!   **Why the run-up is 46-62% above Eq. 33** (report, every closure; checked, not tuned):
//!   * *The formula as implemented* is the paper's printed Eq. 33,
//!     `R/h = 1.25 (pi/(2 beta))^0.2 (H/h)^1.25 (H/L)^-0.15`, i.e. Mueller's (1995, VAW
//!     Mitteilung 137) impulse-wave run-up law in the form
//!     `1.25 (H/h)^(5/4) (H/L)^(-3/20) (90 deg/beta)^(1/5)` (quoted from memory of its
//!     restatement by Heller, Hager & Minor 2009, VAW Mitteilung 211; the original was not
//!     available here, so a misprint in the coefficients cannot be excluded or confirmed).
//!   * *Eq. 34's L* is not the whole 95%-area length: `2.12 h sqrt(h/H) = atanh(0.95)/k` is
//!     the distance from the crest (half of it); the length holding 95% of the sech^2 area is
//!     `4.24 h sqrt(h/H)`. Which length Mueller's L means for a solitary wave is not settled
//!     here, so the reference keeps the paper's Eq. 34; with the doubled L it is
//!     `2^0.15 = 1.11` times higher (context metric
//!     `slope_runup_R_over_h_mueller_full_length_ref`: the error drops to +35..+42%, closure
//!     none).
//!   * *Eq. 33 lies below the vertical-wall run-up* for these waves: at beta = 90 deg it gives
//!     R/h = 0.547 at H/h = 0.4 (L from Eq. 34), below the linear standing-wave limit
//!     2H/h = 0.8 and the paper's own wall fit Eq. 32 (0.927), which our wall case reproduces
//!     within 4% (closure none); at 45 deg it gives 0.628, still below both. Non-breaking run-up on a
//!     45-degree slope is not lower than on a wall (Synolakis 1987:
//!     `2.831 sqrt(cot beta) (H/h)^1.25` = 0.90 at H/h = 0.4, context metric
//!     `slope_runup_R_over_h_synolakis_ref`, +9..+23%; context metric
//!     `slope_runup_R_over_h_wall_eq32_ref`: our slope run-up is +6..+18% above the wall's
//!     Eq. 32 at the same H/h, closure none). A solver that gets the wall case right
//!     therefore cannot come within 10% of Eq. 33 here. Evers & Boes (2019, J. Mar. Sci.
//!     Eng. 7(1), 8), compiling 359 impulse- and solitary-wave run-ups on 10-90 degree
//!     slopes, state in their abstract that commonly applied literature equations may
//!     underestimate run-up (full text not checked here).
//!   * *The inviscid run-up of a true solitary wave* on this slope lies as far above Eq. 33:
//!     a fully nonlinear potential-flow computation (`bem_slope_runup`, boundary elements;
//!     reference-data/potential_flow_solitary_slope/, converged to 5e-4 in R/h) of the exact
//!     solitary wave of H = 0.2 m in this channel gives R/h = 1.064, 0.848, 0.706, 0.606,
//!     0.532, 0.474 at h = 0.5 ... 1.0 m, +69% ... +54% over Eq. 33 (context metric
//!     `slope_runup_R_over_h_potential_flow_exact_ref`; the verification case
//!     `solitary-slope-exact` runs the MPS from that wave, docs/slope-runup-potential-flow.md).
//!     No converged inviscid solver can approach Eq. 33 for these waves.
//!   * *The measurement* is not the cause: the 2-layer film criterion (`_2layers`) lowers R
//!     by 0-5% only (+44..+55% against Eq. 33, closure none), so thin swash films do not
//!     carry the excess.
//!   * *Placement*: the wave is long against the 3 m channel (its front is on the slope at
//!     t = 0, `eta/H` at the toe 0.08-0.64), as in the paper's set-up. A one-off check with the
//!     channel lengthened to 6 m and the crest at 3 m (h = 0.5 m: `eta/H` = 0.005 at the toe
//!     and the left wall; paper resolution, closure none, 1 thread, 4400 particles, 869 steps
//!     to 2.6 s) gives R/h = 0.909 instead of 0.979: still +45% against Eq. 33, but +0.9%
//!     against Synolakis and -2.0% against the wall's Eq. 32. (At h = 1.0 m the 6 m channel
//!     still holds only part of the wave, `eta/H` = 0.33 at the toe: R/h = 0.485 against
//!     0.467, +57% against Eq. 33.) So the short channel raises R by ~7% at h = 0.5 m and
//!     does not explain the gap; the case keeps the paper's 3 m channel.
//!   * *Slope representation*: the staircase slope's roughness would be expected to lower
//!     run-up, not raise it (not measured: there is no rotated-layer slope to compare with).
//! * **Toe pressure** (h = 0.5 m, H/h = 0.4; paper Fig. 9, "x = 3 m, t = 0.5 s"). Table
//!   `toe_profile`: the fluid particles of the toe column `|x_i - x_toe| < l0/2` and the bed wall
//!   particle under it at the first step ending at or after t = 0.5 s (t = 0.501 s at
//!   dt = 0.003 s); table `toe_bed_pressure`: that bed particle over time. No probe of this case
//!   asks for stop times: a step shortened to land on 0.5 s gives a wrong PPE pressure (measured
//!   at half the paper resolution: 2.5 kPa at the toe bed after a 1 ms step, against 6-8 kPa on
//!   the regular 3 ms steps around it), so the profile and the snapshots take the next regular
//!   step instead (at most one dt late).
//!   Reference Eq. 35 `P = rho g (eta Kp - z)`, z upward from still water. **Kp = 1**: linear
//!   wave theory gives `Kp = cosh k(h + z)/cosh kh` (Dean & Dalrymple, Water Wave Mechanics,
//!   eq. 4.16; the paper's ref. 43), which tends to 1 in shallow water (kh -> 0): long-wave
//!   (hydrostatic) pressure under the local surface, the consistent choice for a solitary wave,
//!   a shallow-water wave. (With the sech^2 wave number k = 1.095 1/m, kh = 0.55 and the cosh
//!   ratio would be 0.87 at the bed; reported as `toe_pressure_mean_rel_error_kp_cosh`.)
//!   **eta from the simulated surface**: the highest connected fluid centre in the toe column at
//!   t = 0.5 s, minus h, i.e. the PPE's Dirichlet level (P = 0 at surface-particle centres),
//!   the convention of the still-water reference, so Eq. 35 is exact (bias-free) on still
//!   water. The simulated surface and not the flat-bed solitary profile, because at the toe the
//!   incident wave is already superposed on its reflection from the slope, and because Eq. 35
//!   tests the pressure-depth relation, not the propagation (the undisturbed-profile value is
//!   reported as `toe_eta_solitary_profile`). `toe_pressure_mean_rel_error` is the mean of
//!   `(P_i - P_ref,i)/P_ref,i` over the profile points at least one spacing below the
//!   Dirichlet level (the surface particle has P = P_ref = 0) and the bed wall particle.
//!   Because a single instant of MPS pressure is noisy (+-15 % step to step at the bed),
//!   `toe_bed_pressure_window_rel_error` also compares the bed particle's pressure, averaged
//!   over 0.45-0.55 s, with Eq. 35 averaged over the same steps (eta of each step).
//! * **Snapshots** (h = 0.5 m only; paper Figs. 7 and 10): tables `snapshot_t0.40`,
//!   `snapshot_t0.70`, `snapshot_t1.00` with t (the actual sample time, the first step ending
//!   at or after the nominal one), x, y, u, v, p of every fluid particle.
//! * **Still water over the slope** ([`SolitarySlope::still_water`], not registered; tests):
//!   max fluid speed (everywhere and within 3 l0 of the slope), the toe bed pressure against
//!   `rho g h`, and the slope-wall and near-slope fluid pressures against hydrostatics.

use crate::casefile::{self, CaseFile};
use crate::geometry::{solid_layers, SlopeChannel};
use crate::measure::connected_fluid;
use crate::probes::{ColumnProfile, Probe, ProbeTable, WallPressure};
use crate::solitary::{
    fill_solitary, hydrostatic_pressure_columns, SolitaryVelocity, SolitaryWave,
};
use crate::{Case, CaseError, Metric, Scene};
use mps_core::clock::DtLimit;
use mps_core::io::checkpoint::{DecodeError, Decoder, Encoder};
use mps_core::math::{Real, Vec2};
use mps_core::{ParticleKind, ParticleSet, Simulation, SolverParams};

mod probes;
pub use probes::{NoStops, SlopeHydrostatics, SlopeProbe};

/// Nominal length of the flat channel (m); the toe is at `CHANNEL_LENGTH - l0/2`.
pub const CHANNEL_LENGTH: Real = 3.0;
/// Wave height H (m).
pub const WAVE_HEIGHT: Real = 0.2;
/// The sweep of still-water depths h (m).
pub const SWEEP: [Real; 6] = [0.5, 0.6, 0.7, 0.8, 0.9, 1.0];
/// Initial crest position x0 (m) from the left wall.
pub const X0: Real = 1.2;
/// Height of the left wall and of the slope top above the bed (m).
pub const WALL_HEIGHT: Real = 2.0;
/// Slope angle beta (rad), 45 degrees.
pub const BETA: Real = std::f64::consts::FRAC_PI_4;
/// Default end time (s).
pub const END_TIME: Real = 2.0;
/// Time of the toe pressure profile (s), paper Fig. 9.
pub const T_TOE: Real = 0.5;
/// Depth of the run with the toe pressure and the snapshots (m), H/h = 0.4.
pub const TOE_DEPTH: Real = 0.5;
/// Snapshot times (s), paper Figs. 5/10 style.
pub const SNAPSHOT_TIMES: [Real; 3] = [0.4, 0.7, 1.0];
/// Contact band: normal distance from the slope surface, in l0.
pub const CONTACT_BAND: Real = 1.5;
/// Dynamic pressure coefficient of Eq. 35 (shallow-water limit of linear theory).
pub const KP: Real = 1.0;
/// Source label of the Mueller reference.
pub const EQ33_SOURCE: &str = "Mueller (paper Eq. 33, L from Eq. 34, beta = 45 deg)";
/// Source label of the toe pressure reference.
pub const EQ35_SOURCE: &str =
    "paper Eq. 35 P = rho g (eta Kp - z), Kp = 1 (shallow water), eta = simulated Dirichlet level";

/// Lattice cells per 0.1 m at resolution factor `resolution` (3 at the paper's).
fn cells_per_decimetre(resolution: Real) -> Result<i64, CaseError> {
    let n = (3.0 * resolution).round() as i64;
    if n < 1 {
        return Err(CaseError::InvalidOption(format!(
            "resolution {resolution} gives a spacing above 0.1 m"
        )));
    }
    Ok(n)
}

/// Metric key `name[h=0.50]`.
pub fn key(name: &str, depth: Real) -> String {
    format!("{name}[h={depth:.2}]")
}

/// Eq. 34: solitary wavelength `L = 2.12 h sqrt(h/H)` (m). (It is `atanh(0.95)/k`: from the
/// crest to where 95 % of one half's area is contained, `2.12 = atanh(0.95) sqrt(4/3)`.)
pub fn wavelength_eq34(depth: Real, height: Real) -> Real {
    2.12 * depth * (depth / height).sqrt()
}

/// The potential-flow reference of the verification case `solitary-slope-exact` (compiled in):
/// `H_over_h, depth_m, R_over_h, ...` per depth.
pub const POTENTIAL_FLOW_CSV: &str =
    include_str!("../../../reference-data/potential_flow_solitary_slope/runup.csv");

/// The inviscid (potential-flow) run-up R/h of the exact solitary wave of height `height` on
/// this 45-degree slope at still depth `depth`, from [`POTENTIAL_FLOW_CSV`]; `None` when the
/// reference has no row for that depth and height (it holds H = 0.2 m, h = 0.5 ... 1.0 m).
pub fn potential_flow_exact_r_over_h(depth: Real, height: Real) -> Option<Real> {
    POTENTIAL_FLOW_CSV.lines().skip(1).find_map(|row| {
        let mut f = row.split(',').map(|v| v.trim().parse::<Real>());
        let (hh, d, r) = (f.next()?.ok()?, f.next()?.ok()?, f.next()?.ok()?);
        ((d - depth).abs() < 1e-9 && (hh * d - height).abs() < 1e-4).then_some(r)
    })
}

/// Mueller's Eq. 33: `R/h = 1.25 (pi/(2 beta))^0.2 (H/h)^1.25 (H/L)^-0.15`, beta in rad, L from
/// Eq. 34.
pub fn mueller_r_over_h(depth: Real, height: Real, beta: Real) -> Real {
    mueller_r_over_h_with_length(depth, height, beta, wavelength_eq34(depth, height))
}

/// Eq. 33 with a given wave length `l` (m).
pub fn mueller_r_over_h_with_length(depth: Real, height: Real, beta: Real, l: Real) -> Real {
    1.25 * (std::f64::consts::PI / (2.0 * beta)).powf(0.2)
        * (height / depth).powf(1.25)
        * (height / l).powf(-0.15)
}

/// One run: a solitary wave of height `height` on still depth `depth` (`height = 0`: still
/// water over the slope, [`SolitarySlope::still_water`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SolitarySlope {
    /// Still-water depth h (m).
    pub depth: Real,
    /// Wave height H (m); 0 for still water.
    pub height: Real,
    /// Initial velocity field.
    pub velocity: SolitaryVelocity,
}

impl SolitarySlope {
    /// The sweep member at depth `depth` (H = 0.2 m, default velocity).
    pub fn member(depth: Real) -> Self {
        Self {
            depth,
            height: WAVE_HEIGHT,
            velocity: SolitaryVelocity::default(),
        }
    }

    /// Still water of depth `depth` over the slope (the staircase check; not registered).
    pub fn still_water(depth: Real) -> Self {
        Self {
            depth,
            height: 0.0,
            velocity: SolitaryVelocity::default(),
        }
    }

    /// Whether this is the still-water check.
    pub fn is_still(&self) -> bool {
        self.height == 0.0
    }

    /// The wave of this run.
    pub fn wave(&self, g: Real) -> SolitaryWave {
        SolitaryWave {
            depth: self.depth,
            height: self.height,
            x0: X0,
            g,
        }
    }

    /// Spacing (m) at resolution factor `resolution`.
    pub fn spacing(resolution: Real) -> Result<Real, CaseError> {
        Ok(0.1 / cells_per_decimetre(resolution)? as Real)
    }

    /// The channel geometry at spacing `l0` and `layers` solid layers.
    pub fn channel(l0: Real, layers: i64) -> SlopeChannel {
        SlopeChannel {
            toe_col: (CHANNEL_LENGTH / l0).round() as i64,
            ny_top: (WALL_HEIGHT / l0).round() as i64,
            layers,
        }
    }

    /// Whether this member records the toe pressure and the snapshots.
    fn is_toe_run(&self) -> bool {
        !self.is_still() && (self.depth - TOE_DEPTH).abs() < 1e-9
    }
}

impl Case for SolitarySlope {
    fn id(&self) -> &'static str {
        if self.is_still() {
            "solitary-slope-still"
        } else {
            "solitary-slope-member"
        }
    }
    fn title(&self) -> &'static str {
        "Solitary-wave run-up on a 45-degree slope (paper section 5.3), one depth"
    }
    fn build(&self, resolution: Real) -> Result<Scene, CaseError> {
        if self.is_still() {
            // The still-water check over the slope (not a registered case) keeps the Rust
            // builder: a merge of overrides cannot turn the file's solitary initial
            // condition into still water.
            return self.rust_scene(resolution);
        }
        self.check(resolution)?;
        Ok(self.case_file()?.build_scene(resolution)?)
    }
    fn probes(&self, scene: &Scene) -> Vec<Box<dyn Probe>> {
        self.probes_of(scene)
    }
    fn metrics(&self, params: &SolverParams, end: Real, tables: &[ProbeTable]) -> Vec<Metric> {
        self.metrics_of(params, end, tables)
    }
}

/// The shipped case file `mps-cases/cases/solitary-slope.toml` (compiled in): the scenes of
/// the [`SolitarySlope`] sweep members are built from it by the case-file loader.
pub const CASE_FILE: &str = include_str!("../../cases/solitary-slope.toml");

impl SolitarySlope {
    /// The sweep member of the shipped file for this run: the member labelled `h=<depth>`,
    /// with `initial.velocity = "paper-eq30"` for that variant.
    pub fn case_file(&self) -> Result<CaseFile, CaseError> {
        let label = format!("h={:.2}", self.depth);
        let mut m = casefile::shipped("solitary-slope.toml", CASE_FILE)?.member(&label)?;
        if (self.height - WAVE_HEIGHT).abs() > 0.0 {
            return Err(CaseError::InvalidOption(format!(
                "H = {} m: the shipped sweep has H = {WAVE_HEIGHT} m",
                self.height
            )));
        }
        if self.velocity == SolitaryVelocity::PaperEq30 {
            let set: toml::Table =
                toml::from_str("initial.velocity = \"paper-eq30\"").expect("a valid override");
            m = m.member_of(&set, &label, None)?;
        }
        Ok(m)
    }

    fn check(&self, resolution: Real) -> Result<(), CaseError> {
        if !(self.height >= 0.0 && self.depth > 0.0 && self.height < 0.8 * self.depth) {
            return Err(CaseError::InvalidOption(format!(
                "H = {} m, h = {} m: need h > 0 and 0 <= H/h < 0.8",
                self.height, self.depth
            )));
        }
        let l0 = Self::spacing(resolution)?;
        let rows = (self.depth / l0).round() as i64;
        if rows < 4 {
            return Err(CaseError::InvalidOption(format!(
                "resolution {resolution} gives fewer than 4 particle rows in h = {} m",
                self.depth
            )));
        }
        Ok(())
    }

    /// The scene built directly with the Rust geometry builders: the naive twin of the
    /// shipped file, kept for the test that the two are bit-identical
    /// (`tests/builtin_files.rs`), and the builder of the still-water check.
    pub fn rust_scene(&self, resolution: Real) -> Result<Scene, CaseError> {
        self.check(resolution)?;
        let l0 = Self::spacing(resolution)?;
        let mut params = SolverParams {
            l0,
            ..Default::default()
        };
        let g = -params.gravity.y;
        let wave = self.wave(g);
        let layers = solid_layers(params.radii.laplacian.max(params.radii.number_density));
        let ch = Self::channel(l0, layers);
        let mut p = ParticleSet::new();
        ch.build(l0, &mut p);
        // The flat-bed wave over every column up to the slope top, then the sites inside the
        // slope dropped.
        let nx = ch.toe_col + ch.ny_top;
        let mut w = ParticleSet::new();
        let top = fill_solitary(&mut w, l0, nx, &wave, self.velocity);
        for k in 0..w.len() {
            let r = w.pos[k] / l0;
            let (i, j) = ((r.x - 0.5).round() as i64, (r.y - 0.5).round() as i64);
            if ch.is_fluid_site(i, j) {
                p.push(w.pos[k], w.vel[k], ParticleKind::Fluid);
            }
        }
        hydrostatic_pressure_columns(&mut p, params.rho, g, l0, &top);
        let pad = (layers as Real + 2.0) * l0;
        params.domain_min = Vec2::new(-pad, -pad);
        params.domain_max = Vec2::new(ch.x_toe(l0) + WALL_HEIGHT + pad, 2.0 * WALL_HEIGHT);
        params.time.dt_max = 0.003;
        params.time.wave_speed = wave.celerity();
        Ok(Scene {
            particles: p,
            params,
            bodies: Vec::new(),
            end_time: if self.is_still() { 1.0 } else { END_TIME },
        })
    }

    fn probes_of(&self, scene: &Scene) -> Vec<Box<dyn Probe>> {
        let l0 = scene.params.l0;
        let layers = solid_layers(
            scene
                .params
                .radii
                .laplacian
                .max(scene.params.radii.number_density),
        );
        let ch = Self::channel(l0, layers);
        let x_toe = ch.x_toe(l0);
        let mut v: Vec<Box<dyn Probe>> = vec![
            Box::new(SlopeProbe::new(ch, l0, self.depth)),
            Box::new(WallPressure::new("toe_bed_pressure", x_toe, -0.5 * l0)),
        ];
        if self.is_toe_run() {
            v.push(Box::new(NoStops(ColumnProfile::new(
                "toe_profile",
                x_toe,
                vec![T_TOE],
            ))));
            v.push(Box::new(crate::probes::Snapshots::new(
                SNAPSHOT_TIMES.to_vec(),
            )));
        }
        if self.is_still() {
            v.push(Box::new(SlopeHydrostatics::new(ch, l0)));
        }
        v
    }

    fn metrics_of(&self, params: &SolverParams, end: Real, tables: &[ProbeTable]) -> Vec<Metric> {
        if self.is_still() {
            return self.still_metrics(params, end, tables);
        }
        let g = -params.gravity.y;
        let h = self.depth;
        let l0 = params.l0;
        let rho_g = params.rho * g;
        let mut out = Vec::new();
        let runup = tables.iter().find(|t| t.name == "runup");
        if let Some(t) = runup {
            let time = t.column("t").unwrap_or_default();
            let reference = mueller_r_over_h(h, self.height, BETA);
            for (col, name) in [
                ("z_contact", "slope_runup_R_over_h"),
                ("z_contact_2", "slope_runup_R_over_h_2layers"),
            ] {
                let z = t.column(col).unwrap_or_default();
                let Some((k, zmax)) = argmax(&z) else {
                    continue;
                };
                let r = (zmax - h) / h;
                let m = Metric::against(&key(name, h), r, reference, "1", EQ33_SOURCE);
                if name == "slope_runup_R_over_h" {
                    out.push(Metric::plain(
                        &key("slope_runup_rel_error", h),
                        m.rel_error.unwrap_or(Real::NAN),
                        "1",
                        EQ33_SOURCE,
                    ));
                    out.push(Metric::plain(
                        &key("slope_t_runup_max", h),
                        time[k],
                        "s",
                        "time of the maximum contact elevation (1 layer)",
                    ));
                }
                if name == "slope_runup_R_over_h" {
                    out.push(Metric::against(
                        &key("slope_runup_R_over_h_synolakis_ref", h),
                        r,
                        2.831 * (1.0 / BETA.tan()).sqrt() * (self.height / h).powf(1.25),
                        "1",
                        "context only: Synolakis (1987) non-breaking run-up law \
                         2.831 sqrt(cot beta) (H/h)^1.25 (mild slopes; cited from memory)",
                    ));
                    out.push(Metric::against(
                        &key("slope_runup_R_over_h_mueller_full_length_ref", h),
                        r,
                        mueller_r_over_h_with_length(
                            h,
                            self.height,
                            BETA,
                            2.0 * wavelength_eq34(h, self.height),
                        ),
                        "1",
                        "context only: Eq. 33 with L = 2 x Eq. 34 = 4.24 h sqrt(h/H), the whole \
                         length holding 95% of the sech^2 area (Eq. 34 is its half)",
                    ));
                    if let Some(pf) = potential_flow_exact_r_over_h(h, self.height) {
                        out.push(Metric::against(
                            &key("slope_runup_R_over_h_potential_flow_exact_ref", h),
                            r,
                            pf,
                            "1",
                            "context only: inviscid run-up of the exact solitary wave of this H on \
                             this slope (potential flow; reference-data/potential_flow_solitary_slope/\
                             SOURCE.md), not of this case's Eq. 29 long-wave start",
                        ));
                    }
                    out.push(Metric::against(
                        &key("slope_runup_R_over_h_wall_eq32_ref", h),
                        r,
                        crate::solitary_wall::eq32(self.height / h),
                        "1",
                        "context only: vertical-wall run-up, paper Eq. 32 at the same H/h",
                    ));
                }
                out.push(m);
            }
        }
        let profile = tables.iter().find(|t| t.name == "toe_profile");
        if let (Some(prof), Some(run)) = (profile, runup) {
            let time = run.column("t").unwrap_or_default();
            let eta_col = run.column("eta_toe").unwrap_or_default();
            let eta = time
                .iter()
                .zip(&eta_col)
                .find(|(t, _)| **t >= T_TOE - 1e-9)
                .map(|(_, e)| *e);
            if let Some(eta) = eta.filter(|e| e.is_finite()) {
                let y = prof.column("y").unwrap_or_default();
                let p = prof.column("p").unwrap_or_default();
                let kind = prof.column("kind").unwrap_or_default();
                let wave = self.wave(g);
                let k = wave.k();
                let mut errs = Vec::new();
                let mut errs_cosh = Vec::new();
                let mut bed = None;
                for ((&y, &p), &kind) in y.iter().zip(&p).zip(&kind) {
                    let z = y - h;
                    let p_ref = rho_g * (eta * KP - z);
                    let kp_cosh = (k * (h + z).max(0.0)).cosh() / (k * h).cosh();
                    let p_cosh = rho_g * (eta * kp_cosh - z);
                    let use_it = kind != 0.0 || p_ref >= rho_g * l0 * (1.0 - 1e-9);
                    if use_it {
                        errs.push((p - p_ref) / p_ref);
                        errs_cosh.push((p - p_cosh) / p_cosh);
                    }
                    if kind != 0.0 {
                        bed = Some((p, p_ref));
                    }
                }
                if !errs.is_empty() {
                    out.push(Metric::plain(
                        "toe_pressure_mean_rel_error",
                        mean(&errs),
                        "1",
                        EQ35_SOURCE,
                    ));
                    out.push(Metric::plain(
                        "toe_pressure_mean_abs_rel_error",
                        errs.iter().map(|e| e.abs()).sum::<Real>() / errs.len() as Real,
                        "1",
                        EQ35_SOURCE,
                    ));
                    out.push(Metric::plain(
                        "toe_pressure_mean_rel_error_kp_cosh",
                        mean(&errs_cosh),
                        "1",
                        "Eq. 35 with Kp = cosh k(h+z)/cosh kh, k of Eq. 29 (linear theory)",
                    ));
                    out.push(Metric::plain(
                        "toe_pressure_points",
                        errs.len() as Real,
                        "1",
                        "profile points of toe_pressure_mean_rel_error",
                    ));
                }
                if let Some((p, p_ref)) = bed {
                    out.push(Metric::against(
                        "toe_bed_pressure",
                        p,
                        p_ref,
                        "Pa",
                        EQ35_SOURCE,
                    ));
                }
                if let Some(bed) = tables.iter().find(|t| t.name == "toe_bed_pressure") {
                    let tb = bed.column("t").unwrap_or_default();
                    let pb = bed.column("p").unwrap_or_default();
                    let yb = bed.column("y").unwrap_or_default();
                    let (mut sp, mut sr, mut n) = (0.0, 0.0, 0usize);
                    for (k, &t) in tb.iter().enumerate() {
                        let e = time
                            .iter()
                            .position(|&x| (x - t).abs() < 1e-12)
                            .map(|j| eta_col[j]);
                        if let Some(e) = e.filter(|e| e.is_finite()) {
                            if (T_TOE - 0.05..=T_TOE + 0.05).contains(&t) {
                                sp += pb[k];
                                sr += rho_g * (e * KP - (yb[k] - h));
                                n += 1;
                            }
                        }
                    }
                    if n > 0 {
                        let m = Metric::against(
                            "toe_bed_pressure_window",
                            sp / n as Real,
                            sr / n as Real,
                            "Pa",
                            "mean over 0.45-0.55 s of the toe bed pressure against Eq. 35 (Kp = 1)",
                        );
                        out.push(Metric::plain(
                            "toe_bed_pressure_window_rel_error",
                            m.rel_error.unwrap_or(Real::NAN),
                            "1",
                            "mean over 0.45-0.55 s of the toe bed pressure against Eq. 35 (Kp = 1)",
                        ));
                        out.push(m);
                    }
                }
                out.push(Metric::plain(
                    "toe_eta",
                    eta,
                    "m",
                    "simulated Dirichlet level at the toe at the t = 0.5 s sample, minus h",
                ));
                let x_toe = Self::channel(l0, 1).x_toe(l0);
                let undisturbed = SolitaryWave {
                    x0: X0 + wave.celerity() * T_TOE,
                    ..wave
                };
                out.push(Metric::plain(
                    "toe_eta_solitary_profile",
                    undisturbed.eta(x_toe),
                    "m",
                    "Eq. 29 translated at sqrt(g (h + H)) to t = 0.5 s (flat bed, no reflection)",
                ));
            }
        }
        out
    }
}

impl SolitarySlope {
    fn still_metrics(
        &self,
        params: &SolverParams,
        end: Real,
        tables: &[ProbeTable],
    ) -> Vec<Metric> {
        let g = -params.gravity.y;
        let rho_g = params.rho * g;
        let h = self.depth;
        let src = "hydrostatics rho g (y_s - y), y_s = h - l0/2 (P = 0 at surface centres)";
        let mut out = Vec::new();
        if let Some(d) = tables.iter().find(|t| t.name == "diagnostics") {
            let v = d.column("max_speed").unwrap_or_default();
            out.push(Metric::against(
                "still_max_speed_end",
                v.last().copied().unwrap_or(Real::NAN),
                1e-2 * (g * h).sqrt(),
                "m/s",
                "bound 1e-2 sqrt(g h) (still-water acceptance)",
            ));
            out.push(Metric::plain(
                "still_max_speed_max",
                v.iter().copied().fold(0.0, Real::max),
                "m/s",
                "largest fluid speed over the run",
            ));
        }
        if let Some(bed) = tables.iter().find(|t| t.name == "toe_bed_pressure") {
            let t = bed.column("t").unwrap_or_default();
            let p = bed.column("p").unwrap_or_default();
            let w: Vec<Real> = t
                .iter()
                .zip(&p)
                .filter(|(t, _)| **t >= (0.1 as Real).min(0.5 * end))
                .map(|(_, p)| *p)
                .collect();
            if !w.is_empty() {
                let m = Metric::against(
                    "still_toe_bed_pressure_mean",
                    mean(&w),
                    rho_g * h,
                    "Pa",
                    src,
                );
                out.push(Metric::plain(
                    "still_toe_bed_pressure_mean_rel_error",
                    m.rel_error.unwrap_or(Real::NAN),
                    "1",
                    src,
                ));
                out.push(m);
            }
        }
        if let Some(b) = tables.iter().find(|t| t.name == "slope_band_speed") {
            let v = b.column("max_speed").unwrap_or_default();
            out.push(Metric::plain(
                "still_slope_band_max_speed",
                v.iter().copied().fold(0.0, Real::max),
                "m/s",
                "largest speed of fluid within 3 l0 of the slope over the run",
            ));
        }
        if let Some(s) = tables.iter().find(|t| t.name == "slope_hydrostatics") {
            let kind = s.column("kind").unwrap_or_default();
            let e = s.column("p_rel_error").unwrap_or_default();
            for (k, name) in [(1.0, "still_slope_wall"), (0.0, "still_slope_fluid")] {
                let v: Vec<Real> = kind
                    .iter()
                    .zip(&e)
                    .filter(|(kk, _)| **kk == k)
                    .map(|(_, e)| *e)
                    .collect();
                if v.is_empty() {
                    continue;
                }
                let rms = (v.iter().map(|x| x * x).sum::<Real>() / v.len() as Real).sqrt();
                out.push(Metric::plain(
                    &format!("{name}_pressure_rms_rel_error"),
                    rms,
                    "1",
                    "(P - rho g (y_s - y))/(rho g h) over the slope band at the end time",
                ));
                out.push(Metric::plain(
                    &format!("{name}_pressure_mean_rel_error"),
                    mean(&v),
                    "1",
                    "(P - rho g (y_s - y))/(rho g h) over the slope band at the end time",
                ));
            }
        }
        out
    }
}

fn mean(v: &[Real]) -> Real {
    v.iter().sum::<Real>() / v.len() as Real
}

/// Index and value of the largest finite entry.
fn argmax(v: &[Real]) -> Option<(usize, Real)> {
    v.iter()
        .copied()
        .enumerate()
        .filter(|(_, x)| x.is_finite())
        .fold(None, |acc, (i, x)| match acc {
            Some((_, best)) if best >= x => acc,
            _ => Some((i, x)),
        })
}

/// The registered sweep: h = 0.5, 0.6, ..., 1.0 m at H = 0.2 m, one [`SolitarySlope`] run each.
/// Used as a single case (`build`, `probes`, `metrics`) it is the h = 0.5 m member.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct SolitarySlopeSweep {
    /// Initial velocity field of every member.
    pub velocity: SolitaryVelocity,
}

impl SolitarySlopeSweep {
    fn single(&self) -> SolitarySlope {
        SolitarySlope {
            velocity: self.velocity,
            ..SolitarySlope::member(TOE_DEPTH)
        }
    }
}

impl Case for SolitarySlopeSweep {
    fn id(&self) -> &'static str {
        match self.velocity {
            SolitaryVelocity::Consistent => "solitary-slope",
            SolitaryVelocity::PaperEq30 => "solitary-slope-eq30",
        }
    }
    fn title(&self) -> &'static str {
        "Solitary-wave run-up on a 45-degree slope (paper section 5.3)"
    }
    fn build(&self, resolution: Real) -> Result<Scene, CaseError> {
        self.single().build(resolution)
    }
    fn probes(&self, scene: &Scene) -> Vec<Box<dyn Probe>> {
        self.single().probes(scene)
    }
    fn metrics(&self, params: &SolverParams, end: Real, tables: &[ProbeTable]) -> Vec<Metric> {
        self.single().metrics(params, end, tables)
    }
    fn sweep(&self) -> Vec<(String, Box<dyn Case>)> {
        SWEEP
            .iter()
            .map(|&h| {
                let c: Box<dyn Case> = Box::new(SolitarySlope {
                    velocity: self.velocity,
                    ..SolitarySlope::member(h)
                });
                (format!("[h={h:.2}]"), c)
            })
            .collect()
    }
}
