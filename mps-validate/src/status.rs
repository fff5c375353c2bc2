//! What the CLI tells its user beyond the results: the exit status of an error (2 for bad
//! input, 1 for a failed run; [`is_input_error`]) and the one warning of a run that removed
//! fluid particles for leaving the domain ([`escape_warning`]).

use mps_cases::casefile::CaseFileError;
use mps_cases::{CaseError, Metric};
use mps_core::io::IoError;

/// A wrong use of the command line (an option value out of range, a name that does not
/// exist, an output directory that cannot be used): the CLI exits with status 2 for it, as
/// for a bad case file, and with status 1 for a run that fails.
#[derive(thiserror::Error, Debug)]
#[error("{0}")]
pub struct UsageError(pub String);

/// An error, with its context chain, recast as a [`UsageError`].
pub fn usage(e: impl Into<anyhow::Error>) -> anyhow::Error {
    UsageError(format!("{:#}", e.into())).into()
}

/// Whether an error is bad input (exit status 2) rather than a failed run (status 1): a
/// wrong option value, case name or output directory ([`UsageError`]), a bad case file, an
/// option the case refuses (end time, size limit), or a `--restart` file that is not a
/// checkpoint of this run.
pub fn is_input_error(e: &anyhow::Error) -> bool {
    e.chain().any(|c| {
        c.is::<UsageError>()
            || c.is::<CaseFileError>()
            || matches!(
                c.downcast_ref::<CaseError>(),
                Some(
                    CaseError::CaseFile(_)
                        | CaseError::UnknownCase(..)
                        | CaseError::InvalidOption(_)
                        | CaseError::Output(
                            IoError::NotACheckpoint { .. }
                                | IoError::UnsupportedVersion { .. }
                                | IoError::Truncated { .. }
                                | IoError::ChecksumMismatch { .. }
                                | IoError::Corrupt { .. }
                                | IoError::WrongRun { .. }
                        )
                )
            )
    })
}

/// The one warning of a run that removed fluid particles for leaving the domain, from its
/// metrics (`escaped_particles`, and `escaped_fluid_fraction` and `first_escape_time_s`, which
/// a sweep's members carry with a suffix); `None` when none was removed.
pub fn escape_warning(metrics: &[Metric]) -> Option<String> {
    // A single run's count, or a sweep's total over its members.
    let total = metrics
        .iter()
        .find(|m| m.metric == "escaped_particles")?
        .value;
    if total == 0.0 {
        return None;
    }
    let first = metrics
        .iter()
        .filter(|m| m.metric.starts_with("first_escape_time_s"))
        .map(|m| m.value)
        .fold(f64::INFINITY, f64::min);
    let share = metrics
        .iter()
        .filter(|m| m.metric.starts_with("escaped_fluid_fraction"))
        .map(|m| m.value)
        .fold(0.0, f64::max);
    Some(format!(
        "{total} fluid particle(s) left the domain and were removed (first at t = {first:.4} s; \
         up to {:.3}% of the fluid mass): metrics escaped_particles, escaped_fluid_fraction, \
         first_escape_time_s; --strict-domain stops the run instead",
        100.0 * share
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use anyhow::Context;

    #[test]
    fn input_errors_and_failed_runs_are_told_apart() {
        let wrapped = Err::<(), _>(UsageError("--jobs: expected at least 1".into()))
            .context("report")
            .unwrap_err();
        assert!(is_input_error(&wrapped));
        let unknown = anyhow::Error::new(CaseError::UnknownCase("x".into(), "a, b".into()))
            .context("running x");
        assert!(is_input_error(&unknown));
        let refused = anyhow::Error::new(CaseError::InvalidOption("end time".into()));
        assert!(is_input_error(&refused));
        let failed = anyhow::anyhow!("run failed: pressure Poisson equation not converged");
        assert!(!is_input_error(&failed));
        let solver = anyhow::Error::new(CaseError::Solver(mps_core::MpsError::NoFluidLeft {
            step: 3,
            removed: 10,
        }));
        assert!(!is_input_error(&solver));
    }

    #[test]
    fn the_escape_warning_names_the_count_the_time_and_the_mass_share() {
        let m = |name: &str, v: f64| Metric::plain(name, v, "1", "run");
        assert_eq!(escape_warning(&[m("escaped_particles", 0.0)]), None);
        // A sweep: two members, the total last; the earliest time and the largest share.
        let sweep = [
            m("escaped_particles[a]", 1.0),
            m("escaped_fluid_fraction[a]", 0.0005),
            m("first_escape_time_s[a]", 0.75),
            m("escaped_particles[b]", 2.0),
            m("escaped_fluid_fraction[b]", 0.002),
            m("first_escape_time_s[b]", 0.5),
            m("escaped_particles", 3.0),
        ];
        let w = escape_warning(&sweep).expect("a warning");
        assert!(w.starts_with("3 fluid particle(s)"), "{w}");
        assert!(w.contains("t = 0.5000 s") && w.contains("0.200%"), "{w}");
    }
}
