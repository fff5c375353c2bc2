//! The wall run-up of the committed report against the laboratory points of Chan & Street
//! (1970) Fig. 11: every solitary-wall sweep of `reports/metrics.csv` is scored on the 14
//! points of its range, and where the report already holds `R_over_h_lab_*` rows they are
//! the scoring of its own `R_over_h[H/h=..]` rows (`mps_validate::labdata`).

use mps_validate::labdata::lab_error_metrics;
use mps_validate::output::{read_metrics_csv, MetricRow};
use std::collections::BTreeMap;
use std::path::Path;

type Key = (String, String, String, String);

fn committed_runs() -> BTreeMap<Key, Vec<MetricRow>> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../reports/metrics.csv");
    let mut runs: BTreeMap<Key, Vec<MetricRow>> = BTreeMap::new();
    for r in read_metrics_csv(&path).expect("committed reports/metrics.csv") {
        let k = (
            r.case.clone(),
            r.closure.clone(),
            r.variant.clone(),
            r.resolution.clone(),
        );
        runs.entry(k).or_default().push(r);
    }
    runs
}

#[test]
fn committed_wall_sweeps_are_scored_on_the_fourteen_points() {
    let mut scored = 0;
    for ((case, closure, variant, res), rows) in committed_runs() {
        let metrics: Vec<_> = rows.iter().map(|r| r.metric.clone()).collect();
        let lab = lab_error_metrics(&metrics).expect("compiled-in data");
        if !case.starts_with("solitary-wall") || lab.is_empty() {
            continue;
        }
        let get = |n: &str| lab.iter().find(|m| m.metric == n).expect(n).value;
        // The full 0.30..0.60 sweep: the range rule keeps 14 points.
        assert_eq!(get("R_over_h_lab_n"), 14.0, "{case} {closure} {res}");
        eprintln!(
            "{case} {closure} {variant} {res}: mean {:+.4} abs mean {:.4} max {:.4}",
            get("R_over_h_lab_rel_error_mean"),
            get("R_over_h_lab_rel_error_abs_mean"),
            get("R_over_h_lab_rel_error_max")
        );
        // Rows already in the report are the scoring of that run's own R/h rows (the CSV
        // round trip of an f64 is exact; 1e-12 leaves room for nothing else).
        for m in &lab {
            if let Some(r) = rows.iter().find(|r| r.metric.metric == m.metric) {
                assert!(
                    (r.metric.value - m.value).abs() <= 1e-12 * m.value.abs().max(1.0),
                    "{case} {closure} {res} {}: {} vs {}",
                    m.metric,
                    r.metric.value,
                    m.value
                );
            }
        }
        scored += 1;
    }
    // Four closures at paper resolution and the Eq. 30 twin (the x2 sweep is nightly).
    assert!(scored >= 5, "scored {scored} sweeps");
}
