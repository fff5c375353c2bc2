//! The `[[probe]]` tables: per probe kind its checks, its [`Probe`] and its metrics.
//!
//! Kinds: `pressure` (the wall particle nearest to a point, [`WallPressure`]),
//! `pressure-profile` (pressure along a vertical line at given times, [`ColumnProfile`]),
//! `elevation` (surface elevation at gauges over time, [`ElevationProbe`]), `runup` (run-up
//! on a wall or slope segment, [`RunUpLine`]), `surface-profile` (the surface at given times,
//! [`SurfaceProfile`]), `extent` (fluid extent over time, [`ExtentProbe`]) and `snapshots`
//! (fluid snapshots at given times, [`Snapshots`]). Each probe writes `probes/<name>.csv`;
//! names are file-name safe, unique, and not `diagnostics`. Metrics (suffixed like the case's
//! metric names): the mean and finite maximum of a pressure probe, the maximum elevation at
//! every gauge, the maximum run-up and its time, the maximum `x` of the fluid extent.

use super::ctx::{Ctx, R};
use crate::casefile::probes::{ElevationProbe, ExtentProbe, Renamed, RunUpLine, SurfaceProfile};
use crate::casefile::schema::*;
use crate::probes::{ColumnProfile, Probe, ProbeTable, Snapshots, WallPressure};
use crate::Metric;
use mps_core::math::{Real, Vec2};

/// A probe definition.
#[derive(Clone, Debug, PartialEq)]
pub enum ProbeDef {
    /// Pressure of the wall particle nearest to a point.
    Pressure {
        /// Table name.
        name: String,
        /// Point (m).
        point: Vec2,
    },
    /// Pressure along a vertical line at given times.
    PressureProfile {
        /// Table name.
        name: String,
        /// Line x (m).
        x: Real,
        /// Times (s).
        times: Vec<Real>,
    },
    /// Surface elevation at gauges over time.
    Elevation {
        /// Table name.
        name: String,
        /// Gauge positions (m).
        gauges: Vec<Real>,
    },
    /// Run-up on a wall or slope segment.
    RunUp {
        /// Table name.
        name: String,
        /// Segment start (m).
        a: Vec2,
        /// Segment end (m).
        b: Vec2,
        /// Contact band (spacings).
        band: Real,
    },
    /// Surface profile at given times.
    SurfaceProfile {
        /// Table name prefix.
        name: String,
        /// Times (s).
        times: Vec<Real>,
        /// Range (m).
        range: (Real, Real),
        /// Point spacing (m).
        dx: Real,
    },
    /// Fluid extent over time.
    Extent {
        /// Table name.
        name: String,
    },
    /// Fluid snapshots at given times.
    Snapshots {
        /// Table name prefix.
        name: String,
        /// Times (s).
        times: Vec<Real>,
    },
}

/// `[[probe]]`: every probe checked (points inside the domain, `inside`), names unique.
pub(super) fn resolve(
    c: &Ctx,
    spec: &[ProbeSpec],
    inside: &dyn Fn(&str, Vec2) -> R<()>,
) -> R<Vec<ProbeDef>> {
    let mut probes = Vec::new();
    let mut names: Vec<String> = Vec::new();
    for (k, p) in spec.iter().enumerate() {
        let path = format!("probe[{k}]");
        probes.push(probe(c, &path, p, inside)?);
        if p.name.is_empty()
            || !p
                .name
                .chars()
                .all(|ch| ch.is_ascii_alphanumeric() || "-_.".contains(ch))
        {
            return c.err(
                format!("{path}.name"),
                format!(
                    "expected a file-name-safe name (letters, digits, '-', '_', '.'), got '{}'",
                    p.name
                ),
            );
        }
        if names.contains(&p.name) || p.name == "diagnostics" {
            return c.err(
                    format!("{path}.name"),
                    format!("the name '{}' is already used (each probe writes probes/<name>.csv; 'diagnostics' is reserved)", p.name),
                );
        }
        names.push(p.name.clone());
    }
    Ok(probes)
}

/// Times (s) of a probe: at least one, each `>= 0`, sorted.
fn times(c: &Ctx, path: &str, t: &Option<Vec<f64>>, kind: &str) -> R<Vec<Real>> {
    let mut v = c.require(path, t, kind)?;
    if v.is_empty() {
        return c.err(path, "expected at least one time in s");
    }
    for (k, x) in v.iter().enumerate() {
        c.non_negative(&format!("{path}[{k}]"), *x, "time in s")?;
    }
    v.sort_by(|a, b| a.total_cmp(b));
    Ok(v)
}

