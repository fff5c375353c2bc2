//! Insta snapshot of the rounded metrics of a reduced matrix (still water at half the paper
//! resolution, 0.1 s, every closure, both variants). A physics change shows up as a snapshot
//! diff to review (`cargo insta review`), not as a silent number change. Values are rounded
//! to 4 significant digits; run-time rows (`wall_time_s`) are left out.
//!
//! The default tier snapshots the first member of every sweep (10 scenes x 5 runs, about
//! 15 s of CPU); the whole matrix with every sweep member (~225 runs, about 75 s) is the
//! verification tier (`-- --ignored`).

use mps_cases::{all_cases, run_case, Case, RunOptions};
use mps_core::{ClosureSpec, OperatorVariant};
use std::fmt::Write as _;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

fn sig4(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    format!("{v:.3e}")
}

/// Closure none with the standard variant, then every closure with the higher-order one.
fn runs() -> Vec<(ClosureSpec, OperatorVariant)> {
    let mut runs = vec![(ClosureSpec::None, OperatorVariant::Standard)];
    runs.extend(
        ClosureSpec::all()
            .into_iter()
            .map(|c| (c, OperatorVariant::HigherOrder)),
    );
    runs
}

/// The snapshot lines of `case` (labelled `id`) under every run of [`runs`].
fn lines(id: &str, case: &dyn Case) -> String {
    let mut s = String::new();
    for (closure, variant) in runs() {
        let opts = RunOptions {
            closure,
            variant,
            resolution: 0.5,
            end_time: Some(0.1),
            ..Default::default()
        };
        let out = run_case(case, &opts, |_, _| {}).expect("run");
        for m in out
            .metrics
            .iter()
            .filter(|m| !m.metric.starts_with("wall_time_s"))
        {
            let _ = writeln!(
                s,
                "{} {} {} {} = {}",
                id,
                closure.slug(),
                variant.slug(),
                m.metric,
                sig4(m.value)
            );
        }
    }
    s
}

/// Every case, or the first member of every sweep, on two threads (each run is independent
/// and its bits do not depend on the thread, `determinism.rs`); the lines in case order.
fn snapshot_text(first_member_only: bool) -> String {
    let cases = all_cases();
    let next = AtomicUsize::new(0);
    let parts: Vec<Mutex<String>> = cases.iter().map(|_| Mutex::new(String::new())).collect();
    std::thread::scope(|sc| {
        for _ in 0..2 {
            sc.spawn(|| loop {
                let i = next.fetch_add(1, Ordering::Relaxed);
                let Some(case) = cases.get(i) else { break };
                let text = if first_member_only {
                    match case.sweep().into_iter().next() {
                        Some((label, m)) => lines(&format!("{}{label}", case.id()), m.as_ref()),
                        None => lines(case.id(), case.as_ref()),
                    }
                } else {
                    lines(case.id(), case.as_ref())
                };
                *parts[i].lock().unwrap() = text;
            });
        }
    });
    parts.into_iter().map(|p| p.into_inner().unwrap()).collect()
}

#[test]
fn reduced_matrix_first_members_metrics() {
    insta::assert_snapshot!(snapshot_text(true));
}

#[test]
#[ignore = "verification"]
fn reduced_matrix_metrics() {
    insta::assert_snapshot!(snapshot_text(false));
}
