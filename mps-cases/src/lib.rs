//! # mps-cases: the paper's benchmark cases, their geometry and their probes
//!
//! Each case ([`Case`]) builds a [`Scene`] (particles + solver parameters) at a resolution,
//! declares its probes, and turns the finished probe tables into [`Metric`] rows scored
//! against analytic or published references. [`run_case`] is the one driver every case
//! shares; it never branches on the turbulence closure (house rule 4).

pub mod casefile;
pub mod control;
pub mod dam_break;
pub mod geometry;
pub mod landslide;
pub mod measure;
pub mod probes;
pub mod solitary;
pub mod solitary_exact;
pub mod solitary_slope;
pub mod solitary_wall;
pub mod still_water;
pub mod sweep;

pub use control::{RunControl, SnapshotFormat};
use mps_core::body::RigidBody;
use mps_core::math::Real;
use mps_core::step::DomainExit;
use mps_core::step::StageTimes;
use mps_core::{
    ClosureSpec, MpsError, OperatorVariant, ParticleKind, ParticleSet, Simulation, SolverParams,
};
use probes::{Diagnostics, Probe, ProbeTable};
use std::time::Instant;
pub use sweep::{combine_sweep, member_file_suffix, RUN_METRICS};

/// Errors of case construction and runs.
#[derive(thiserror::Error, Debug)]
pub enum CaseError {
    /// Unknown case name.
    #[error("unknown case '{0}' (expected one of: {1})")]
    UnknownCase(String, String),
    /// Invalid option.
    #[error("invalid option: {0}")]
    InvalidOption(String),
    /// The solver failed.
    #[error(transparent)]
    Solver(#[from] MpsError),
    /// A case file is invalid (file, field path, expectation).
    #[error(transparent)]
    CaseFile(#[from] casefile::CaseFileError),
    /// A snapshot or checkpoint could not be written or read.
    #[error(transparent)]
    Output(#[from] mps_core::io::IoError),
}

/// A ready-to-run scene.
pub struct Scene {
    /// Initial particles.
    pub particles: ParticleSet,
    /// Solver parameters (closure and variant are set by the runner).
    pub params: SolverParams,
    /// Moving bodies.
    pub bodies: Vec<RigidBody>,
    /// Default end time (s).
    pub end_time: Real,
}

/// One metric of a run: a row of `metrics.csv` without the run key.
#[derive(Clone, Debug, PartialEq)]
pub struct Metric {
    /// Metric name, e.g. `bed_pressure_mean_rel_error`.
    pub metric: String,
    /// Measured value.
    pub value: Real,
    /// Reference value, if any.
    pub reference: Option<Real>,
    /// Relative error `(value - reference)/reference`, if meaningful.
    pub rel_error: Option<Real>,
    /// Unit of `value` (`1` for dimensionless).
    pub unit: String,
    /// Where the reference comes from.
    pub source: String,
}

impl Metric {
    /// A metric without reference.
    pub fn plain(metric: &str, value: Real, unit: &str, source: &str) -> Self {
        Self {
            metric: metric.into(),
            value,
            reference: None,
            rel_error: None,
            unit: unit.into(),
            source: source.into(),
        }
    }
    /// A metric with a reference; the relative error is computed.
    pub fn against(metric: &str, value: Real, reference: Real, unit: &str, source: &str) -> Self {
        let rel = if reference != 0.0 {
            Some((value - reference) / reference)
        } else {
            None
        };
        Self {
            metric: metric.into(),
            value,
            reference: Some(reference),
            rel_error: rel,
            unit: unit.into(),
            source: source.into(),
        }
    }
}

/// Options of one run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RunOptions {
    /// Turbulence closure.
    pub closure: ClosureSpec,
    /// Operator variant.
    pub variant: OperatorVariant,
    /// Resolution factor: 1 = the paper's spacing, 2 = half the spacing, ...
    pub resolution: Real,
    /// End time (s); `None` = the case default.
    pub end_time: Option<Real>,
    /// Stop the run when a fluid particle leaves the domain ([`DomainExit::Stop`]) instead
    /// of the case's own rule (by default: remove and count it).
    pub strict_domain: bool,
}

impl Default for RunOptions {
    fn default() -> Self {
        Self {
            closure: ClosureSpec::None,
            variant: OperatorVariant::HigherOrder,
            resolution: 1.0,
            end_time: None,
            strict_domain: false,
        }
    }
}

/// Everything a run produced.
#[derive(Clone, Debug, Default)]
pub struct RunOutput {
    /// Probe tables.
    pub tables: Vec<ProbeTable>,
    /// Metrics (including `particles`, `steps`, `wall_time_s`).
    pub metrics: Vec<Metric>,
    /// The solver error that ended the run early, if any (tables and metrics then cover
    /// the run up to that point, and a `failed_at_s` metric is present).
    pub error: Option<String>,
    /// Where the run's time went (zero for a run read back from a cache).
    pub timings: RunTimings,
}

/// Where the wall time of a run went (s): the solver's stages ([`StageTimes`]), the probes
/// and the output (snapshots, checkpoints). Sweeps sum their members.
#[derive(Clone, Copy, Debug, Default)]
pub struct RunTimings {
    /// The solver's stages, summed over the steps.
    pub stages: StageTimes,
    /// Probe sampling (s).
    pub probes: Real,
    /// Snapshots and checkpoints (s).
    pub output: Real,
    /// Steps taken.
    pub steps: u64,
}

impl RunTimings {
    /// Adds `other`.
    pub fn accumulate(&mut self, other: &RunTimings) {
        self.stages.accumulate(&other.stages);
        self.probes += other.probes;
        self.output += other.output;
        self.steps += other.steps;
    }

    /// `stage,seconds,share,ms_per_step` rows: every solver stage in step order, then
    /// `probes`, `output` and `total`; `share` is the fraction of the total.
    pub fn csv(&self) -> String {
        let mut rows: Vec<(&str, Real)> = self.stages.stages().to_vec();
        rows.push(("probes", self.probes));
        rows.push(("output", self.output));
        let total: Real = rows.iter().map(|r| r.1).sum();
        rows.push(("total", total));
        let mut s = String::from("stage,seconds,share,ms_per_step\n");
        let per = |t: Real| 1e3 * t / (self.steps.max(1) as Real);
        for (name, t) in rows {
            let share = if total > 0.0 { t / total } else { 0.0 };
            s.push_str(&format!("{name},{t:.6},{share:.4},{:.4}\n", per(t)));
        }
        s
    }
}

/// A benchmark case of the paper.
pub trait Case: Sync {
    /// CLI name, e.g. `still-water`.
    fn id(&self) -> &'static str;
    /// Human title with the paper section.
    fn title(&self) -> &'static str;
    /// Builds the scene at resolution factor `resolution`.
    fn build(&self, resolution: Real) -> Result<Scene, CaseError>;
    /// The probes of a run.
    fn probes(&self, scene: &Scene) -> Vec<Box<dyn Probe>>;
    /// Metrics from the finished tables.
    fn metrics(
        &self,
        scene_params: &SolverParams,
        end_time: Real,
        tables: &[ProbeTable],
    ) -> Vec<Metric>;
    /// Members of a parameter sweep, each with the suffix its metric names carry (e.g.
    /// `[H/h=0.40]`). Empty (the default) for a single-run case. When non-empty,
    /// [`run_case`] runs every member instead of this case's own scene.
    fn sweep(&self) -> Vec<(String, Box<dyn Case>)> {
        Vec::new()
    }
    /// Adjusts the solver parameters after the run options (closure, operator variant) are
    /// applied, e.g. a case file's own PPE source term. No-op by default.
    fn adjust_params(&self, _params: &mut SolverParams) {}
}

/// Every case, in report order.
pub fn all_cases() -> Vec<Box<dyn Case>> {
    vec![
        Box::new(still_water::StillWater),
        Box::new(solitary_wall::SolitaryWallSweep::default()),
        Box::new(solitary_wall::SolitaryWallSweep {
            velocity: solitary::SolitaryVelocity::PaperEq30,
        }),
        Box::new(solitary_wall::SolitaryFlumeSweep::default()),
        Box::new(solitary_slope::SolitarySlopeSweep::default()),
        Box::new(landslide::Landslide::default()),
        Box::new(dam_break::DamBreak),
        Box::new(hump_rest()),
        Box::new(solitary_wall_exact()),
        Box::new(solitary_slope_exact()),
        Box::new(solitary_wall::SolitaryFlumeSweep {
            start: solitary_wall::FlumeStart::Exact,
        }),
    ]
}

/// The shipped verification case file `cases/verification/solitary-slope-exact.toml`.
pub const SOLITARY_SLOPE_EXACT_FILE: &str =
    include_str!("../cases/verification/solitary-slope-exact.toml");

/// Verification case `solitary-slope-exact` (not in the paper): the `solitary-slope` channel
/// and sweep (H = 0.2 m, h = 0.5-1.0 m, 45-degree slope) started from the exact irrotational
/// solitary wave ([`solitary_exact`]) instead of Eq. 29 with a long-wave velocity. A
/// potential-flow solver solves the same initial-value problem (`bem_slope_runup`); the
/// metrics are the case file's (`runup_max[h=...]`, m), scored against it.
pub fn solitary_slope_exact() -> casefile::CaseFile {
    casefile::shipped(
        "verification/solitary-slope-exact.toml",
        SOLITARY_SLOPE_EXACT_FILE,
    )
    .expect("the shipped verification file is valid (tested)")
}

/// The shipped verification case file `cases/verification/solitary-wall-exact.toml`.
pub const SOLITARY_WALL_EXACT_FILE: &str =
    include_str!("../cases/verification/solitary-wall-exact.toml");

/// Verification case `solitary-wall-exact` (not in the paper): the `solitary-wall` tank and
/// sweep (H/h = 0.30-0.60) started from the exact irrotational solitary wave
/// ([`solitary_exact`], Clamond & Dutykh 2013) instead of Eq. 29 with a long-wave velocity.
/// A potential-flow solver solves the same initial-value problem (`bem_wall_runup --ivp
/// exact`); the metrics are the case file's (`runup_max[H/h=...]`, m), scored against it.
pub fn solitary_wall_exact() -> casefile::CaseFile {
    casefile::shipped(
        "verification/solitary-wall-exact.toml",
        SOLITARY_WALL_EXACT_FILE,
    )
    .expect("the shipped verification file is valid (tested)")
}

/// The shipped verification case file `cases/verification/hump-rest.toml` (compiled in).
pub const HUMP_REST_FILE: &str = include_str!("../cases/verification/hump-rest.toml");

/// Verification case `hump-rest` (not in the paper): the solitary-wall tank's Eq. 29 hump
/// released from rest, H/h = 0.60-1.20, one sweep member each. Its flow is irrotational, so a
/// potential-flow solver solves the same initial-value problem (mps-validate's
/// `bem_wall_runup --ivp rest`; docs/wall-runup-potential-flow.md); the metrics are the case
/// file's (`runup_max[H/h=...]`, m), scored against that solver by the report.
pub fn hump_rest() -> casefile::CaseFile {
    casefile::shipped("verification/hump-rest.toml", HUMP_REST_FILE)
        .expect("the shipped verification file is valid (tested)")
}

/// Looks a case up by CLI name.
pub fn case_by_id(id: &str) -> Result<Box<dyn Case>, CaseError> {
    let all = all_cases();
    let names: Vec<&str> = all.iter().map(|c| c.id()).collect();
    let joined = names.join(", ");
    all.into_iter()
        .find(|c| c.id() == id)
        .ok_or_else(|| CaseError::UnknownCase(id.into(), joined))
}

/// Runs a case: builds the scene, steps to the end time landing on every probe stop time,
/// samples the probes after every step, and computes the metrics. `progress(t, t_end)` is
/// called after every step.
///
/// A sweep case ([`Case::sweep`] non-empty) runs its members one after the other. Their
/// metrics are concatenated (the members name them with their suffix already); their run-level
/// metrics get the suffix (`particles[H/h=0.40]`, ...), and the sweep adds the totals
/// `particles` (the largest member), `steps` and `wall_time_s` (sums). Probe tables are
/// renamed `<name>_<suffix with only alphanumerics and '.'>` (e.g. `runup_Hh0.40`). A failing
/// member does not stop the sweep; `error` then lists the failures. `progress` sees the
/// sweep's cumulative time.
pub fn run_case(
    case: &dyn Case,
    opts: &RunOptions,
    progress: impl FnMut(Real, Real),
) -> Result<RunOutput, CaseError> {
    run_case_with(case, opts, &RunControl::default(), progress)
}

/// [`run_case`] with snapshots, checkpoints or a restart ([`RunControl`]). Output never
/// changes the run (no step is shortened for it). A sweep writes the snapshots of member
/// `[H/h=0.40]` to `snapshot_dir/Hh0.40/`; checkpoints and restarts are for single-scene
/// cases only (a sweep is a set of short runs: rerun the member instead).
pub fn run_case_with(
    case: &dyn Case,
    opts: &RunOptions,
    control: &RunControl,
    mut progress: impl FnMut(Real, Real),
) -> Result<RunOutput, CaseError> {
    control.validate()?;
    if !(opts.resolution.is_finite() && opts.resolution > 0.0) {
        return Err(CaseError::InvalidOption(format!(
            "resolution must be > 0, got {}",
            opts.resolution
        )));
    }
    let members = case.sweep();
    if members.is_empty() {
        check_size(case, opts.resolution, control.max_particles)?;
        return run_single(case, opts, control, control.snapshot_dir.clone(), progress);
    }
    for (_, member) in &members {
        check_size(member.as_ref(), opts.resolution, control.max_particles)?;
    }
    if !control.is_plain() {
        return Err(CaseError::InvalidOption(format!(
            "checkpoints and restarts are not supported for the sweep case '{}' (its members \
             are separate runs); run without --checkpoint-every/--restart",
            case.id()
        )));
    }
    let n = members.len() as Real;
    let mut parts = Vec::with_capacity(members.len());
    for (k, (suffix, member)) in members.iter().enumerate() {
        let dir = control.snapshot_dir.join(member_file_suffix(suffix));
        let o = run_single(member.as_ref(), opts, control, dir, |t, end| {
            progress(k as Real * end + t, n * end)
        })?;
        parts.push((suffix.clone(), o));
    }
    Ok(combine_sweep(parts))
}

/// Refuses a run whose scene would exceed `max_particles`: the count at the paper
/// resolution (cheap to build) times the resolution factor squared (2-D). A case that cannot
/// build at the paper resolution is left to report its own error.
fn check_size(case: &dyn Case, resolution: Real, max_particles: usize) -> Result<(), CaseError> {
    if resolution <= 1.0 {
        return Ok(());
    }
    let Ok(base) = case.build(1.0) else {
        return Ok(());
    };
    let estimate = base.particles.len() as Real * resolution * resolution;
    if estimate > max_particles as Real {
        return Err(CaseError::InvalidOption(format!(
            "resolution {resolution} would build about {estimate:.3e} particles for '{}', more \
             than the limit of {max_particles} (about 2.5 KB of memory each); lower the \
             resolution or raise the limit (--max-particles)",
            case.id()
        )));
    }
    Ok(())
}

/// How close (s) the clock must come to a stop time (an output time or the end) for the run
/// to count as there: the last step of a run is capped at the end, so a run of end time
/// `end` takes steps while `t < end - STOP_TOL`.
pub const STOP_TOL: Real = 1e-12;

/// The metrics of the fluid particles removed for leaving the domain
/// ([`mps_core::domain`]): `escaped_particles` (count) and `escaped_fluid_fraction` (share of
/// the initial fluid particles, i.e. of the fluid mass) always, `first_escape_time_s` when
/// any was removed.
fn escape_metrics(sim: &Simulation, n_fluid: usize) -> Vec<Metric> {
    let removed = sim.escapes.count();
    let src = "run: fluid particles removed for leaving the domain";
    let mut m = vec![
        Metric::plain("escaped_particles", removed as Real, "1", src),
        Metric::plain(
            "escaped_fluid_fraction",
            removed as Real / n_fluid.max(1) as Real,
            "1",
            src,
        ),
    ];
    if let Some(t) = sim.escapes.first_time() {
        m.push(Metric::plain("first_escape_time_s", t, "s", src));
    }
    m
}

/// The solver parameters of a run, in order: the operator variant's, the closure, the
/// case's own adjustments ([`Case::adjust_params`]), the shifting coefficient, given at
/// resolution 1, scaled to the run's resolution ([`ShiftingSpec::at_resolution`]), then
/// [`RunOptions::strict_domain`]. Every
/// path that runs a case (the harness, the report's run ids) goes through here.
///
/// [`ShiftingSpec::at_resolution`]: mps_core::shifting::ShiftingSpec::at_resolution
pub fn configure_params(case: &dyn Case, params: &mut SolverParams, opts: &RunOptions) {
    opts.variant.apply(params);
    params.closure = opts.closure;
    case.adjust_params(params);
    params.shifting = params.shifting.at_resolution(opts.resolution);
    if opts.strict_domain {
        params.domain_exit = DomainExit::Stop;
    }
}

/// The readable run description stored in checkpoints and checked on restart (the solver
/// parameters themselves are checked through their fingerprint).
pub fn run_key(case: &dyn Case, opts: &RunOptions) -> String {
    format!(
        "{} closure={} variant={} resolution={}",
        case.id(),
        opts.closure.slug(),
        opts.variant.slug(),
        opts.resolution
    )
}

/// [`run_case_with`] for one scene, snapshots in `snapshot_dir`.
fn run_single(
    case: &dyn Case,
    opts: &RunOptions,
    control: &RunControl,
    snapshot_dir: std::path::PathBuf,
    mut progress: impl FnMut(Real, Real),
) -> Result<RunOutput, CaseError> {
    let mut scene = case.build(opts.resolution)?;
    // The exact count, before the solver allocates its ~2.5 KB per particle (`check_size`
    // only estimates, and only above the paper resolution).
    if scene.particles.len() > control.max_particles {
        return Err(CaseError::InvalidOption(format!(
            "'{}' at resolution {} builds {} particles, more than the limit of {} (about 2.5 KB \
             of memory each); lower the resolution or raise the limit (--max-particles)",
            case.id(),
            opts.resolution,
            scene.particles.len(),
            control.max_particles
        )));
    }
    configure_params(case, &mut scene.params, opts);
    let end = opts.end_time.unwrap_or(scene.end_time);
    if !(end.is_finite() && end > STOP_TOL) {
        return Err(CaseError::InvalidOption(format!(
            "end time: expected more than {STOP_TOL:e} s (a run must take a step), got {end} s"
        )));
    }
    let mut probes = case.probes(&scene);
    probes.push(Box::new(Diagnostics::default()));
    let mut stops: Vec<Real> = probes
        .iter()
        .flat_map(|p| p.stop_times())
        .filter(|&t| t < end)
        .collect();
    stops.push(end);
    stops.sort_by(|a, b| a.total_cmp(b));
    let params = scene.params.clone();
    let n_particles = scene.particles.len();
    let n_fluid = scene.particles.count(ParticleKind::Fluid);
    let bodies = std::mem::take(&mut scene.bodies);
    let mut sim = Simulation::new(scene.particles, scene.params)?;
    for b in bodies {
        sim.add_body(b);
    }
    let key = run_key(case, opts);
    let mut snapshots = control::SnapshotWriter::new(control, snapshot_dir);
    let mut checkpoints = control::CheckpointWriter::new(control, key.clone());
    let wall_before = match &control.restart {
        Some(path) => control::restore(
            path,
            &key,
            &mut sim,
            &mut probes,
            &mut snapshots,
            &mut checkpoints,
        )?,
        None => {
            snapshots.after_step(&sim)?;
            0.0
        }
    };
    if let Some(path) = &control.restart {
        // A checkpoint at or past the end would be written out as a shorter run.
        if sim.t >= end - STOP_TOL {
            return Err(CaseError::InvalidOption(format!(
                "--restart: the checkpoint {} is at t = {} s, not before the end time {end} s \
                 (nothing left to run; give a later end time)",
                path.display(),
                sim.t
            )));
        }
    }
    let clock = Instant::now();
    let mut timings = RunTimings::default();
    let mut error = None;
    // The loop of `Simulation::run_until`, with output between steps.
    'run: for &stop in &stops {
        while sim.t < stop - STOP_TOL {
            if let Err(e) = sim.step_capped(stop - sim.t) {
                error = Some(e.to_string());
                break 'run;
            }
            let t0 = Instant::now();
            for p in probes.iter_mut() {
                p.sample(&sim);
            }
            let t1 = Instant::now();
            progress(sim.t, end);
            snapshots.after_step(&sim)?;
            let wall = wall_before + clock.elapsed().as_secs_f64();
            checkpoints.after_step(&sim, &probes, &snapshots, wall)?;
            timings.probes += (t1 - t0).as_secs_f64();
            timings.output += t1.elapsed().as_secs_f64();
        }
    }
    timings.stages = sim.times;
    timings.steps = sim.steps;
    let wall = wall_before + clock.elapsed().as_secs_f64();
    let tables: Vec<ProbeTable> = probes.into_iter().flat_map(|p| p.finish()).collect();
    let mut metrics = case.metrics(&params, end, &tables);
    metrics.push(Metric::plain("particles", n_particles as Real, "1", "run"));
    metrics.push(Metric::plain("steps", sim.steps as Real, "1", "run"));
    metrics.push(Metric::plain("wall_time_s", wall, "s", "run"));
    metrics.extend(escape_metrics(&sim, n_fluid));
    if error.is_none() {
        // A metric is never written as NaN by a run that reports success.
        if let Some(m) = metrics.iter().find(|m| !m.value.is_finite()) {
            error = Some(format!(
                "metric {} is {} after {} steps (not a finite value)",
                m.metric, m.value, sim.steps
            ));
        }
    }
    if let Some(e) = &error {
        metrics.push(Metric::plain("failed_at_s", sim.t, "s", e));
    }
    Ok(RunOutput {
        tables,
        metrics,
        error,
        timings,
    })
}
