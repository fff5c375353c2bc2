//! Solitary-wave run-up on a vertical wall (paper section 5.2, Eqs. 29-32, Figs. 4-6).
//!
//! The scenes (every sweep member, the `-eq30` variant, the flume) are built by the
//! case-file loader from the shipped `mps-cases/cases/solitary-wall.toml` and
//! `solitary-flume.toml` ([`WALL_FILE`], [`FLUME_FILE`], compiled in; [`member_file`]);
//! [`wave_tank_scene`] is the former Rust builder, kept as the bit-identical twin the tests
//! compare with. The probes and metrics below are Rust.
//!
//! Tank 3 m long with vertical end walls, still depth h = 0.5 m. A solitary wave (Eq. 29)
//! starts in the left part and runs to the right wall; the sweep covers H/h = 0.30, 0.35, ...,
//! 0.60 (the paper's H = 0.15-0.30 m), one run per value ([`SolitaryWallSweep`], CLI case
//! `solitary-wall`; [`SolitaryWall`] is one member).
//!
//! * **Resolution.** The paper's spacing is 0.035 m (~1600 particles). We take
//!   `l0 = h/14 = 0.0357 m`, so that both h (14 rows) and L (84 columns) are whole multiples
//!   of l0 (0.035 m divides neither); 1176 still-water particles plus the wave volume
//!   (about 1440 fluid particles at H/h = 0.40). `--resolution F` uses `round(14 F)` rows.
//! * **Time step.** dt_max = 0.003 s (the paper's); Courant Cr = 0.2 (Eq. 31); the gravity-wave
//!   limit uses `wave_speed = sqrt(g (h + H))` (conservative: the crest speed). At the paper
//!   resolution the wave limit gives 0.0047-0.0050 s, so 0.003 s binds until the run-up jet
//!   makes the Courant limit bind.
//! * **Crest position.** `x0 = 1.2 m = 0.4 L` for every H/h (documented choice). The guide's
//!   placement `eta(0) = 0.05 H` needs `x0 = 2.18/k` = 1.6-2.3 m (H/h = 0.6-0.3) and the same
//!   distance again before the right wall, i.e. a 3.2-4.6 m run in a 3 m tank: impossible.
//!   With x0 = 1.2 m, `eta(0)/H` = 0.34 (H/h = 0.3) ... 0.15 (0.6) at the left wall and
//!   `eta(L)/H` = 0.12 ... 0.03 at the right wall; the crest runs 1.8 m, and the maximum
//!   run-up falls at t ~ 0.7-0.8 s, as in the paper's Fig. 5 (highest run-up at 0.7 s).
//! * **Initial state.** Lattice sites below `h + eta(x)` (centres at `(i + 1/2) l0`), velocity
//!   [`SolitaryVelocity::Consistent`] by default (guide F4) or the paper's Eq. 30 (case
//!   `solitary-wall-eq30`), hydrostatic pressure `rho g (y_s(x) - y)` below the highest particle
//!   centre `y_s` of each column (the PPE's Dirichlet level; the first projection then only
//!   corrects it).
//! * **End time** 1.5 s: about twice the time of the maximum run-up (`t_runup_max` is reported
//!   so the choice can be checked).
//!
//! Measurements (probe [`RunUpProbe`], tables `runup` and `crest`):
//! * **Connected fluid**: fluid particles reached by a flood fill from the lowest fluid particle
//!   (deep water at the bed) through links `|r_ij| <= 1.5 l0`, and with `n_i >= 0.5 n0`; this
//!   drops splash, droplets and isolated particles.
//! * **Wall contact elevation** `z_contact(t)`: the highest connected particle whose centre is
//!   within 1.5 l0 of the right wall plane `x = L` (i.e. `L - x_i <= 1.5 l0`), plus `l0/2` (the
//!   particle's top: at rest this gives exactly h). `z_contact_2` additionally requires a second
//!   film layer: another connected particle at `0.5 l0 < x_i - x_j`, `L - x_j <= 2.5 l0`,
//!   `|y_j - y_i| <= 0.75 l0`. Run-up `R = max_t z_contact - h`.
//! * **Surface elevation** `eta(x)` in bins of width l0: the highest connected centre + l0/2 - h.
//!   Crest: the highest bin left of `L - 0.5 m` (so the water piled up at the wall by the
//!   reflected front is not taken for the crest), refined by a least-squares parabola through
//!   the bins within `0.5/k` of the current estimate, recentred on the vertex until it stops
//!   moving (averages the +-l0/2 particle quantisation); the vertex gives the crest position
//!   and height.
//! * **Celerity**: least-squares slope of the crest position over the samples with
//!   `x0 + 0.15 m <= x_crest <= L - 0.9 m` ([`celerity_fit`]), against `sqrt(g (h + H))`
//!   (metrics `celerity`, `celerity_rel_error`, and `celerity_window_s`, the window's
//!   duration). **Crest height loss**: `(H - eta_crest)/H` with `eta_crest` the mean crest
//!   height over the last 5 samples of that window.
//!
//!   **Reference.** `c = sqrt(g (h + H))` is the solitary-wave celerity to first order in
//!   H/h (Boussinesq 1872; Rayleigh 1876), the celerity of the Eq. 29 profile with
//!   `k = sqrt(3H/(4h^3))`. Higher-order solutions give slightly lower values (Fenton 1972's
//!   ninth-order series `c^2/(g h) = 1 + e - e^2/20 - 3 e^3/70 - ...`, e = H/h, quoted from
//!   memory: -0.2% at e = 0.3, -1% at e = 0.6); the reference stays the first-order one.
//!
//!   **This tank cannot measure the celerity to 2%** (measured at the paper resolution, closure
//!   none, 1 thread, from the surface bins of every step, [`surface_bins`] and [`crest_fit`],
//!   in this 3 m tank (2211 particles with the walls at H/h = 0.30, 234 steps to 0.7 s) and in a
//!   10 m flume with the same wave, l0 and solver ([`flume_celerity`]; 5758 particles with the
//!   walls, ~4160 fluid, 534 steps to 1.6 s);
//!   the short-window numbers below are an offline refit of those per-step crests):
//!   * The window is 0.22-0.26 s (`celerity_window_s`), and over so short a window the crest
//!     speed is not yet steady: in the flume, fitted over the same 0.75 m of travel, the
//!     crest speed is +0.5% / -2.1% / -0.3% off at H/h = 0.30 / 0.40 / 0.60, and over the
//!     first 0.64-0.71 m (0.2 s) +3.8% / +8.0% / -3.9% (the initial state adjusts and the crest
//!     speed oscillates by +-8% on a 0.1 s scale).
//!   * After ~0.2 s the tank's crest runs ahead of the flume's: the wave's front reaches the
//!     wall at t = 0 (`eta(L)/H` = 0.12 at H/h = 0.30) and the water piled up there by the
//!     reflection raises the profile ahead of the crest, so the parabola's vertex moves toward
//!     the wall. At H/h = 0.30 the tank and flume crests agree to 0.02 m up to t = 0.15 s and
//!     then separate (0.09 m at 0.27 s, 0.19 m at 0.30 s; the tank crest also grows, to
//!     1.04 H at 0.27 s and 1.15 H at 0.36 s, the flume's stays at 1.00-1.03 H). Hence the
//!     tank's +16% (H/h = 0.30), +7.1% (0.40), +1.4% (0.60). (A linear superposition of
//!     the incident wave and its mirror image about the wall, crest = maximum of the sum,
//!     gives +13% / +7% / +2.4% with the untruncated image, but 0% with the image truncated
//!     at the reflected front `x > L - c t` that linear theory actually predicts: the bias is
//!     the nonlinear pile-up at the wall, not a removable linear image.)
//!   * In the flume (crest window 3.65-7.0 m, 1.20-1.29 s, 401-430 samples, 4158-4260 fluid
//!     particles) the crest speed is within 2% of `sqrt(g (h + H))` at every H/h of the
//!     sweep: +1.10%, +1.23%, -0.04%, -0.88%, -0.21%, +0.11%, -0.18% at H/h = 0.30, 0.35,
//!     ..., 0.60 (`cargo run --release -p mps-cases --example
//!     solitary_flume`; the `--ignored` test
//!     `flume_celerity_is_within_two_percent_of_sqrt_g_h_plus_h` checks 0.30, 0.40, 0.60).
//!     So the simulated wave is neither slow nor fast; the tank's `celerity_rel_error`
//!     measures the window, and is kept (public metric) with that caveat.

