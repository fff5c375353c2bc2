//! Load-time check of a built scene: a body's particles must not sit on the fluid or on the
//! tank's wall and dummy particles. A body placed inside the fluid or over a wall would
//! otherwise keep both sets of particles (two particles at one site), and the first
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

#[cfg(test)]
mod tests {
    use super::*;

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