/// One `[[probe]]` table, by kind.
fn probe(c: &Ctx, path: &str, p: &ProbeSpec, inside: &dyn Fn(&str, Vec2) -> R<()>) -> R<ProbeDef> {
    let set = [
        ("point", p.point.is_some()),
        ("x", p.x.is_some()),
        ("gauges", p.gauges.is_some()),
        ("times", p.times.is_some()),
        ("segment", p.segment.is_some()),
        ("band", p.band.is_some()),
        ("range", p.range.is_some()),
        ("dx", p.dx.is_some()),
    ];
    match p.kind.as_str() {
        "pressure" => pressure(c, path, p, &set, inside),
        "pressure-profile" => pressure_profile(c, path, p, &set),
        "elevation" => elevation(c, path, p, &set),
        "runup" => runup(c, path, p, &set),
        "surface-profile" => surface_profile(c, path, p, &set),
        "extent" => extent(c, path, p, &set),
        "snapshots" => snapshots(c, path, p, &set),
        o => c.err(
            format!("{path}.kind"),
            format!(
                "expected one of \"pressure\", \"pressure-profile\", \"elevation\", \"runup\", \
                     \"surface-profile\", \"extent\", \"snapshots\", got \"{o}\""
            ),
        ),
    }
}

/// `kind = "pressure"`.
fn pressure(
    c: &Ctx,
    path: &str,
    p: &ProbeSpec,
    set: &[(&str, bool)],
    inside: &dyn Fn(&str, Vec2) -> R<()>,
) -> R<ProbeDef> {
    let (name, kind) = (p.name.clone(), "pressure");
    let f = |s: &str| format!("{path}.{s}");
    c.only(path, kind, set, &["name", "point"])?;
    let q = c.point(&f("point"), c.require(&f("point"), &p.point, kind)?)?;
    inside(&f("point"), q)?;
    Ok(ProbeDef::Pressure { name, point: q })
}

/// `kind = "pressure-profile"`.
fn pressure_profile(c: &Ctx, path: &str, p: &ProbeSpec, set: &[(&str, bool)]) -> R<ProbeDef> {
    let (name, kind) = (p.name.clone(), "pressure-profile");
    let f = |s: &str| format!("{path}.{s}");
    c.only(path, kind, set, &["name", "x", "times"])?;
    let x = c.coord(&f("x"), c.require(&f("x"), &p.x, kind)?, 0, "x in m")?;
    Ok(ProbeDef::PressureProfile {
        name,
        x,
        times: times(c, &f("times"), &p.times, kind)?,
    })
}

/// `kind = "elevation"`.
fn elevation(c: &Ctx, path: &str, p: &ProbeSpec, set: &[(&str, bool)]) -> R<ProbeDef> {
    let (name, kind) = (p.name.clone(), "elevation");
    let f = |s: &str| format!("{path}.{s}");
    c.only(path, kind, set, &["name", "gauges"])?;
    let g = c.require(&f("gauges"), &p.gauges, kind)?;
    if g.is_empty() || g.len() > 1000 {
        return c.err(
            f("gauges"),
            format!("expected 1 to 1000 gauge positions, got {}", g.len()),
        );
    }
    for (k, x) in g.iter().enumerate() {
        c.finite(&format!("{path}.gauges[{k}]"), *x, "x in m")?;
    }
    Ok(ProbeDef::Elevation { name, gauges: g })
}

/// `kind = "runup"`.
fn runup(c: &Ctx, path: &str, p: &ProbeSpec, set: &[(&str, bool)]) -> R<ProbeDef> {
    let (name, kind) = (p.name.clone(), "runup");
    let f = |s: &str| format!("{path}.{s}");
    c.only(path, kind, set, &["name", "segment", "band"])?;
    let s = c.require(&f("segment"), &p.segment, kind)?;
    if s.len() != 2 {
        return c.err(
            f("segment"),
            format!("expected two points [[x0, y0], [x1, y1]], got {}", s.len()),
        );
    }
    let a = c.point(&format!("{path}.segment[0]"), s[0])?;
    let b = c.point(&format!("{path}.segment[1]"), s[1])?;
    if !((b - a).norm() > 0.0) {
        return c.err(f("segment"), "expected two distinct points");
    }
    let band = match p.band {
        Some(v) => c.positive(&f("band"), v, "band in spacings")?,
        None => 1.5,
    };
    Ok(ProbeDef::RunUp { name, a, b, band })
}

/// `kind = "surface-profile"`.
fn surface_profile(c: &Ctx, path: &str, p: &ProbeSpec, set: &[(&str, bool)]) -> R<ProbeDef> {
    let (name, kind) = (p.name.clone(), "surface-profile");
    let f = |s: &str| format!("{path}.{s}");
    c.only(path, kind, set, &["name", "times", "range", "dx"])?;
    let r = c.require(&f("range"), &p.range, kind)?;
    let (x0, x1) = (
        c.finite(&f("range"), r[0], "x in m")?,
        c.finite(&f("range"), r[1], "x in m")?,
    );
    if !(x1 > x0) {
        return c.err(
            f("range"),
            format!("expected [x_start, x_end] with x_end > x_start, got {r:?}"),
        );
    }
    let dx = c.positive(&f("dx"), c.require(&f("dx"), &p.dx, kind)?, "spacing in m")?;
    if (x1 - x0) / dx > 1e5 {
        return c.err(
            f("dx"),
            format!(
                "expected at most 1e5 profile points, got {:.3e}",
                (x1 - x0) / dx
            ),
        );
    }
    Ok(ProbeDef::SurfaceProfile {
        name,
        times: times(c, &f("times"), &p.times, kind)?,
        range: (x0, x1),
        dx,
    })
}

