//! The `[[fluid]]` and `[initial]` tables: the fluid regions and the initial condition.
//!
//! A region is a rectangle `[x0, x1) x [y0, y1)` or a simple polygon (even-odd rule), inside
//! the domain; the scene fills it with the lattice sites whose centres lie inside
//! (`scene`). The initial condition is still water at `initial.level` (default: the highest
//! region top) or the solitary wave of the paper's Eq. 29 over a flat bed,
//! `eta(x) = H sech^2(k (x - x0))`, `k = sqrt(3 H / (4 h^3))`, with depth `h`, height `H`
//! and crest `x0`; its velocity is the long-wave field of numerics guide F4 (`consistent`),
//! the paper's Eq. 30 (`paper-eq30`), zero (`rest`), or the exact irrotational wave of the
//! same height (`exact`, Clamond & Dutykh 2013, [`crate::solitary_exact`]). A travelling wave
//! needs `H/h < 0.8` (solitary waves break near 0.78), the exact one `H/h <`
//! [`MAX_RATIO`](crate::solitary_exact::MAX_RATIO); under a solitary wave every region is a
//! rectangle whose top is the still level `bed + h`.

use super::ctx::{bbox, inside_polygon, polygon, Ctx, R};
use super::domain::Domain;
use crate::casefile::schema::*;
use crate::solitary::{SolitaryVelocity, SolitaryWave};
use crate::solitary_exact::{ExactColumn, ExactSolitaryWave, ExactWaveError};
use mps_core::math::{Real, Vec2};

/// A fluid region.
#[derive(Clone, Debug, PartialEq)]
pub enum Region {
    /// `[min.x, max.x) x [min.y, max.y)` (m).
    Rectangle {
        /// Lower-left corner (m).
        min: Vec2,
        /// Upper-right corner (m).
        max: Vec2,
    },
    /// A simple polygon (m).
    Polygon(Vec<Vec2>),
}

impl Region {
    pub(super) fn contains(&self, r: Vec2) -> bool {
        match self {
            Region::Rectangle { min, max } => {
                r.x >= min.x && r.x < max.x && r.y >= min.y && r.y < max.y
            }
            Region::Polygon(v) => inside_polygon(v, r),
        }
    }
    pub(super) fn bbox(&self) -> (Vec2, Vec2) {
        match self {
            Region::Rectangle { min, max } => (*min, *max),
            Region::Polygon(v) => bbox(v),
        }
    }
}

/// The initial condition.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Initial {
    /// Water at rest, hydrostatic pressure below `level` (m).
    StillWater {
        /// Still-water surface (m).
        level: Real,
        /// Dirichlet level `y_s` of the initial pressure (m); `None`: the highest lattice
        /// row centre below `level`.
        pressure_level: Option<Real>,
    },
    /// Eq. 29 solitary wave over a flat bed.
    Solitary {
        /// Bed height (m).
        bed: Real,
        /// The wave (depth h, height H, crest x0; `g` from the physics).
        wave: SolitaryWave,
        /// Initial surface and velocity field (`initial.velocity`).
        velocity: SolitaryStart,
    },
}

/// How a solitary case starts (`initial.velocity`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum SolitaryStart {
    /// Eq. 29 surface with one of the long-wave velocity fields (`"consistent"`, the default,
    /// or `"paper-eq30"`).
    LongWave(SolitaryVelocity),
    /// Eq. 29 hump released from rest (`"rest"`): zero velocity, an exactly irrotational
    /// state that a potential-flow solver can start from without a projection
    /// (docs/wall-runup-potential-flow.md).
    Rest,
    /// The exact irrotational solitary wave of the same height (`"exact"`): surface and
    /// velocity from [`crate::solitary_exact`] (Clamond & Dutykh 2013), not Eq. 29.
    Exact,
}

/// The surface and velocity a solitary scene is filled with (built once per scene).
pub(super) enum SolitaryProfile {
    /// Eq. 29 and a long-wave velocity (`None`: at rest).
    LongWave(SolitaryWave, Option<SolitaryVelocity>),
    /// The exact wave.
    Exact(Box<ExactSolitaryWave>),
}

impl SolitaryProfile {
    pub(super) fn eta(&self, x: Real) -> Real {
        match self {
            SolitaryProfile::LongWave(w, _) => w.eta(x),
            SolitaryProfile::Exact(w) => w.eta(x),
        }
    }

    /// The vertical line at `x` (m), for filling a lattice column: the exact wave finds its
    /// surface pre-image once per line instead of once per particle (the same bits).
    pub(super) fn column(&self, x: Real) -> ProfileColumn<'_> {
        match self {
            SolitaryProfile::LongWave(w, form) => ProfileColumn::LongWave(w, *form, x),
            SolitaryProfile::Exact(w) => ProfileColumn::Exact(w.column(x)),
        }
    }
}