use crate::casefile::{self, CaseFile};
use crate::geometry::{solid_layers, Tank};
pub use crate::measure::{celerity_fit, connected_fluid, crest_fit, surface_bins};
use crate::probes::{Probe, ProbeTable};
use crate::solitary::{
    fill_solitary, hydrostatic_pressure_columns, SolitaryVelocity, SolitaryWave,
};
use crate::{Case, CaseError, Metric, Scene};
use mps_core::io::checkpoint::{DecodeError, Decoder, Encoder};
use mps_core::math::{Real, Vec2};
use mps_core::{ParticleKind, ParticleSet, Simulation, SolverParams};

/// Tank length L (m).
pub const LENGTH: Real = 3.0;
/// Still-water depth h (m).
pub const DEPTH: Real = 0.5;
/// Fluid rows below still water at the paper resolution (`l0 = h/14 = 0.0357 m`).
pub const ROWS_PAPER: i64 = 14;
/// Initial crest position x0 (m) from the left wall.
pub const X0: Real = 1.2;
/// Height of the side walls above the bed (m).
pub const WALL_HEIGHT: Real = 2.0;
/// Default end time (s).
pub const END_TIME: Real = 1.5;
/// The sweep of H/h.
pub const SWEEP: [Real; 7] = [0.30, 0.35, 0.40, 0.45, 0.50, 0.55, 0.60];
/// Start of the celerity window: crest at `x0 + WINDOW_START` (m).
pub const WINDOW_START: Real = 0.15;
/// End of the celerity window: crest at `L - WINDOW_END` (m).
pub const WINDOW_END: Real = 0.9;
/// The crest is searched left of `L - CREST_SEARCH_GAP` (m).
pub const CREST_SEARCH_GAP: Real = 0.5;
/// Half-width of the crest parabola fit, `CREST_FIT_KX / k` (sech^2 drops to 0.79 there).
pub const CREST_FIT_KX: Real = 0.5;
/// Paper Eq. 32: `R/h = 2.862 (H/h)^1.230`.
pub const EQ32_A: Real = 2.862;
/// Exponent of Eq. 32.
pub const EQ32_B: Real = 1.230;
/// Source label of the celerity reference.
pub const CELERITY_SOURCE: &str = "sqrt(g (h + H)) (solitary-wave celerity to first order in \
                                   H/h; Boussinesq 1872, Rayleigh 1876)";
