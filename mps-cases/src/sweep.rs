//! Sweeps: the file-name form of a member's suffix, the run-level metrics a sweep suffixes
//! per member, and the combination of the members' outputs into one [`RunOutput`].

use crate::{Metric, RunOutput};
use mps_core::math::Real;

/// The file-name form of a sweep suffix: only alphanumerics and '.' (`[H/h=0.40]` ->
/// `Hh0.40`).
pub fn member_file_suffix(suffix: &str) -> String {
    suffix
        .chars()
        .filter(|c| c.is_ascii_alphanumeric() || *c == '.')
        .collect()
}

/// The run-level metrics of a single run (a sweep suffixes them per member).
pub const RUN_METRICS: [&str; 7] = [
    "particles",
    "steps",
    "wall_time_s",
    "escaped_particles",
    "escaped_fluid_fraction",
    "first_escape_time_s",
    "failed_at_s",
];

/// Combines the outputs of a sweep's members (in sweep order, with their suffixes) as
/// [`crate::run_case`] reports a sweep: probe tables renamed `<name>_<file suffix>`, run-level
/// metrics suffixed, and the sweep's `particles` (largest), `steps` and `wall_time_s` (sums)
/// appended, and `escaped_particles` (sum); failures listed in `error`.
pub fn combine_sweep(parts: Vec<(String, RunOutput)>) -> RunOutput {
    let mut out = RunOutput::default();
    let (mut particles, mut steps, mut wall, mut escaped) = (0.0 as Real, 0.0, 0.0, 0.0);
    let mut errors = Vec::new();
    for (suffix, o) in parts {
        let file_suffix = member_file_suffix(&suffix);
        for mut t in o.tables {
            t.name = format!("{}_{file_suffix}", t.name);
            out.tables.push(t);
        }
        for mut m in o.metrics {
            match m.metric.as_str() {
                "particles" => particles = particles.max(m.value),
                "steps" => steps += m.value,
                "wall_time_s" => wall += m.value,
                "escaped_particles" => escaped += m.value,
                _ => {}
            }
            if RUN_METRICS.contains(&m.metric.as_str()) {
                m.metric = format!("{}{suffix}", m.metric);
            }
            out.metrics.push(m);
        }
        if let Some(e) = o.error {
            errors.push(format!("{suffix}: {e}"));
        }
        out.timings.accumulate(&o.timings);
    }
    out.metrics.push(Metric::plain(
        "particles",
        particles,
        "1",
        "run (largest sweep member)",
    ));
    out.metrics.push(Metric::plain(
        "steps",
        steps,
        "1",
        "run (sum over the sweep)",
    ));
    out.metrics.push(Metric::plain(
        "wall_time_s",
        wall,
        "s",
        "run (sum over the sweep)",
    ));
    out.metrics.push(Metric::plain(
        "escaped_particles",
        escaped,
        "1",
        "run (sum over the sweep)",
    ));
    if !errors.is_empty() {
        out.error = Some(errors.join("; "));
    }
    out
}
