//! Wording of load errors a user meets while writing a case file: an arithmetic value (TOML
//! has no expressions), the coordinates a domain error prints, and fluid placed beside the
//! tank.

use mps_cases::casefile;
use std::path::Path;

#[allow(dead_code)]
mod casefile_common;
use casefile_common::{assert_err, base, load_err, replace};

/// `spacing = 0.146/40` is a TOML syntax error whose parser message ("expected newline")
/// does not say why; the error adds that values are numbers, not expressions. A plain
/// syntax error elsewhere (a missing bracket) gets no such hint, nor does a negative exponent.
#[test]
fn an_arithmetic_value_is_explained() {
    let t = replace(
        &base(),
        "spacing = 0.00392156862745098",
        "spacing = 0.146/40",
    );
    let e = load_err(&t);
    assert!(e.to_string().contains("not expressions"), "{e}");
    let t = replace(
        &base(),
        "spacing = 0.00392156862745098",
        "spacing = 2 * 0.002",
    );
    assert!(load_err(&t).to_string().contains("not expressions"));
    let t = replace(&base(), "spacing = 0.00392156862745098", "spacing = [0.004");
    let e = load_err(&t);
    assert!(!e.to_string().contains("not expressions"), "{e}");
    // A value that is a number (negative exponent) still loads.
    let t = replace(
        &base(),
        "spacing = 0.00392156862745098",
        "spacing = 3.92156862745098e-3",
    );
    casefile::from_str(&t, "ok.toml", Path::new(".")).expect("an exponent is a number");
}

/// A point outside the domain names the bounds with 6 significant digits, not the 17 of
/// `-0.023529411764705882` (a bound that is a sum of spacings).
#[test]
fn domain_bounds_print_short() {
    let t = replace(
        &base(),
        "min = [-0.05, -0.05]",
        "min = [-0.023529411764705882, -0.05]",
    );
    let t = replace(&t, "max = [0.2, 0.2]", "max = [0.3, 0.2]");
    let msg = load_err(&t).to_string();
    assert!(msg.contains("lies outside the domain"), "{msg}");
    let longest = msg
        .split(|c: char| !(c.is_ascii_digit() || c == '.'))
        .map(|t| t.trim_start_matches('0').trim_start_matches('.').len())
        .max()
        .unwrap_or(0);
    assert!(longest <= 7, "a coordinate with more than 6 digits: {msg}");
}

#[test]
fn fluid_beside_the_tank_is_refused_at_load() {
    // A second block of water above the right wall's top and right of the tank (inside the
    // domain, over no wall) would fall until it left the domain; the loader names it
    // instead. The right wall's dummy layers end near x = 0.216 m, so of the block's 70 sites
    // (x 0.21-0.24 m, 7 columns) the 5 columns from x = 0.2216 m have no solid below them.
    let t = replace(
        &base(),
        "[initial]",
        "[[fluid]]\nkind = \"rectangle\"\nmin = [0.21, 0.32]\nmax = [0.24, 0.36]\n\n[initial]",
    );
    let e = load_err(&t);
    assert_err(
        &e,
        "fluid",
        "no wall, dummy or body particle below them along gravity",
    );
    assert!(
        e.message.contains("50 of 2671 fluid particles") && e.message.contains("(0.221569"),
        "{e}"
    );
}

#[test]
fn a_fluid_region_behind_a_wall_is_named_not_dropped() {
    // A block right of the tank's right wall lies behind it (the solid side of the wall
    // line), so the loader removes every one of its sites; the run would go on without it.
    let t = replace(
        &base(),
        "[initial]",
        "[[fluid]]\nkind = \"rectangle\"\nmin = [0.23, 0.1]\nmax = [0.245, 0.15]\n\n[initial]",
    );
    let e = load_err(&t);
    assert_err(&e, "fluid[1]", "holds no lattice site");
}
