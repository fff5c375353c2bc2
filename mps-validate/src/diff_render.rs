//! Markdown and CSV of a [`crate::diff::Diff`].
//!
//! The Markdown opens with the counts and every gate and target whose state changed, then the
//! physics rows beyond their noise floor (largest change against the floor first), the
//! performance rows, the rows only in one side, and every common row grouped by case. The
//! CSV holds one line per row (`section` = `physics`, `performance`, `only_old`, `only_new`)
//! and the gates and targets scored on both sides go to a second CSV.

use crate::diff::{Changed, Diff, Scored};
use crate::output::MetricRow;
use std::fmt::Write as _;

/// Rows of the "closest to their floor" table of the summary.
const LARGEST: usize = 10;

fn num(v: f64) -> String {
    if v.is_nan() {
        "NaN".into()
    } else if v == 0.0 || (v.abs() >= 1e-3 && v.abs() < 1e5) {
        format!("{}", (v * 1e6).round() / 1e6)
    } else {
        format!("{v:.6e}")
    }
}

fn rel(v: f64) -> String {
    if v == 0.0 {
        "0".into()
    } else if v.is_infinite() {
        if v > 0.0 { "+inf" } else { "-inf" }.into()
    } else {
        format!("{v:+.2e}")
    }
}

fn over(c: &Changed) -> String {
    if !c.changed() {
        String::new()
    } else if c.floor.is_none() {
        "no floor".into()
    } else if c.over_floor.is_infinite() {
        "bit-exact metric changed".into()
    } else if c.over_floor >= 1e4 {
        format!("{:.2e}", c.over_floor)
    } else {
        format!("{:.2}", c.over_floor)
    }
}

fn floor_cell(c: &Changed) -> String {
    match &c.floor {
        Some(f) => format!("{} {}", f.kind.name(), f.floor),
        None => "-".into(),
    }
}

fn where_(t: &crate::check::Tolerance) -> String {
    format!("{} {} {}", t.closure, t.variant, t.resolution)
}

/// The opening of the Markdown: counts, state changes, rows beyond the floor and a one-line
/// performance summary (what `diff` prints).
pub fn summary_markdown(d: &Diff) -> String {
    let mut s = String::new();
    let phys: Vec<&Changed> = d.physics().collect();
    let changed = phys.iter().filter(|c| c.changed()).count();
    let beyond: Vec<&Changed> = {
        let mut v: Vec<&Changed> = phys.iter().copied().filter(|c| c.beyond_floor()).collect();
        v.sort_by(|a, b| b.over_floor.total_cmp(&a.over_floor));
        v
    };
    let _ = writeln!(s, "# Metrics diff\n");
    let _ = writeln!(
        s,
        "OLD `{}`, NEW `{}`.\n",
        d.old_path.display(),
        d.new_path.display()
    );
    let _ = writeln!(
        s,
        "{} physics rows in both: {} identical, {} changed within their noise floor, **{} beyond it**; {} performance rows; {} rows only in OLD, {} only in NEW.\n",
        phys.len(),
        phys.len() - changed,
        changed - beyond.len(),
        beyond.len(),
        d.performance().count(),
        d.only_old.len(),
        d.only_new.len()
    );
    let _ = writeln!(s, "## Gates and targets that changed state\n");
    let changes: Vec<&Scored> = d.state_changes().collect();
    if changes.is_empty() {
        let failing = d
            .scored
            .iter()
            .filter(|x| x.tolerance.gate && x.new.fails())
            .count();
        let _ = writeln!(
            s,
            "None ({} entries scored; {} gate(s) fail on both sides).\n",
            d.scored.len(),
            failing
        );
    } else {
        let _ = writeln!(
            s,
            "| entry | case | metric | closure variant resolution | bound | OLD | NEW | worst OLD | worst NEW |\n|---|---|---|---|---|---|---|---:|---:|"
        );
        for x in changes {
            let t = &x.tolerance;
            let _ = writeln!(
                s,
                "| {}{} | {} | `{}` | {} | {} {} | {} | {} | {} | {} |",
                if t.gate { "gate" } else { "target" },
                if x.newly_failing_gate() {
                    " **newly failing**"
                } else {
                    ""
                },
                t.case,
                t.metric,
                where_(t),
                t.kind,
                t.bound,
                x.old.label(t.gate),
                x.new.label(t.gate),
                x.old_worst.map(num).unwrap_or_default(),
                x.new_worst.map(num).unwrap_or_default()
            );
        }
        s.push('\n');
    }
    let _ = writeln!(s, "## Physics rows beyond their noise floor\n");
    if beyond.is_empty() {
        let _ = writeln!(s, "None.\n");
    } else {
        table_head(&mut s, true);
        for c in &beyond {
            table_row(&mut s, c, true);
        }
        s.push('\n');
    }
    let mut within: Vec<&Changed> = phys
        .iter()
        .copied()
        .filter(|c| c.changed() && !c.beyond_floor())
        .collect();
    within.sort_by(|a, b| b.over_floor.total_cmp(&a.over_floor));
    if !within.is_empty() {
        let _ = writeln!(s, "Closest to their floor among the rest:\n");
        table_head(&mut s, true);
        for c in within.iter().take(LARGEST) {
            table_row(&mut s, c, true);
        }
        s.push('\n');
    }
    let perf: Vec<&Changed> = d.performance().collect();
    let total = |f: fn(&Changed) -> f64| {
        perf.iter()
            .filter(|c| c.row.metric.metric == "wall_time_s")
            .map(|c| f(c))
            .filter(|v| v.is_finite())
            .sum::<f64>()
    };
    let (t_old, t_new) = (total(|c| c.old), total(|c| c.new));
    let _ = writeln!(
        s,
        "Performance: summed `wall_time_s` of the runs {} s -> {} s ({}); {} of {} performance rows beyond their floor.\n",
        num(t_old),
        num(t_new),
        if t_old > 0.0 {
            format!("NEW/OLD = {:.3}", t_new / t_old)
        } else {
            "no OLD time".into()
        },
        perf.iter().filter(|c| c.beyond_floor()).count(),
        perf.len()
    );
    s
}