/// One vertical line of a [`SolitaryProfile`].
pub(super) enum ProfileColumn<'a> {
    LongWave(&'a SolitaryWave, Option<SolitaryVelocity>, Real),
    Exact(ExactColumn<'a>),
}

impl ProfileColumn<'_> {
    /// Surface elevation above still water on the line (m).
    pub(super) fn eta(&self) -> Real {
        match self {
            ProfileColumn::LongWave(w, _, x) => w.eta(*x),
            ProfileColumn::Exact(c) => c.eta(),
        }
    }

    /// Velocity at `z'` above the bed (m) on the line.
    pub(super) fn velocity(&self, z: Real) -> Result<Vec2, ExactWaveError> {
        match self {
            ProfileColumn::LongWave(w, Some(form), x) => Ok(w.velocity(*x, z, *form)),
            ProfileColumn::LongWave(_, None, _) => Ok(Vec2::zeros()),
            ProfileColumn::Exact(c) => c.velocity(z),
        }
    }
}

impl Initial {
    /// The still-water level (m).
    pub fn level(&self) -> Real {
        match *self {
            Initial::StillWater { level, .. } => level,
            Initial::Solitary { bed, wave, .. } => bed + wave.depth,
        }
    }
}

/// `[[fluid]]`: at least one region, each inside the domain (`inside`).
pub(super) fn regions(
    c: &Ctx,
    spec: &[FluidSpec],
    inside: &dyn Fn(&str, Vec2) -> R<()>,
) -> R<Vec<Region>> {
    if spec.is_empty() {
        return c.err(
            "fluid",
            "expected at least one [[fluid]] region (the fluid is empty)",
        );
    }
    let mut fluid = Vec::new();
    for (k, f) in spec.iter().enumerate() {
        let path = format!("fluid[{k}]");
        let set = [
            ("min", f.min.is_some()),
            ("max", f.max.is_some()),
            ("vertices", f.vertices.is_some()),
        ];
        match f.kind.as_str() {
            "rectangle" => {
                c.only(&path, "rectangle", &set, &["min", "max"])?;
                let lo = c.point(
                    &format!("{path}.min"),
                    c.require(&format!("{path}.min"), &f.min, "rectangle")?,
                )?;
                let hi = c.point(
                    &format!("{path}.max"),
                    c.require(&format!("{path}.max"), &f.max, "rectangle")?,
                )?;
                if !(hi.x > lo.x && hi.y > lo.y) {
                    return c.err(
                        format!("{path}.max"),
                        format!("expected max > min in x and y, got min {lo:?}, max {hi:?}"),
                    );
                }
                inside(&format!("{path}.min"), lo)?;
                inside(&format!("{path}.max"), hi)?;
                fluid.push(Region::Rectangle { min: lo, max: hi });
            }
            "polygon" => {
                c.only(&path, "polygon", &set, &["vertices"])?;
                let vs = c.require(&format!("{path}.vertices"), &f.vertices, "polygon")?;
                let v = polygon(c, &format!("{path}.vertices"), &vs, inside)?;
                fluid.push(Region::Polygon(v));
            }
            o => {
                return c.err(
                    format!("{path}.kind"),
                    format!("expected \"rectangle\" or \"polygon\", got \"{o}\""),
                )
            }
        }
    }
    Ok(fluid)
}

/// `[initial]`: still water (default) or a solitary wave (module doc); `g` (m/s^2) from the
/// physics.
pub(super) fn initial(
    c: &Ctx,
    i: &InitialSection,
    dom: &Domain,
    fluid: &[Region],
    g: Real,
) -> R<Initial> {
    let kind = i.kind.as_deref().unwrap_or("still-water");
    let set = [
        ("level", i.level.is_some()),
        ("pressure_level", i.pressure_level.is_some()),
        ("bed", i.bed.is_some()),
        ("depth", i.depth.is_some()),
        ("height", i.height.is_some()),
        ("crest", i.crest.is_some()),
        ("velocity", i.velocity.is_some()),
    ];
    match kind {
        "still-water" => {
            c.only("initial", kind, &set, &["level", "pressure_level"])?;
            still_water(c, i, dom, fluid)
        }
        "solitary" => {
            c.only(
                "initial",
                kind,
                &set,
                &["bed", "depth", "height", "crest", "velocity"],
            )?;
            solitary(c, i, fluid, g)
        }
        o => c.err(
            "initial.kind",
            format!("expected \"still-water\" or \"solitary\", got \"{o}\""),
        ),
    }
}