/// Source label of the Eq. 32 reference.
pub const EQ32_SOURCE: &str = "paper Eq. 32 (the paper's fit to its own MPS results)";

/// Metric key `name[H/h=0.40]`.
pub fn key(name: &str, h_over_h: Real) -> String {
    format!("{name}[H/h={h_over_h:.2}]")
}

/// Eq. 32 run-up `R/h` at `H/h`.
pub fn eq32(h_over_h: Real) -> Real {
    EQ32_A * h_over_h.powf(EQ32_B)
}

/// Fluid rows below still water at resolution factor `resolution`.
fn rows(resolution: Real) -> Result<i64, CaseError> {
    let n = ((ROWS_PAPER as Real) * resolution).round() as i64;
    if n < 4 {
        return Err(CaseError::InvalidOption(format!(
            "resolution {resolution} gives fewer than 4 particle rows in the depth"
        )));
    }
    Ok(n)
}

/// One run of the solitary-wave wall case at a given H/h.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SolitaryWall {
    /// Wave height over still depth.
    pub h_over_h: Real,
    /// Initial velocity field.
    pub velocity: SolitaryVelocity,
}

impl SolitaryWall {
    /// The wave of this run (gravity 9.81 m/s^2, as `SolverParams::default`).
    pub fn wave(&self, g: Real) -> SolitaryWave {
        SolitaryWave {
            depth: DEPTH,
            height: self.h_over_h * DEPTH,
            x0: X0,
            g,
        }
    }
}

