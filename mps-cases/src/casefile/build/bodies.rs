//! The `[[body]]` tables: moving bodies, their particles and their prescribed motion.
//!
//! A body polygon is filled with the sites of its own lattice
//! `v_0 + ((i + a) l0, (j + b) l0)` (`body.lattice_offset`, from its first vertex) inside
//! the polygon; a site within one line spacing of a face not listed in `dry_faces` is wall,
//! the rest dummy. With `lattice = "scene"` the sites are the scene's lattice sites inside the
//! polygon (a reference position), and `[body.start]` translates them along the polynomial
//! motion's direction until vertex `k` is at `zero_height - z(0)` (the landslide wedge: its
//! sites stay on the slope's lattice diagonals while the wedge starts off the lattice).
//! Positions follow the motion law exactly (`mps_core::body`); the particles start with the
//! law's velocity at t = 0 and zero pressure.
//!
//! The motion is the paper's Eq. 36 polynomial drop along a line
//! (`motion.kind = "polynomial"`: the drop `z(t)` a polynomial in `t` with the given
//! coefficients, along the downward `direction`, optionally brought to rest at `stop_drop` by
//! a linear velocity ramp of `stop_ramp` s) or a CSV trajectory (`motion.kind = "csv"`,
//! [`CsvTrajectory`]).

use super::ctx::{bbox, inside_polygon, orientation, polygon, signed_area, Ctx, R};
use super::CaseFile;
use crate::casefile::schema::*;
use crate::casefile::CsvTrajectory;
use crate::geometry::nearest_on_segment;
use mps_core::body::{MotionLaw, PolynomialAlongLine};
use mps_core::math::{Real, Vec2};
use mps_core::{ParticleKind, ParticleSet};
use std::path::Path;

/// A moving body.
#[derive(Clone, Debug)]
pub struct BodyDef {
    /// Polygon at t = 0 (m).
    pub polygon: Vec<Vec2>,
    /// Per face: rests on a wall (no wall layer).
    pub dry: Vec<bool>,
    /// Lattice offset from vertex 0 (spacings).
    pub offset: Vec2,
    /// Whether the body's sites are the scene's lattice sites inside `polygon`.
    pub scene_lattice: bool,
    /// Translation from `polygon` to the t = 0 position (m; zero without `start`).
    pub shift: Vec2,
    /// The motion law.
    pub motion: MotionDef,
}

/// A motion law of a body.
#[derive(Clone, Debug)]
pub enum MotionDef {
    /// Polynomial drop along a line (Eq. 36).
    Polynomial(PolynomialAlongLine),
    /// CSV trajectory.
    Csv(CsvTrajectory),
}

impl MotionDef {
    pub(super) fn boxed(&self) -> Box<dyn MotionLaw> {
        match self {
            MotionDef::Polynomial(m) => Box::new(m.clone()),
            MotionDef::Csv(m) => Box::new(m.clone()),
        }
    }
}

