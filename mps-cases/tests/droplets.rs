//! Fluid leaving the domain in a case run: a column of water on a bed that ends just past
//! it, under a domain that ends 2 spacings past the last fluid column, spills over the
//! edge. By default the run goes on and reports the removed particles (`escaped_particles`,
//! `escaped_fluid_fraction`, `first_escape_time_s`); `domain.strict = true` or
//! `RunOptions::strict_domain` stops it with "left the domain".

use mps_cases::casefile;
use mps_cases::{run_case, Metric, RunOptions, RunOutput};
use std::path::Path;

/// 10 x 10 fluid particles (spacing 0.005 m, centres up to x = 0.0475 m) on a bed from
/// x = 0 to 0.055 m, a left wall, nothing on the right; the domain ends at x = 0.0575 m.
/// `strict` is an extra `[domain]` line.
fn spill(strict: &str) -> String {
    format!(
        r#"
[domain]
min = [-0.05, -0.05]
max = [0.0575, 0.1]
{strict}
[particles]
spacing = 0.005
[solver]
end_time = 0.1
[[wall]]
points = [[0.0, 0.08], [0.0, 0.0], [0.055, 0.0]]
[[fluid]]
kind = "rectangle"
min = [0.0, 0.0]
max = [0.05, 0.05]
[initial]
kind = "still-water"
level = 0.05
"#
    )
}

fn run(text: &str, strict_option: bool) -> RunOutput {
    let cf = casefile::from_str(text, "spill.toml", Path::new(".")).expect("loads");
    let opts = RunOptions {
        closure: cf.closure,
        variant: cf.variant,
        strict_domain: strict_option,
        ..RunOptions::default()
    };
    run_case(&cf, &opts, |_, _| {}).expect("runs")
}

fn metric<'a>(o: &'a RunOutput, name: &str) -> Option<&'a Metric> {
    o.metrics.iter().find(|m| m.metric == name)
}

#[test]
fn spilled_particles_are_removed_counted_and_the_run_reaches_its_end() {
    let o = run(&spill(""), false);
    assert_eq!(o.error, None, "the run stopped");
    let removed = metric(&o, "escaped_particles").expect("row").value;
    // A third of the column has run off the bed by 0.1 s (31 particles in this build); at
    // least ten and not all of it leaves a wide margin.
    assert!((10.0..100.0).contains(&removed), "{removed} removed");
    let fraction = metric(&o, "escaped_fluid_fraction").expect("row").value;
    // 100 fluid particles: the share is the count over 100, exactly.
    assert_eq!(fraction, removed / 100.0);
    // The front must run 2 spacings (0.01 m = 0.2 h). Early dam-break fronts move as
    // x - x0 ~ h T^2 with T = t sqrt(g/h) (Martin & Moyce 1952), so T ~ 0.45, t ~ 0.032 s;
    // a factor 2 either way allows for the lattice and the free-surface detection.
    let t = metric(&o, "first_escape_time_s").expect("row").value;
    assert!(t > 0.016 && t < 0.064, "first escape at {t} s");
    assert!(metric(&o, "failed_at_s").is_none());
}

#[test]
fn strict_domain_in_the_file_or_the_options_stops_the_run() {
    for (text, option) in [(spill("strict = true"), false), (spill(""), true)] {
        let o = run(&text, option);
        let e = o.error.as_deref().expect("the run went on");
        assert!(e.contains("left the domain"), "{e}");
        let failed = metric(&o, "failed_at_s").expect("failed_at_s row").value;
        // The strict run stops at the first escape (the same bounds as above).
        assert!(failed > 0.016 && failed < 0.064, "{failed}");
        assert_eq!(metric(&o, "escaped_particles").expect("row").value, 0.0);
    }
    // `strict = false` is the default.
    let o = run(&spill("strict = false"), false);
    assert_eq!(o.error, None);
    assert!(metric(&o, "escaped_particles").unwrap().value > 0.0);
}