impl Case for SolitaryWall {
    fn id(&self) -> &'static str {
        match self.velocity {
            SolitaryVelocity::Consistent => "solitary-wall",
            SolitaryVelocity::PaperEq30 => "solitary-wall-eq30",
        }
    }
    fn title(&self) -> &'static str {
        "Solitary-wave run-up on a vertical wall (paper section 5.2), one H/h"
    }
    fn build(&self, resolution: Real) -> Result<Scene, CaseError> {
        file_scene(self, "solitary-wall.toml", WALL_FILE, resolution)
    }
    fn probes(&self, scene: &Scene) -> Vec<Box<dyn Probe>> {
        let k = self.wave(-scene.params.gravity.y).k();
        let mut v: Vec<Box<dyn Probe>> =
            vec![Box::new(RunUpProbe::new(scene.params.l0, CREST_FIT_KX / k))];
        // Field snapshots for the paper's Figs. 5 and 6 (H/h = 0.4 only, to keep output small).
        if (self.h_over_h - 0.40).abs() < 1e-9 {
            v.push(Box::new(crate::probes::Snapshots::new(vec![0.4, 0.7, 1.0])));
        }
        v
    }
    fn metrics(&self, params: &SolverParams, _end: Real, tables: &[ProbeTable]) -> Vec<Metric> {
        let g = -params.gravity.y;
        let wave = self.wave(g);
        let hh = self.h_over_h;
        let mut out = Vec::new();
        if let Some(t) = tables.iter().find(|t| t.name == "runup") {
            let time = t.column("t").unwrap_or_default();
            for (col, name) in [
                ("z_contact", "R_over_h"),
                ("z_contact_2", "R_over_h_2layers"),
            ] {
                let z = t.column(col).unwrap_or_default();
                let (k, zmax) = z.iter().enumerate().filter(|(_, v)| v.is_finite()).fold(
                    (usize::MAX, Real::NEG_INFINITY),
                    |acc, (i, &v)| {
                        if v > acc.1 {
                            (i, v)
                        } else {
                            acc
                        }
                    },
                );
                if k == usize::MAX {
                    continue;
                }
                let r = (zmax - DEPTH) / DEPTH;
                out.push(Metric::against(
                    &key(name, hh),
                    r,
                    eq32(hh),
                    "1",
                    EQ32_SOURCE,
                ));
                if name == "R_over_h" {
                    out.push(Metric::plain(
                        &key("t_runup_max", hh),
                        time[k],
                        "s",
                        "time of the maximum wall contact elevation (1 layer)",
                    ));
                    out.push(Metric::against(
                        &key("R_over_h_linear_ref", hh),
                        r,
                        2.0 * hh,
                        "1",
                        "linear long-wave limit R = 2H (valid for small H/h only)",
                    ));
                }
            }
        }
        if let Some(t) = tables.iter().find(|t| t.name == "crest") {
            let time = t.column("t").unwrap_or_default();
            let xc = t.column("x_crest").unwrap_or_default();
            let ec = t.column("eta_crest").unwrap_or_default();
            if let Some((c, a, b)) =
                celerity_fit(&time, &xc, X0 + WINDOW_START, LENGTH - WINDOW_END)
            {
                let src = CELERITY_SOURCE;
                let m = Metric::against(&key("celerity", hh), c, wave.celerity(), "m/s", src);
                out.push(Metric::plain(
                    &key("celerity_rel_error", hh),
                    m.rel_error.unwrap_or(Real::NAN),
                    "1",
                    src,
                ));
                out.push(m);
                out.push(Metric::plain(
                    &key("celerity_window_s", hh),
                    time[b] - time[a],
                    "s",
                    "duration of the celerity window (too short for a 2% celerity: module doc)",
                ));
                let tail = &ec[(b + 1).saturating_sub(5).max(a)..=b];
                let e = tail.iter().sum::<Real>() / tail.len() as Real;
                out.push(Metric::plain(
                    &key("crest_height_loss_rel", hh),
                    (wave.height - e) / wave.height,
                    "1",
                    "(H - crest height at the end of the celerity window)/H",
                ));
            }
        }
        out
    }
}

/// The registered sweep: H/h = 0.30, ..., 0.60, one [`SolitaryWall`] run each. Used as a
/// single case (`build`, `probes`, `metrics`) it is the H/h = 0.40 member (paper Figs. 5-6).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct SolitaryWallSweep {
    /// Initial velocity field of every member.
    pub velocity: SolitaryVelocity,
}

impl SolitaryWallSweep {
    fn single(&self) -> SolitaryWall {
        SolitaryWall {
            h_over_h: 0.40,
            velocity: self.velocity,
        }
    }
}

impl Case for SolitaryWallSweep {
    fn id(&self) -> &'static str {
        self.single().id()
    }
    fn title(&self) -> &'static str {
        match self.velocity {
            SolitaryVelocity::Consistent => {
                "Solitary-wave run-up on a vertical wall (paper section 5.2)"
            }
            SolitaryVelocity::PaperEq30 => {
                "Solitary-wave run-up on a vertical wall (paper section 5.2), Eq. 30 velocity"
            }
        }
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
            .map(|&hh| {
                let c: Box<dyn Case> = Box::new(SolitaryWall {
                    h_over_h: hh,
                    velocity: self.velocity,
                });
                (format!("[H/h={hh:.2}]"), c)
            })
            .collect()
    }
}

/// Wall contact elevation and crest tracking; tables `runup` (t [s], z_contact [m],
/// z_contact_2 [m]) and `crest` (t [s], x_crest [m], eta_crest [m]).
pub struct RunUpProbe {
    l0: Real,
    half_width: Real,
    runup: ProbeTable,
    crest: ProbeTable,
}

impl RunUpProbe {
    /// A probe for spacing `l0` (m), crest fit over `half_width` (m) either side.
    pub fn new(l0: Real, half_width: Real) -> Self {
        Self {
            l0,
            half_width,
            runup: ProbeTable::new(
                "runup",
                &[("t", "s"), ("z_contact", "m"), ("z_contact_2", "m")],
            ),
            crest: ProbeTable::new("crest", &[("t", "s"), ("x_crest", "m"), ("eta_crest", "m")]),
        }
    }