fn table_head(s: &mut String, with_case: bool) {
    let _ = writeln!(
        s,
        "| {}closure | variant | res | metric | OLD | NEW | unit | rel change | floor | change / floor |\n|{}---|---|---|---|---:|---:|---|---:|---|---:|",
        if with_case { "case | " } else { "" },
        if with_case { "---|" } else { "" }
    );
}

fn table_row(s: &mut String, c: &Changed, with_case: bool) {
    let r = &c.row;
    let _ = writeln!(
        s,
        "| {}{} | {} | {} | `{}` | {} | {} | {} | {} | {} | {}{} |",
        if with_case {
            format!("{} | ", r.case)
        } else {
            String::new()
        },
        r.closure,
        r.variant,
        r.resolution,
        r.metric.metric,
        num(c.old),
        num(c.new),
        r.metric.unit,
        rel(c.rel_change),
        floor_cell(c),
        if c.beyond_floor() { "**" } else { "" },
        over(c) + if c.beyond_floor() { "**" } else { "" }
    );
}

fn only_list(s: &mut String, rows: &[MetricRow]) {
    if rows.is_empty() {
        let _ = writeln!(s, "None.\n");
        return;
    }
    // (case, closure, variant, resolution) and the metric names of that run.
    type Group<'a> = ((String, String, String, String), Vec<&'a str>);
    let mut groups: Vec<Group> = Vec::new();
    for r in rows {
        let g = (
            r.case.clone(),
            r.closure.clone(),
            r.variant.clone(),
            r.resolution.clone(),
        );
        match groups.iter_mut().find(|x| x.0 == g) {
            Some(x) => x.1.push(&r.metric.metric),
            None => groups.push((g, vec![&r.metric.metric])),
        }
    }
    for ((case, closure, variant, res), names) in groups {
        let _ = writeln!(
            s,
            "- {case} {closure} {variant} {res} ({} rows): {}",
            names.len(),
            names
                .iter()
                .map(|n| format!("`{n}`"))
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    s.push('\n');
}

/// The whole Markdown: [`summary_markdown`], then the performance table, the rows only in
/// one side and every common physics row by case.
pub fn markdown(d: &Diff) -> String {
    let mut s = summary_markdown(d);
    let _ = writeln!(s, "## Performance (`wall_time_s`, `steps`)\n");
    let perf: Vec<&Changed> = d.performance().collect();
    if perf.is_empty() {
        let _ = writeln!(s, "No performance rows in both.\n");
    } else {
        table_head(&mut s, true);
        for c in perf {
            table_row(&mut s, c, true);
        }
        s.push('\n');
    }
    let _ = writeln!(s, "## Rows only in OLD\n");
    only_list(&mut s, &d.only_old);
    let _ = writeln!(s, "## Rows only in NEW\n");
    only_list(&mut s, &d.only_new);
    let _ = writeln!(s, "## Every physics row in both, by case\n");
    let mut cases: Vec<&str> = Vec::new();
    for c in d.physics() {
        if !cases.contains(&c.row.case.as_str()) {
            cases.push(&c.row.case);
        }
    }
    for case in cases {
        let rows: Vec<&Changed> = d.physics().filter(|c| c.row.case == case).collect();
        let n_beyond = rows.iter().filter(|c| c.beyond_floor()).count();
        let _ = writeln!(
            s,
            "### {case}\n\n{} rows, {} changed, {} beyond the floor.\n",
            rows.len(),
            rows.iter().filter(|c| c.changed()).count(),
            n_beyond
        );
        table_head(&mut s, false);
        for c in rows {
            table_row(&mut s, c, false);
        }
        s.push('\n');
    }
    s
}

fn csv_err(e: impl std::fmt::Display) -> std::io::Error {
    std::io::Error::other(e.to_string())
}

fn opt(v: Option<f64>) -> String {
    v.map(|x| format!("{x}")).unwrap_or_default()
}

/// The rows as CSV: `section,case,closure,variant,resolution,metric,old,new,unit,rel_change,
/// floor_kind,floor,over_floor,beyond_floor`.
pub fn rows_csv(d: &Diff) -> std::io::Result<Vec<u8>> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record([
        "section",
        "case",
        "closure",
        "variant",
        "resolution",
        "metric",
        "old",
        "new",
        "unit",
        "rel_change",
        "floor_kind",
        "floor",
        "over_floor",
        "beyond_floor",
    ])
    .map_err(csv_err)?;
    for c in &d.both {
        let r = &c.row;
        w.write_record([
            if c.performance {
                "performance"
            } else {
                "physics"
            },
            &r.case,
            &r.closure,
            &r.variant,
            &r.resolution,
            &r.metric.metric,
            &format!("{}", c.old),
            &format!("{}", c.new),
            &r.metric.unit,
            &format!("{}", c.rel_change),
            c.floor.as_ref().map_or("", |f| f.kind.name()),
            &opt(c.floor.as_ref().map(|f| f.floor)),
            &format!("{}", c.over_floor),
            if c.beyond_floor() { "1" } else { "0" },
        ])
        .map_err(csv_err)?;
    }
    for (section, rows, old_side) in [
        ("only_old", &d.only_old, true),
        ("only_new", &d.only_new, false),
    ] {
        for r in rows {
            let v = format!("{}", r.metric.value);
            let (o, n) = if old_side {
                (v, String::new())
            } else {
                (String::new(), v)
            };
            w.write_record([
                section,
                &r.case,
                &r.closure,
                &r.variant,
                &r.resolution,
                &r.metric.metric,
                &o,
                &n,
                &r.metric.unit,
                "",
                "",
                "",
                "",
                "",
            ])
            .map_err(csv_err)?;
        }
    }
    w.into_inner().map_err(csv_err)
}

/// The tolerance entries scored on both sides as CSV: `entry,case,metric,closure,variant,
/// resolution,kind,bound,old_state,new_state,old_worst,new_worst,changed,newly_failing`.
pub fn gates_csv(d: &Diff) -> std::io::Result<Vec<u8>> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record([
        "entry",
        "case",
        "metric",
        "closure",
        "variant",
        "resolution",
        "kind",
        "bound",
        "old_state",
        "new_state",
        "old_worst",
        "new_worst",
        "changed",
        "newly_failing",
    ])
    .map_err(csv_err)?;
    for x in &d.scored {
        let t = &x.tolerance;
        w.write_record([
            if t.gate { "gate" } else { "target" },
            &t.case,
            &t.metric,
            &t.closure,
            &t.variant,
            &t.resolution,
            &t.kind,
            &format!("{}", t.bound),
            &x.old.label(t.gate),
            &x.new.label(t.gate),
            &opt(x.old_worst),
            &opt(x.new_worst),
            if x.changed() { "1" } else { "0" },
            if x.newly_failing_gate() { "1" } else { "0" },
        ])
        .map_err(csv_err)?;
    }
    w.into_inner().map_err(csv_err)
}
