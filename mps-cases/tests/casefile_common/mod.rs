//! Helpers of the case-file integration tests (`casefile.rs`, `casefile_starts.rs`): the
//! valid base file of the bad-input tests, loading with an expected error, the error's form,
//! text replacement and the stepped scene with a moving body.

use mps_cases::casefile::{self, CaseFileError};
use std::path::Path;

/// The valid base of the bad-input tests: the still-water tank in plain numbers (the shipped
/// file as it was before it took resolution-dependent coordinates; the shipped file itself
/// is checked against the built-in scene and mutated below).
pub fn base() -> String {
    std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/still-water-plain.toml"),
    )
    .unwrap()
}

/// Loads `text` as `bad.toml` and builds its scene; returns the error.
pub fn load_err(text: &str) -> CaseFileError {
    let r = casefile::from_str(text, "bad.toml", Path::new(".")).and_then(|c| c.build_scene(1.0));
    match r {
        Ok(_) => panic!("expected an error for:\n{text}"),
        Err(e) => e,
    }
}

/// Asserts the error names `path` and says `expect`, and prints as one line naming the file.
pub fn assert_err(e: &CaseFileError, path: &str, expect: &str) {
    assert_eq!(e.path, path, "wrong path in: {e}");
    assert!(e.message.contains(expect), "'{expect}' missing in: {e}");
    let line = e.to_string();
    assert!(line.starts_with("bad.toml"), "{line}");
    assert!(!line.contains('\n'), "not one line: {line}");
    assert!(line.contains(path), "{line}");
}

pub fn replace(text: &str, from: &str, to: &str) -> String {
    assert!(text.contains(from), "base file lacks '{from}'");
    text.replacen(from, to, 1)
}

/// A stepped bed (a concave fluid corner at the step top, convex ones at its foot and in the
/// tank corners) under both layering rules, with a CSV-driven box above the water.
pub fn step_scene(layering: &str, dir: &Path) -> String {
    std::fs::write(
        dir.join("box.csv"),
        "t [s],dx [m],dy [m]\n0,0,0\n0.5,0.05,0\n1,0.05,-0.02\n",
    )
    .unwrap();
    format!(
        r#"
[domain]
min = [-0.1, -0.1]
max = [0.4, 0.5]
[particles]
spacing = 0.01
[solver]
end_time = 0.1
[walls]
layering = "{layering}"
[[wall]]
points = [[0.0, 0.35], [0.0, 0.0], [0.1, 0.0], [0.1, 0.05], [0.3, 0.05], [0.3, 0.35]]
[[fluid]]
kind = "rectangle"
min = [0.0, 0.0]
max = [0.3, 0.2]
[[body]]
polygon = [[0.12, 0.25], [0.18, 0.25], [0.18, 0.29], [0.12, 0.29]]
[body.motion]
kind = "csv"
file = "box.csv"
"#
    )
}