    /// Samples a state (also usable on the initial state, before any step).
    /// `half_width` (m) is the half-width of the crest fit (see the module doc). Returns
    /// `[t, z_contact, z_contact_2, x_crest, eta_crest]`.
    pub fn measure(sim: &Simulation, half_width: Real) -> [Real; 5] {
        let p = &sim.particles;
        let l0 = sim.params.l0;
        let ok = connected_fluid(sim);
        let idx: Vec<usize> = (0..p.len()).filter(|&i| ok[i]).collect();
        // Wall contact, 1 and 2 layers.
        let near: Vec<usize> = idx
            .iter()
            .copied()
            .filter(|&i| LENGTH - p.pos[i].x <= 1.5 * l0)
            .collect();
        let band: Vec<usize> = idx
            .iter()
            .copied()
            .filter(|&i| LENGTH - p.pos[i].x <= 2.5 * l0)
            .collect();
        let mut z1 = Real::NAN;
        let mut z2 = Real::NAN;
        for &i in &near {
            let r = p.pos[i];
            let top = r.y + 0.5 * l0;
            if !(z1 >= top) {
                z1 = top;
            }
            let second = band.iter().any(|&j| {
                j != i && r.x - p.pos[j].x > 0.5 * l0 && (p.pos[j].y - r.y).abs() <= 0.75 * l0
            });
            if second && !(z2 >= top) {
                z2 = top;
            }
        }
        // Surface elevation in bins of width l0, crest.
        let top = surface_bins(sim, &ok, (LENGTH / l0).round() as usize, DEPTH);
        let (xc, emax) = crest_fit(&top, l0, half_width, LENGTH - CREST_SEARCH_GAP);
        [sim.t, z1, z2, xc, emax]
    }
}

impl Probe for RunUpProbe {
    fn sample(&mut self, sim: &Simulation) {
        debug_assert!((sim.params.l0 - self.l0).abs() < 1e-12);
        let [t, z1, z2, xc, e] = Self::measure(sim, self.half_width);
        self.runup.rows.push(vec![t, z1, z2]);
        self.crest.rows.push(vec![t, xc, e]);
    }
    fn finish(self: Box<Self>) -> Vec<ProbeTable> {
        vec![self.runup, self.crest]
    }
    fn save_state(&self, w: &mut Encoder) {
        self.runup.encode(w);
        self.crest.encode(w);
    }
    fn load_state(&mut self, r: &mut Decoder) -> Result<(), DecodeError> {
        self.runup.restore(r)?;
        self.crest.restore(r)
    }
}

/// Length of the celerity flume (m), see [`flume_celerity`].
pub const FLUME_LENGTH: Real = 10.0;
/// Initial crest position in the celerity flume (m): `eta/H` at the left wall is below 0.005
/// for every H/h of the sweep, and the front is 6.5 m from the right wall.
pub const FLUME_X0: Real = 3.5;
/// End time of the celerity flume run (s): the crest travels ~4 m.
pub const FLUME_END_TIME: Real = 1.6;
/// End of the flume's celerity window: crest at `FLUME_LENGTH - FLUME_WINDOW_END` (m), where
/// `eta/H` of the (undisturbed) front at the right wall is below 1e-3.
pub const FLUME_WINDOW_END: Real = 3.0;

/// Crest celerity of the same wave in a long flume ([`flume_celerity`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FlumeCelerity {
    /// Least-squares crest speed over the window (m/s).
    pub celerity: Real,
    /// `celerity / sqrt(g (h + H)) - 1`.
    pub rel_error: Real,
    /// Window duration (s).
    pub window_s: Real,
    /// Crest samples in the window.
    pub samples: usize,
    /// Fluid particles.
    pub particles: usize,
}

/// The shipped case file `mps-cases/cases/solitary-wall.toml` (compiled in): the scenes of
/// [`SolitaryWall`] are built from its sweep members by the case-file loader.
pub const WALL_FILE: &str = include_str!("../cases/solitary-wall.toml");
/// The shipped case file `mps-cases/cases/solitary-flume.toml` (compiled in), the scenes of
/// [`SolitaryFlume`] and [`flume_scene`].
pub const FLUME_FILE: &str = include_str!("../cases/solitary-flume.toml");

