//! The error builder of the table resolvers and the plane geometry they share.
//!
//! [`Ctx`] binds the file label of errors to the spacing `l0` and the lattice offset that
//! resolve resolution-dependent coordinates ([`Coord`]: `v + s l0`, or `v` snapped to the
//! nearest lattice cell boundary, then `s` spacings); its checks (`positive`, `point`, `only`,
//! `require`, ...) give every table the same error wording. The polygon helpers: bounding box,
//! even-odd point-in-polygon test, signed area (shoelace formula
//! `A = 1/2 sum (x_i y_{i+1} - x_{i+1} y_i)`), the line spacing of a direction, and the checked
//! polygon of a `vertices` field.

use crate::casefile::schema::*;
use crate::casefile::CaseFileError;
use mps_core::math::{Real, Vec2};

/// Error builder bound to one file, and the spacing and lattice offset that resolve
/// resolution-dependent coordinates ([`Coord`]).
pub(super) struct Ctx<'a> {
    pub file: &'a str,
    pub l0: Real,
    pub off: Vec2,
}

pub(super) type R<T> = Result<T, CaseFileError>;

impl Ctx<'_> {
    pub(super) fn err<T>(&self, path: impl Into<String>, msg: impl Into<String>) -> R<T> {
        Err(CaseFileError::new(self.file, path, msg))
    }
    pub(super) fn positive(&self, path: &str, v: Real, what: &str) -> R<Real> {
        if v.is_finite() && v > 0.0 {
            Ok(v)
        } else {
            self.err(path, format!("expected a positive {what}, got {v}"))
        }
    }
    pub(super) fn non_negative(&self, path: &str, v: Real, what: &str) -> R<Real> {
        if v.is_finite() && v >= 0.0 {
            Ok(v)
        } else {
            self.err(path, format!("expected a {what} >= 0, got {v}"))
        }
    }
    pub(super) fn finite(&self, path: &str, v: Real, what: &str) -> R<Real> {
        if v.is_finite() {
            Ok(v)
        } else {
            self.err(path, format!("expected a finite {what}, got {v}"))
        }
    }
    /// A point (m) at this context's spacing.
    pub(super) fn point(&self, path: &str, p: Point) -> R<Vec2> {
        let q = [p[0].at(self.l0, self.off.x), p[1].at(self.l0, self.off.y)];
        if p.iter()
            .all(|c| c.value.is_finite() && c.spacings.is_finite())
            && q[0].is_finite()
            && q[1].is_finite()
        {
            Ok(Vec2::new(q[0], q[1]))
        } else {
            self.err(
                path,
                format!("expected finite coordinates [x, y] in m, got {p:?}"),
            )
        }
    }
    /// A coordinate along x (`axis` 0) or y (1), m.
    pub(super) fn coord(&self, path: &str, c: Coord, axis: usize, what: &str) -> R<Real> {
        let o = if axis == 0 { self.off.x } else { self.off.y };
        let v = c.at(self.l0, o);
        if c.value.is_finite() && c.spacings.is_finite() && v.is_finite() {
            Ok(v)
        } else {
            self.err(path, format!("expected a finite {what}, got {c:?}"))
        }
    }
    /// A vector of plain numbers.
    pub(super) fn vector(&self, path: &str, p: Pair) -> R<Vec2> {
        if p[0].is_finite() && p[1].is_finite() {
            Ok(Vec2::new(p[0], p[1]))
        } else {
            self.err(
                path,
                format!("expected finite components [x, y], got {p:?}"),
            )
        }
    }
    /// Fields of a kinded table that are set but do not apply to the kind.
    pub(super) fn only(
        &self,
        path: &str,
        kind: &str,
        set: &[(&str, bool)],
        allowed: &[&str],
    ) -> R<()> {
        for (name, is_set) in set {
            if *is_set && !allowed.contains(name) {
                return self.err(
                    format!("{path}.{name}"),
                    format!(
                        "does not apply to kind = \"{kind}\" (its fields: kind, {})",
                        allowed.join(", ")
                    ),
                );
            }
        }
        Ok(())
    }
    pub(super) fn require<T: Clone>(&self, path: &str, v: &Option<T>, kind: &str) -> R<T> {
        match v {
            Some(x) => Ok(x.clone()),
            None => self.err(path, format!("missing: required for kind = \"{kind}\"")),
        }
    }
}

/// Bounding box (lower-left, upper-right corner) of points.
pub(super) fn bbox(v: &[Vec2]) -> (Vec2, Vec2) {
    let mut lo = Vec2::new(Real::INFINITY, Real::INFINITY);
    let mut hi = Vec2::new(Real::NEG_INFINITY, Real::NEG_INFINITY);
    for p in v {
        lo = lo.inf(p);
        hi = hi.sup(p);
    }
    (lo, hi)
}

/// Even-odd point-in-polygon test.
pub(super) fn inside_polygon(v: &[Vec2], r: Vec2) -> bool {
    let mut inside = false;
    let n = v.len();
    let mut j = n - 1;
    for i in 0..n {
        let (a, b) = (v[i], v[j]);
        if (a.y > r.y) != (b.y > r.y) {
            let x = a.x + (r.y - a.y) * (b.x - a.x) / (b.y - a.y);
            if r.x < x {
                inside = !inside;
            }
        }
        j = i;
    }
    inside
}

/// Signed area of a polygon (m^2; positive when counter-clockwise).
pub(super) fn signed_area(v: &[Vec2]) -> Real {
    let n = v.len();
    (0..n)
        .map(|i| {
            let (a, b) = (v[i], v[(i + 1) % n]);
            a.x * b.y - b.x * a.y
        })
        .sum::<Real>()
        * 0.5
}

/// Line spacing and orientation class of a direction: (spacing factor, is 45 degrees).
pub(super) fn orientation(t: Vec2) -> (Real, bool) {
    let eps = 1e-9;
    if t.x.abs() < eps || t.y.abs() < eps {
        (1.0, false)
    } else if (t.x.abs() - t.y.abs()).abs() < eps {
        (std::f64::consts::FRAC_1_SQRT_2, true)
    } else {
        (1.0, false)
    }
}

/// The checked polygon of a `vertices` field: at least three vertices inside the domain
/// (`inside`) and a positive area.
pub(super) fn polygon(
    c: &Ctx,
    path: &str,
    vs: &[Point],
    inside: &dyn Fn(&str, Vec2) -> R<()>,
) -> R<Vec<Vec2>> {
    if vs.len() < 3 {
        return c.err(
            path,
            format!("expected at least three vertices, got {}", vs.len()),
        );
    }
    let mut v = Vec::new();
    for (m, p) in vs.iter().enumerate() {
        let pp = format!("{path}[{m}]");
        let q = c.point(&pp, *p)?;
        inside(&pp, q)?;
        v.push(q);
    }
    let (lo, hi) = bbox(&v);
    let scale = (hi - lo).norm();
    if !(signed_area(&v).abs() > 1e-12 * scale * scale) {
        return c.err(
            path,
            "expected a polygon of positive area, got a degenerate one",
        );
    }
    Ok(v)
}
