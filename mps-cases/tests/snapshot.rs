//! Insta snapshot of the rounded metrics of a reduced matrix (still water at half the paper
//! resolution, 0.1 s, every closure, both variants). A physics change shows up as a snapshot
//! diff to review (`cargo insta review`), not as a silent number change. Values are rounded
//! to 4 significant digits; run-time rows (`wall_time_s`) are left out.

use mps_cases::{all_cases, run_case, RunOptions};
use mps_core::{ClosureSpec, OperatorVariant};
use std::fmt::Write as _;

fn sig4(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    format!("{v:.3e}")
}

#[test]
fn reduced_matrix_metrics() {
    let mut s = String::new();
    for case in all_cases() {
        let mut runs = vec![(ClosureSpec::None, OperatorVariant::Standard)];
        runs.extend(
            ClosureSpec::all()
                .into_iter()
                .map(|c| (c, OperatorVariant::HigherOrder)),
        );
        for (closure, variant) in runs {
            let opts = RunOptions {
                closure,
                variant,
                resolution: 0.5,
                end_time: Some(0.1),
            };
            let out = run_case(case.as_ref(), &opts, |_, _| {}).expect("run");
            for m in out
                .metrics
                .iter()
                .filter(|m| !m.metric.starts_with("wall_time_s"))
            {
                let _ = writeln!(
                    s,
                    "{} {} {} {} = {}",
                    case.id(),
                    closure.slug(),
                    variant.slug(),
                    m.metric,
                    sig4(m.value)
                );
            }
        }
    }
    insta::assert_snapshot!(s);
}
