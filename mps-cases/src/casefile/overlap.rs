//! Load-time checks of a built scene: a body's particles must not sit on the fluid or on the
//! tank's wall and dummy particles, and every fluid particle must have a solid below it
//! ([`unsupported_fluid`]). A body placed inside the fluid or over a wall would otherwise
//! keep both sets of particles (two particles at one site), and the first
//! pressure solve sees a number density far above `n0` (bed pressures of tens of times
//! hydrostatic after two steps), with no error.
//!
//! Two particles overlap when their centres are closer than [`OVERLAP`] spacings: the
//! lattices of a scene are `l0` apart, and a body on its own lattice (`lattice = "body"`)
//! beside a wall is at least about half a spacing from it, so anything closer is a placement
//! error, not a rounding of the lattices.

use mps_core::math::{Real, Vec2};
use std::collections::HashMap;

/// Closest allowed distance of a body particle to another particle, in spacings.
pub const OVERLAP: Real = 0.45;

/// A particle of the scene the body overlaps: its position, and whether it is fluid.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Overlap {
    /// The body particle's position (m).
    pub body: Vec2,
    /// The other particle's position (m).
    pub other: Vec2,
    /// The other particle is a fluid particle (else a wall or dummy particle).
    pub fluid: bool,
}

/// The first body particle (in `body` order) closer than [`OVERLAP`]` * l0` to one of
/// `others` (position, is fluid), if any. Cell hashing: O(n) in the particle counts.
pub fn first_overlap(body: &[Vec2], others: &[(Vec2, bool)], l0: Real) -> Option<Overlap> {
    let d = OVERLAP * l0;
    let cell = |r: Vec2| ((r.x / d).floor() as i64, (r.y / d).floor() as i64);
    let mut grid: HashMap<(i64, i64), Vec<usize>> = HashMap::new();
    for (k, &(r, _)) in others.iter().enumerate() {
        grid.entry(cell(r)).or_default().push(k);
    }
    for &b in body {
        let (ci, cj) = cell(b);
        let mut best: Option<(Real, usize)> = None;
        for di in -1..=1 {
            for dj in -1..=1 {
                for &k in grid.get(&(ci + di, cj + dj)).into_iter().flatten() {
                    let dist = (others[k].0 - b).norm();
                    if dist < d && best.is_none_or(|(bd, bk)| (dist, k) < (bd, bk)) {
                        best = Some((dist, k));
                    }
                }
            }
        }
        if let Some((_, k)) = best {
            return Some(Overlap {
                body: b,
                other: others[k].0,
                fluid: others[k].1,
            });
        }
    }
    None
}

/// The error message of a body that overlaps `others` ([`first_overlap`]), if it does.
pub fn body_error(body: &[Vec2], others: &[(Vec2, bool)], l0: Real) -> Option<String> {
    let o = first_overlap(body, others, l0)?;
    Some(format!(
        "the body overlaps {} at ({:.6}, {:.6}) m: its particle at ({:.6}, {:.6}) m is closer \
         than {OVERLAP} spacings; expected a body placed beside the fluid and the walls \
         (remove the fluid from its polygon, or move it)",
        if o.fluid {
            "the fluid"
        } else {
            "a wall or dummy particle"
        },
        o.other.x,
        o.other.y,
        o.body.x,
        o.body.y,
    ))
}