/// `kind = "extent"`.
fn extent(c: &Ctx, path: &str, p: &ProbeSpec, set: &[(&str, bool)]) -> R<ProbeDef> {
    let (name, kind) = (p.name.clone(), "extent");
    c.only(path, kind, set, &["name"])?;
    Ok(ProbeDef::Extent { name })
}

/// `kind = "snapshots"`.
fn snapshots(c: &Ctx, path: &str, p: &ProbeSpec, set: &[(&str, bool)]) -> R<ProbeDef> {
    let (name, kind) = (p.name.clone(), "snapshots");
    let f = |s: &str| format!("{path}.{s}");
    c.only(path, kind, set, &["name", "times"])?;
    Ok(ProbeDef::Snapshots {
        name,
        times: times(c, &f("times"), &p.times, kind)?,
    })
}

impl ProbeDef {
    /// The probe that records this definition's table; `level` is the still-water level (m),
    /// `l0` the spacing (m), `dt` the sampling interval of the surface probes (s).
    pub(super) fn probe(&self, level: Real, l0: Real, dt: Real) -> Box<dyn Probe> {
        match self {
            ProbeDef::Pressure { name, point } => {
                Box::new(WallPressure::new(name, point.x, point.y))
            }
            ProbeDef::PressureProfile { name, x, times } => {
                Box::new(ColumnProfile::new(name, *x, times.clone()))
            }
            ProbeDef::Elevation { name, gauges } => {
                Box::new(ElevationProbe::new(name, gauges.clone(), level, dt))
            }
            ProbeDef::RunUp { name, a, b, band } => {
                Box::new(RunUpLine::new(name, *a, *b, band * l0, level, dt))
            }
            ProbeDef::SurfaceProfile {
                name,
                times,
                range,
                dx,
            } => Box::new(SurfaceProfile::new(name, times.clone(), *range, *dx, level)),
            ProbeDef::Extent { name } => Box::new(ExtentProbe::new(name, dt)),
            ProbeDef::Snapshots { name, times } => Box::new(Renamed {
                inner: Snapshots::new(times.clone()),
                from: "snapshot_".into(),
                to: format!("{name}_"),
            }),
        }
    }

    /// Appends the metrics of this probe's table (names suffixed by `sfx`, source `src`).
    pub(super) fn metrics(
        &self,
        tables: &[ProbeTable],
        sfx: &str,
        src: &str,
        out: &mut Vec<Metric>,
    ) {
        let col = |name: &str, c: &str| -> Vec<Real> {
            tables
                .iter()
                .find(|t| t.name == name)
                .and_then(|t| t.column(c))
                .unwrap_or_default()
        };
        let finite_max = |v: &[Real]| -> Option<(usize, Real)> {
            v.iter()
                .copied()
                .enumerate()
                .filter(|(_, x)| x.is_finite())
                .fold(None, |a, (i, x)| match a {
                    Some((_, b)) if b >= x => a,
                    _ => Some((i, x)),
                })
        };
        match self {
            ProbeDef::Pressure { name, .. } => {
                let v = col(name, "p");
                if !v.is_empty() {
                    let mean = v.iter().sum::<Real>() / v.len() as Real;
                    out.push(Metric::plain(&format!("{name}_mean{sfx}"), mean, "Pa", src));
                    if let Some((_, m)) = finite_max(&v) {
                        out.push(Metric::plain(&format!("{name}_max{sfx}"), m, "Pa", src));
                    }
                }
            }
            ProbeDef::Elevation { name, gauges } => {
                for x in gauges {
                    let v = col(name, &format!("eta_x{x:.2}"));
                    if let Some((_, m)) = finite_max(&v) {
                        out.push(Metric::plain(
                            &format!("{name}_max[x={x:.2}]{sfx}"),
                            m,
                            "m",
                            src,
                        ));
                    }
                }
            }
            ProbeDef::RunUp { name, .. } => {
                let r = col(name, "runup");
                let t = col(name, "t");
                if let Some((k, m)) = finite_max(&r) {
                    out.push(Metric::plain(&format!("{name}_max{sfx}"), m, "m", src));
                    out.push(Metric::plain(&format!("{name}_t_max{sfx}"), t[k], "s", src));
                }
            }
            ProbeDef::Extent { name } => {
                if let Some((_, m)) = finite_max(&col(name, "x_max")) {
                    out.push(Metric::plain(&format!("{name}_x_max{sfx}"), m, "m", src));
                }
            }
            _ => {}
        }
    }
}