/// `kind = "still-water"`: the level and the Dirichlet level of the initial pressure.
fn still_water(c: &Ctx, i: &InitialSection, dom: &Domain, fluid: &[Region]) -> R<Initial> {
    let (dmin, dmax) = (dom.min, dom.max);
    let level = match i.level {
        Some(l) => {
            let l = c.coord("initial.level", l, 1, "level in m")?;
            if !(dmin.y..=dmax.y).contains(&l) {
                return c.err(
                    "initial.level",
                    format!(
                        "expected a level inside the domain ({} to {} m), got {l}",
                        dmin.y, dmax.y
                    ),
                );
            }
            l
        }
        None => fluid
            .iter()
            .map(|r| r.bbox().1.y)
            .fold(Real::NEG_INFINITY, Real::max),
    };
    let pressure_level = match i.pressure_level {
        Some(y) => Some(c.coord("initial.pressure_level", y, 1, "level in m")?),
        None => None,
    };
    Ok(Initial::StillWater {
        level,
        pressure_level,
    })
}

/// `kind = "solitary"`: the Eq. 29 wave (depth, height, crest, bed) and its velocity field.
fn solitary(c: &Ctx, i: &InitialSection, fluid: &[Region], g: Real) -> R<Initial> {
    let kind = "solitary";
    let bed = match i.bed {
        Some(b) => c.coord("initial.bed", b, 1, "bed height in m")?,
        None => 0.0,
    };
    let depth = c.positive(
        "initial.depth",
        c.require("initial.depth", &i.depth, kind)?,
        "still depth h in m",
    )?;
    let height = c.positive(
        "initial.height",
        c.require("initial.height", &i.height, kind)?,
        "wave height H in m",
    )?;
    // A travelling solitary wave breaks near H/h = 0.78; a hump released from rest
    // is no solitary wave (it splits into two waves of about H/2), so only the
    // moving forms are bounded.
    let at_rest = i.velocity.as_deref() == Some("rest");
    if !at_rest && height >= 0.8 * depth {
        return c.err(
                        "initial.height",
                        format!("expected H/h < 0.8 (solitary waves break near 0.78; a hump with initial.velocity = \"rest\" may be higher), got H = {height} m, h = {depth} m"),
                    );
    }
    let exact_max = crate::solitary_exact::MAX_RATIO;
    if i.velocity.as_deref() == Some("exact") && height >= exact_max * depth {
        return c.err(
                        "initial.height",
                        format!("expected H/h < {exact_max} with initial.velocity = \"exact\" (the exact-wave solver's range; the highest solitary wave is H/h = 0.833), got H = {height} m, h = {depth} m"),
                    );
    }
    let k = (3.0 * height / (4.0 * depth.powi(3))).sqrt();
    if !(k.is_finite() && k > 0.0) {
        return c.err(
            "initial.depth",
            format!(
                "h = {depth} m, H = {height} m give no finite wave number k = sqrt(3 H / (4 h^3))"
            ),
        );
    }
    let crest = c.finite(
        "initial.crest",
        c.require("initial.crest", &i.crest, kind)?,
        "crest position x0 in m",
    )?;
    let velocity = match i.velocity.as_deref() {
        None | Some("consistent") => SolitaryStart::LongWave(SolitaryVelocity::Consistent),
        Some("paper-eq30") => SolitaryStart::LongWave(SolitaryVelocity::PaperEq30),
        Some("rest") => SolitaryStart::Rest,
        Some("exact") => SolitaryStart::Exact,
        Some(o) => {
            return c.err(
                "initial.velocity",
                format!(
                    "expected \"consistent\", \"paper-eq30\", \"rest\" or \"exact\", got \"{o}\""
                ),
            )
        }
    };
    for (k, r) in fluid.iter().enumerate() {
        match r {
            Region::Rectangle { max, .. } => {
                if (max.y - (bed + depth)).abs() > 1e-9 * (1.0 + depth) {
                    return c.err(
                        format!("fluid[{k}].max"),
                        format!(
                            "under a solitary wave a rectangle's top must be the still level \
                                         bed + depth = {} m, got {} m",
                            bed + depth,
                            max.y
                        ),
                    );
                }
            }
            Region::Polygon(_) => return c.err(
                format!("fluid[{k}].kind"),
                "expected \"rectangle\": the solitary wave raises the top edge of rectangles only",
            ),
        }
    }
    Ok(Initial::Solitary {
        bed,
        wave: SolitaryWave {
            depth,
            height,
            x0: crest,
            g,
        },
        velocity,
    })
}