/// Fluid placed beside the tank (inside the domain but over no wall) falls until it leaves
/// the domain, and the run only says so once it is gone. A fluid particle is supported when
/// some solid particle (wall, dummy or body) lies below it along `gravity` within one lattice
/// column either side (columns `l0` wide across gravity). Returns how many fluid particles of
/// `pos` (where `fluid[k]` is true) are not supported, and the first of them; `None` when all
/// are, or when there is no gravity. O(n) in the particle count.
pub fn unsupported_fluid(
    pos: &[Vec2],
    fluid: &[bool],
    gravity: Vec2,
    l0: Real,
) -> Option<(usize, Vec2)> {
    let g = gravity.norm();
    if !(g > 0.0) {
        return None;
    }
    let down = gravity / g;
    let across = Vec2::new(-down.y, down.x);
    let column = |r: Vec2| (r.dot(&across) / l0).round() as i64;
    // Lowest solid height (along -gravity) of every column.
    let mut lowest: HashMap<i64, Real> = HashMap::new();
    for (r, _) in pos.iter().zip(fluid).filter(|(_, &f)| !f) {
        let h = -r.dot(&down);
        lowest
            .entry(column(*r))
            .and_modify(|v| *v = v.min(h))
            .or_insert(h);
    }
    let mut count = 0;
    let mut first = None;
    for (r, _) in pos.iter().zip(fluid).filter(|(_, &f)| f) {
        let (c, h) = (column(*r), -r.dot(&down));
        let held = (c - 1..=c + 1).any(|k| lowest.get(&k).is_some_and(|&s| s < h));
        if !held {
            count += 1;
            first.get_or_insert(*r);
        }
    }
    first.map(|r| (count, r))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fluid_over_a_floor_is_supported_and_fluid_beside_it_is_not() {
        let l0 = 0.01;
        let g = Vec2::new(0.0, -9.81);
        // A floor of 10 sites, fluid 3 rows high over its sites 2..8 and 2 columns beyond
        // its right end (columns 11 and 12: more than one column from the floor's last, 9).
        let mut pos = Vec::new();
        let mut fluid = Vec::new();
        for i in 0..10 {
            pos.push(Vec2::new(i as Real * l0, 0.0));
            fluid.push(false);
        }
        for i in (2..8).chain(11..13) {
            for j in 1..4 {
                pos.push(Vec2::new(i as Real * l0, j as Real * l0));
                fluid.push(true);
            }
        }
        let (n, first) = unsupported_fluid(&pos, &fluid, g, l0).expect("fluid beside the floor");
        assert_eq!(n, 6, "the 2 x 3 particles beyond the floor");
        assert!((first - Vec2::new(0.11, 0.01)).norm() < 1e-12, "{first:?}");
        // Without the stray columns everything is supported; without gravity nothing is checked.
        let inside: Vec<bool> = pos
            .iter()
            .zip(&fluid)
            .map(|(r, &f)| f && r.x < 0.1)
            .collect();
        let keep: Vec<Vec2> = pos
            .iter()
            .zip(&fluid)
            .zip(&inside)
            .filter(|((_, &f), &i)| !f || i)
            .map(|((r, _), _)| *r)
            .collect();
        let kf: Vec<bool> = keep.iter().map(|r| r.y > 0.0).collect();
        assert_eq!(unsupported_fluid(&keep, &kf, g, l0), None);
        assert_eq!(unsupported_fluid(&pos, &fluid, Vec2::zeros(), l0), None);
        // A solid above the fluid is no support: a lid alone holds nothing.
        let lid = [Vec2::new(0.0, 0.05), Vec2::new(0.0, 0.02)];
        assert!(unsupported_fluid(&lid, &[false, true], g, l0).is_some());
    }

    #[test]
    fn a_site_shared_with_the_fluid_is_found_and_a_neighbour_one_spacing_away_is_not() {
        let l0 = 0.01;
        let fluid: Vec<(Vec2, bool)> = (0..5)
            .flat_map(|i| (0..5).map(move |j| (Vec2::new(i as Real * l0, j as Real * l0), true)))
            .collect();
        // A body one spacing to the right of the block: every distance is >= l0.
        let beside: Vec<Vec2> = (0..5)
            .map(|j| Vec2::new(5.0 * l0, j as Real * l0))
            .collect();
        assert_eq!(first_overlap(&beside, &fluid, l0), None);
        // A body on the block's lattice, inside it: the first body particle is on a site.
        let inside = [Vec2::new(2.0 * l0, 3.0 * l0)];
        let o = first_overlap(&inside, &fluid, l0).expect("an overlap");
        assert!(o.fluid && (o.other - o.body).norm() < 1e-15, "{o:?}");
        // Just under the bound (0.44 l0) is an overlap, just over it (0.46 l0) is not.
        let near = [Vec2::new(5.0 * l0 - 0.56 * l0, 0.0)];
        assert!(first_overlap(&near, &fluid, l0).is_some());
        let far = [Vec2::new(4.0 * l0 + 0.46 * l0, 0.0)];
        assert_eq!(first_overlap(&far, &fluid, l0), None);
    }
}