/// `[[body]]`: the polygons (inside the domain, `inside`), dry faces, lattices, motions and
/// start positions; `base_dir` resolves CSV trajectory paths.
pub(super) fn resolve(
    c: &Ctx,
    spec: &[BodySpec],
    base_dir: &Path,
    inside: &dyn Fn(&str, Vec2) -> R<()>,
) -> R<Vec<BodyDef>> {
    let mut bodies = Vec::new();
    for (k, b) in spec.iter().enumerate() {
        let path = format!("body[{k}]");
        let poly = polygon(c, &format!("{path}.polygon"), &b.polygon, inside)?;
        let mut dry = vec![false; poly.len()];
        for (m, &f) in b.dry_faces.iter().enumerate() {
            if f < 0 || f as usize >= poly.len() {
                return c.err(
                    format!("{path}.dry_faces[{m}]"),
                    format!(
                        "expected a face index 0..{} (face k joins vertex k and k + 1), got {f}",
                        poly.len() - 1
                    ),
                );
            }
            dry[f as usize] = true;
        }
        let offset = c.vector(
            &format!("{path}.lattice_offset"),
            b.lattice_offset.unwrap_or([0.5, 0.5]),
        )?;
        let motion = motion(c, &format!("{path}.motion"), &b.motion, base_dir)?;
        let scene_lattice = match b.lattice.as_deref() {
            None | Some("body") => false,
            Some("scene") => true,
            Some(o) => {
                return c.err(
                    format!("{path}.lattice"),
                    format!("expected \"body\" or \"scene\", got \"{o}\""),
                )
            }
        };
        if scene_lattice && b.lattice_offset.is_some() {
            return c.err(
                format!("{path}.lattice_offset"),
                "does not apply to lattice = \"scene\" (the scene's offset is used)",
            );
        }
        let shift = match (&b.start, &motion) {
                (None, _) => Vec2::zeros(),
                (Some(st), MotionDef::Polynomial(law)) => {
                    let k = st.vertex.unwrap_or(0);
                    if k < 0 || k as usize >= poly.len() {
                        return c.err(
                            format!("{path}.start.vertex"),
                            format!("expected a vertex index 0..{}, got {k}", poly.len() - 1),
                        );
                    }
                    let zh = c.finite(&format!("{path}.start.zero_height"), st.zero_height, "height in m")?;
                    // Along the direction e, scaled to unit drop: the vertex ends at
                    // zero_height - z(0).
                    let e = b.motion.direction.unwrap_or([0.0, -1.0]);
                    let sigma = poly[k as usize].y - (zh - law.drop_at(0.0).0);
                    sigma * Vec2::new(e[0] / -e[1], e[1] / -e[1])
                }
                (Some(_), MotionDef::Csv(_)) => {
                    return c.err(
                        format!("{path}.start"),
                        "applies only to motion.kind = \"polynomial\" (a CSV trajectory starts at the polygon)",
                    )
                }
            };
        bodies.push(BodyDef {
            polygon: poly,
            dry,
            offset,
            scene_lattice,
            shift,
            motion,
        });
    }
    Ok(bodies)
}

/// Fills a body polygon on its lattice; returns the particle indices.
pub(super) fn fill_body(
    b: &BodyDef,
    l0: Real,
    scene_offset: Vec2,
    p: &mut ParticleSet,
) -> Vec<u32> {
    let v = &b.polygon;
    let n = v.len();
    let ccw = signed_area(v) > 0.0;
    // Wetted faces: (point, inward normal, line spacing).
    let faces: Vec<(Vec2, Vec2, Real)> = (0..n)
        .filter(|&k| !b.dry[k])
        .map(|k| {
            let (a, c) = (v[k], v[(k + 1) % n]);
            let t = (c - a).normalize();
            let inward = if ccw {
                Vec2::new(-t.y, t.x)
            } else {
                Vec2::new(t.y, -t.x)
            };
            (a, inward, orientation(t).0 * l0)
        })
        .collect();
    // The lattice: the body's own from vertex 0, or the scene's (`scene_offset`).
    let (v0, off) = match b.scene_lattice {
        true => (Vec2::zeros(), scene_offset),
        false => (v[0], b.offset),
    };
    let (lo, hi) = bbox(v);
    let (i0, i1) = CaseFile::index_range(lo.x - v0.x, hi.x - v0.x, l0, off.x);
    let (j0, j1) = CaseFile::index_range(lo.y - v0.y, hi.y - v0.y, l0, off.y);
    let mut idx = Vec::new();
    let first = p.len();
    for j in j0..=j1 {
        for i in i0..=i1 {
            let site = Vec2::new((i as Real + off.x) * l0, (j as Real + off.y) * l0);
            let r = if b.scene_lattice { site } else { v0 + site };
            if !inside_polygon(v, r) {
                continue;
            }
            let wall = faces
                .iter()
                .any(|&(a, nrm, s)| (r - a).dot(&nrm) <= s * (1.0 + 1e-9));
            idx.push(p.len() as u32);
            let kind = if wall {
                ParticleKind::Wall
            } else {
                ParticleKind::Dummy
            };
            p.push(r + b.shift, Vec2::zeros(), kind);
        }
    }
    if b.scene_lattice {
        // Wall surface: the nearest point of the wetted faces at t = 0, exact (no rounding)
        // on axis-aligned faces.
        let w: Vec<Vec2> = v.iter().map(|&q| q + b.shift).collect();
        p.set_wall_points(first, |r| {
            (0..n)
                .filter(|&k| !b.dry[k])
                .map(|k| nearest_on_segment_exact(r, w[k], w[(k + 1) % n]))
                .min_by(|a, c| (a - r).norm().total_cmp(&(c - r).norm()))
        });
    } else {
        // Wall surface: the nearest point of the wetted faces (none: unknown).
        p.set_wall_points(first, |r| {
            (0..n)
                .filter(|&k| !b.dry[k])
                .map(|k| nearest_on_segment(r, v[k], v[(k + 1) % n]))
                .min_by(|a, c| (a - r).norm().total_cmp(&(c - r).norm()))
        });
    }
    idx
}