/// The sweep member of the shipped file `name` (text `text`) for `case`: the member
/// labelled `H/h=<h_over_h>`, with `initial.velocity = "paper-eq30"` for that variant.
pub fn member_file(case: &SolitaryWall, name: &str, text: &str) -> Result<CaseFile, CaseError> {
    let label = format!("H/h={:.2}", case.h_over_h);
    let m = casefile::shipped(name, text)?.member(&label)?;
    Ok(match case.velocity {
        SolitaryVelocity::Consistent => m,
        SolitaryVelocity::PaperEq30 => with_velocity(m, &label, "paper-eq30")?,
    })
}

/// The member `label` of `m` with `initial.velocity = "<velocity>"` merged in.
fn with_velocity(m: CaseFile, label: &str, velocity: &str) -> Result<CaseFile, CaseError> {
    let set: toml::Table =
        toml::from_str(&format!("initial.velocity = \"{velocity}\"")).expect("a valid override");
    Ok(m.member_of(&set, label, None)?)
}

/// The scene of `case` from the shipped file `name` at `resolution` (the same checks of
/// H/h and of the row count as [`wave_tank_scene`]).
fn file_scene(
    case: &SolitaryWall,
    name: &str,
    text: &str,
    resolution: Real,
) -> Result<Scene, CaseError> {
    check_member(case, resolution)?;
    Ok(member_file(case, name, text)?.build_scene(resolution)?)
}

/// The checks of [`file_scene`]: H/h in (0, 0.8) and at least 4 rows in the depth.
fn check_member(case: &SolitaryWall, resolution: Real) -> Result<(), CaseError> {
    if !(case.h_over_h > 0.0 && case.h_over_h < 0.8) {
        return Err(CaseError::InvalidOption(format!(
            "H/h = {} outside (0, 0.8)",
            case.h_over_h
        )));
    }
    rows(resolution)?;
    Ok(())
}

/// The scene of `case`'s wave (h, H, initial velocity, spacing) in a tank of length
/// `length` (m) with vertical end walls and the crest at `x0` (m), built directly with the
/// Rust geometry builders: the naive twin of the shipped files, kept for the test that the
/// two are bit-identical (`tests/builtin_files.rs`).
pub fn wave_tank_scene(
    case: &SolitaryWall,
    length: Real,
    x0: Real,
    end_time: Real,
    resolution: Real,
) -> Result<Scene, CaseError> {
    if !(case.h_over_h > 0.0 && case.h_over_h < 0.8) {
        return Err(CaseError::InvalidOption(format!(
            "H/h = {} outside (0, 0.8)",
            case.h_over_h
        )));
    }
    let ny = rows(resolution)?;
    let l0 = DEPTH / ny as Real;
    let nx = (length / l0).round() as i64;
    let mut params = SolverParams {
        l0,
        ..Default::default()
    };
    let g = -params.gravity.y;
    let wave = SolitaryWave { x0, ..case.wave(g) };
    let layers = solid_layers(params.radii.laplacian.max(params.radii.number_density));
    let ny_wall = (WALL_HEIGHT / l0).round() as i64;
    let mut p = ParticleSet::new();
    Tank {
        nx,
        ny_wall,
        layers,
        left_wall: true,
        right_wall: true,
    }
    .build(l0, &mut p);
    let top = fill_solitary(&mut p, l0, nx, &wave, case.velocity);
    hydrostatic_pressure_columns(&mut p, params.rho, g, l0, &top);
    let pad = (layers as Real + 2.0) * l0;
    params.domain_min = Vec2::new(-pad, -pad);
    params.domain_max = Vec2::new(length + pad, 2.0 * WALL_HEIGHT);
    params.time.dt_max = 0.003;
    params.time.wave_speed = wave.celerity();
    Ok(Scene {
        particles: p,
        params,
        bodies: Vec::new(),
        end_time,
    })
}

/// The flume scene of [`SolitaryWall`] `case`: the same wave (h, H, initial velocity) and
/// spacing in a flume of length [`FLUME_LENGTH`] with the crest at [`FLUME_X0`].
pub fn flume_scene(case: &SolitaryWall, resolution: Real) -> Result<Scene, CaseError> {
    file_scene(case, "solitary-flume.toml", FLUME_FILE, resolution)
}

fn flume_wave(case: &SolitaryWall, g: Real) -> SolitaryWave {
    SolitaryWave {
        x0: FLUME_X0,
        ..case.wave(g)
    }
}

/// Runs the wave of [`SolitaryWall`] (same h, H, l0, initial state and solver; closure none,
/// the higher-order variant) in the flume of [`flume_scene`], tracks the crest with
/// [`crest_fit`] after every step, and fits its speed over
/// `FLUME_X0 + WINDOW_START <= x_crest <= FLUME_LENGTH - FLUME_WINDOW_END` (about 1.3 s).
///
/// Why a flume: in the paper's 3 m tank the celerity window is 0.22-0.26 s long and the crest
/// is dragged toward the wall by the reflected front after ~0.2 s (module doc, "Celerity"), so
/// the tank's `celerity_rel_error` is not a celerity measurement. The registered case
/// `solitary-flume` ([`SolitaryFlumeSweep`]) runs the same measurement through the harness.
pub fn flume_celerity(case: &SolitaryWall, resolution: Real) -> Result<FlumeCelerity, CaseError> {
    let mut scene = flume_scene(case, resolution)?;
    // Closure none, the higher-order variant, the shifting scaled to `resolution`: the
    // harness's own configuration of a run.
    let opts = crate::RunOptions {
        resolution,
        ..crate::RunOptions::default()
    };
    crate::configure_params(case, &mut scene.params, &opts);
    let l0 = scene.params.l0;
    let wave = flume_wave(case, -scene.params.gravity.y);
    let particles = scene.particles.count(ParticleKind::Fluid);
    let mut sim = Simulation::new(scene.particles, scene.params)?;
    let mut probe = FlumeCrestProbe::new(l0, CREST_FIT_KX / wave.k());
    while sim.t < FLUME_END_TIME - 1e-12 {
        sim.step_capped(FLUME_END_TIME - sim.t)?;
        probe.sample(&sim);
    }
    let time: Vec<Real> = probe.table.rows.iter().map(|r| r[0]).collect();
    let xc: Vec<Real> = probe.table.rows.iter().map(|r| r[1]).collect();
    let (c, a, b) = flume_fit(&time, &xc)
        .ok_or_else(|| CaseError::InvalidOption("flume: crest never crossed the window".into()))?;
    Ok(FlumeCelerity {
        celerity: c,
        rel_error: c / wave.celerity() - 1.0,
        window_s: time[b] - time[a],
        samples: b - a + 1,
        particles,
    })
}

fn flume_fit(time: &[Real], xc: &[Real]) -> Option<(Real, usize, usize)> {
    celerity_fit(
        time,
        xc,
        FLUME_X0 + WINDOW_START,
        FLUME_LENGTH - FLUME_WINDOW_END,
    )
}

/// Crest tracking in the flume: table `crest` (t [s], x_crest [m], eta_crest [m]).
pub struct FlumeCrestProbe {
    l0: Real,
    half_width: Real,
    table: ProbeTable,
}

impl FlumeCrestProbe {
    /// A probe for spacing `l0` (m), crest fit over `half_width` (m) either side.
    pub fn new(l0: Real, half_width: Real) -> Self {
        Self {
            l0,
            half_width,
            table: ProbeTable::new("crest", &[("t", "s"), ("x_crest", "m"), ("eta_crest", "m")]),
        }
    }
}

impl Probe for FlumeCrestProbe {
    fn sample(&mut self, sim: &Simulation) {
        let ok = connected_fluid(sim);
        let nb = (FLUME_LENGTH / self.l0).round() as usize;
        let top = surface_bins(sim, &ok, nb, DEPTH);
        let (x, e) = crest_fit(
            &top,
            self.l0,
            self.half_width,
            FLUME_LENGTH - CREST_SEARCH_GAP,
        );
        self.table.rows.push(vec![sim.t, x, e]);
    }
    crate::probes::single_table_state!();
}

/// The initial state of the celerity flume.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum FlumeStart {
    /// Eq. 29 with the consistent long-wave velocity: the wall case's wave (`solitary-flume`).
    #[default]
    LongWave,
    /// The exact irrotational solitary wave of the same height (`solitary-flume-exact`,
    /// [`crate::solitary_exact`]), whose celerity is known exactly.
    Exact,
}

/// Source of `flume_celerity_exact_rel_error`.
pub const EXACT_CELERITY_SOURCE: &str = "exact celerity F sqrt(g h) of the irrotational \
    solitary wave of this H/h (Babenko equation, Clamond & Dutykh 2013; mps_cases::solitary_exact)";

/// One member of the celerity flume (case `solitary-flume`, or `solitary-flume-exact` with
/// the exact wave): the wave of `SolitaryWall { h_over_h, consistent velocity }` in the long
/// flume of [`flume_scene`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SolitaryFlume {
    /// Wave height over still depth.
    pub h_over_h: Real,
    /// Initial state.
    pub start: FlumeStart,
}

impl SolitaryFlume {
    fn wall(&self) -> SolitaryWall {
        SolitaryWall {
            h_over_h: self.h_over_h,
            velocity: SolitaryVelocity::Consistent,
        }
    }
}