/// [`nearest_on_segment`], computed without rounding for vertical and horizontal segments
/// (the projection keeps the other coordinate of `r`).
fn nearest_on_segment_exact(r: Vec2, a: Vec2, b: Vec2) -> Vec2 {
    if a.x == b.x {
        Vec2::new(a.x, r.y.clamp(a.y.min(b.y), a.y.max(b.y)))
    } else if a.y == b.y {
        Vec2::new(r.x.clamp(a.x.min(b.x), a.x.max(b.x)), a.y)
    } else {
        nearest_on_segment(r, a, b)
    }
}

/// `[body.motion]`: a polynomial drop along a line or a CSV trajectory.
fn motion(c: &Ctx, path: &str, m: &MotionSpec, base_dir: &Path) -> R<MotionDef> {
    let set = [
        ("coefficients", m.coefficients.is_some()),
        ("direction", m.direction.is_some()),
        ("stop_drop", m.stop_drop.is_some()),
        ("stop_ramp", m.stop_ramp.is_some()),
        ("file", m.file.is_some()),
    ];
    match m.kind.as_str() {
        "polynomial" => {
            c.only(
                path,
                "polynomial",
                &set,
                &["coefficients", "direction", "stop_drop", "stop_ramp"],
            )?;
            let coeffs = c.require(
                &format!("{path}.coefficients"),
                &m.coefficients,
                "polynomial",
            )?;
            if coeffs.is_empty() || coeffs.len() > 16 {
                return c.err(
                    format!("{path}.coefficients"),
                    format!("expected 1 to 16 coefficients, got {}", coeffs.len()),
                );
            }
            for (k, v) in coeffs.iter().enumerate() {
                c.finite(&format!("{path}.coefficients[{k}]"), *v, "coefficient")?;
            }
            let dir = c.vector(
                &format!("{path}.direction"),
                c.require(&format!("{path}.direction"), &m.direction, "polynomial")?,
            )?;
            let mut law = PolynomialAlongLine::new(coeffs, dir).or_else(|e| {
                c.err(
                    format!("{path}.direction"),
                    format!("expected a direction pointing downward: {e}"),
                )
            })?;
            match (m.stop_drop, m.stop_ramp) {
                (None, None) => {}
                (Some(z), Some(ramp)) => {
                    let z = c.finite(&format!("{path}.stop_drop"), z, "drop in m")?;
                    let ramp =
                        c.positive(&format!("{path}.stop_ramp"), ramp, "ramp duration in s")?;
                    law = law.with_stop(z, ramp).or_else(|e| {
                        c.err(
                            format!("{path}.stop_drop"),
                            format!("cannot stop there: {e}"),
                        )
                    })?;
                }
                (Some(_), None) => {
                    return c.err(
                        format!("{path}.stop_ramp"),
                        "missing: required with stop_drop",
                    )
                }
                (None, Some(_)) => {
                    return c.err(
                        format!("{path}.stop_drop"),
                        "missing: required with stop_ramp",
                    )
                }
            }
            Ok(MotionDef::Polynomial(law))
        }
        "csv" => {
            c.only(path, "csv", &set, &["file"])?;
            let f = c.require(&format!("{path}.file"), &m.file, "csv")?;
            let full = base_dir.join(&f);
            let text = std::fs::read_to_string(&full).or_else(|e| {
                c.err(
                    format!("{path}.file"),
                    format!("cannot read '{}': {e}", full.display()),
                )
            })?;
            let traj = CsvTrajectory::parse(&text)
                .or_else(|e| c.err(format!("{path}.file"), format!("'{}': {e}", full.display())))?;
            Ok(MotionDef::Csv(traj))
        }
        o => c.err(
            format!("{path}.kind"),
            format!("expected \"polynomial\" or \"csv\", got \"{o}\""),
        ),
    }
}