impl Case for SolitaryFlume {
    fn id(&self) -> &'static str {
        SolitaryFlumeSweep { start: self.start }.id()
    }
    fn title(&self) -> &'static str {
        SolitaryFlumeSweep { start: self.start }.title()
    }
    fn build(&self, resolution: Real) -> Result<Scene, CaseError> {
        match self.start {
            FlumeStart::LongWave => flume_scene(&self.wall(), resolution),
            FlumeStart::Exact => {
                // the shipped flume member with the exact wave in place of Eq. 29
                check_member(&self.wall(), resolution)?;
                let label = format!("H/h={:.2}", self.h_over_h);
                let m = member_file(&self.wall(), "solitary-flume.toml", FLUME_FILE)?;
                Ok(with_velocity(m, &label, "exact")?.build_scene(resolution)?)
            }
        }
    }
    fn probes(&self, scene: &Scene) -> Vec<Box<dyn Probe>> {
        let k = self.wall().wave(-scene.params.gravity.y).k();
        vec![Box::new(FlumeCrestProbe::new(
            scene.params.l0,
            CREST_FIT_KX / k,
        ))]
    }
    fn metrics(&self, params: &SolverParams, _end: Real, tables: &[ProbeTable]) -> Vec<Metric> {
        let hh = self.h_over_h;
        let key = |m: &str| format!("{m}[H/h={hh:.2}]");
        let wave = flume_wave(&self.wall(), -params.gravity.y);
        let mut out = Vec::new();
        if let Some(t) = tables.iter().find(|t| t.name == "crest") {
            let time = t.column("t").unwrap_or_default();
            let xc = t.column("x_crest").unwrap_or_default();
            if let Some((c, a, b)) = flume_fit(&time, &xc) {
                let m = Metric::against(
                    &key("flume_celerity"),
                    c,
                    wave.celerity(),
                    "m/s",
                    CELERITY_SOURCE,
                );
                out.push(Metric::plain(
                    &key("flume_celerity_rel_error"),
                    m.rel_error.unwrap_or(Real::NAN),
                    "1",
                    CELERITY_SOURCE,
                ));
                out.push(m);
                let exact = crate::solitary_exact::ExactSolitaryWave::new(
                    DEPTH,
                    hh * DEPTH,
                    FLUME_X0,
                    -params.gravity.y,
                    &crate::solitary_exact::ExactSolitaryParams::default(),
                );
                if let Ok(w) = exact {
                    out.push(Metric::plain(
                        &key("flume_celerity_exact_rel_error"),
                        c / w.celerity() - 1.0,
                        "1",
                        EXACT_CELERITY_SOURCE,
                    ));
                }
                out.push(Metric::plain(
                    &key("flume_celerity_window_s"),
                    time[b] - time[a],
                    "s",
                    "duration of the flume's celerity window",
                ));
            }
        }
        out
    }
}

/// The celerity flume over the wall sweep's H/h (CLI case `solitary-flume`; with the exact
/// wave, `solitary-flume-exact`).
#[derive(Clone, Copy, Debug, Default)]
pub struct SolitaryFlumeSweep {
    /// Initial state of every member.
    pub start: FlumeStart,
}

impl SolitaryFlumeSweep {
    fn member(&self, h_over_h: Real) -> SolitaryFlume {
        SolitaryFlume {
            h_over_h,
            start: self.start,
        }
    }
}

impl Case for SolitaryFlumeSweep {
    fn id(&self) -> &'static str {
        match self.start {
            FlumeStart::LongWave => "solitary-flume",
            FlumeStart::Exact => "solitary-flume-exact",
        }
    }
    fn title(&self) -> &'static str {
        match self.start {
            FlumeStart::LongWave => {
                "Solitary-wave celerity in a 10 m flume (the waves of section 5.2)"
            }
            FlumeStart::Exact => {
                "Celerity of the exact solitary wave in a 10 m flume (verification)"
            }
        }
    }
    fn build(&self, resolution: Real) -> Result<Scene, CaseError> {
        self.member(0.40).build(resolution)
    }
    fn probes(&self, scene: &Scene) -> Vec<Box<dyn Probe>> {
        self.member(0.40).probes(scene)
    }
    fn metrics(&self, params: &SolverParams, end: Real, tables: &[ProbeTable]) -> Vec<Metric> {
        self.member(0.40).metrics(params, end, tables)
    }
    fn sweep(&self) -> Vec<(String, Box<dyn Case>)> {
        SWEEP
            .iter()
            .map(|&hh| {
                let c: Box<dyn Case> = Box::new(self.member(hh));
                (format!("[H/h={hh:.2}]"), c)
            })
            .collect()
    }
}
