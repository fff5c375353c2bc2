//! Tests of the neighbour search against its brute-force and two-pass twins.

use super::cells::CellGrid;
use super::*;

fn lcg(state: &mut u64) -> Real {
    let mut g = crate::math::Lcg(*state);
    let v = g.next_f64();
    *state = g.0;
    v
}

fn jittered(nx: usize, ny: usize, amp: Real, seed: u64) -> Vec<Vec2> {
    let mut s = seed;
    let mut v = Vec::new();
    for iy in 0..ny {
        for ix in 0..nx {
            v.push(Vec2::new(
                ix as Real + amp * (lcg(&mut s) - 0.5),
                iy as Real + amp * (lcg(&mut s) - 0.5),
            ));
        }
    }
    v
}

fn within(nb: &Neighbours, i: usize, radius: Real) -> Vec<u32> {
    let mut v: Vec<u32> = nb
        .range(i)
        .filter(|&k| nb.dist(i, k) < radius)
        .map(|k| nb.j[k])
        .collect();
    v.sort_unstable();
    v
}

#[test]
fn grid_equals_brute_force_on_jittered_particles() {
    let pos = jittered(23, 17, 0.6, 7);
    let mut nb = Neighbours::new(3.1, 0.3);
    nb.update(&pos);
    let naive = naive_neighbours(&pos, 3.4);
    for i in 0..pos.len() {
        assert_eq!(within(&nb, i, 3.4), naive[i], "particle {i}");
    }
}

#[test]
fn verlet_refresh_keeps_every_pair_within_re() {
    let mut pos = jittered(15, 15, 0.3, 3);
    let mut nb = Neighbours::new(2.1, 0.4);
    nb.update(&pos);
    let mut s = 11u64;
    let mut rebuilt = 0;
    for _ in 0..20 {
        for p in pos.iter_mut() {
            p.x += 0.06 * (lcg(&mut s) - 0.5);
            p.y += 0.06 * (lcg(&mut s) - 0.5);
        }
        if nb.update(&pos) {
            rebuilt += 1;
        }
        let naive = naive_neighbours(&pos, 2.1);
        for i in 0..pos.len() {
            assert_eq!(within(&nb, i, 2.1), naive[i]);
            for k in nb.range(i) {
                let r = pos[nb.j[k] as usize] - pos[i];
                assert_eq!(nb.r_ij(i, k), r);
            }
        }
    }
    assert!(rebuilt >= 1, "moves of up to 0.6 must trigger a rebuild");
}

#[test]
fn pair_geometry_is_the_snapshot_of_the_last_refresh() {
    // The step moves particles (collision, correction) and then still reads the geometry
    // at the positions of the last refresh: the list must not see later moves.
    let mut pos = jittered(8, 8, 0.3, 5);
    let mut nb = Neighbours::new(2.1, 0.4);
    nb.update(&pos);
    let before: Vec<(Vec2, Real)> = (0..pos.len())
        .flat_map(|i| nb.range(i).map(move |k| (i, k)))
        .map(|(i, k)| (nb.r_ij(i, k), nb.dist(i, k)))
        .collect();
    for p in pos.iter_mut() {
        p.x += 0.05;
        p.y *= 1.01;
    }
    let after: Vec<(Vec2, Real)> = (0..pos.len())
        .flat_map(|i| nb.range(i).map(move |k| (i, k)))
        .map(|(i, k)| (nb.r_ij(i, k), nb.dist(i, k)))
        .collect();
    assert_eq!(before, after);
    nb.refresh(&pos);
    let i = 20;
    let k = nb.range(i).start;
    let r = pos[nb.j[k] as usize] - pos[i];
    assert_eq!(nb.r_ij(i, k), r);
    // The stored distance is sqrt(x^2 + y^2) of that same vector, bit for bit.
    assert_eq!(
        nb.dist(i, k).to_bits(),
        (r.x * r.x + r.y * r.y).sqrt().to_bits()
    );
    assert_ne!(
        nb.r_ij(i, k),
        before[k].0,
        "the y-stretch changes every pair vector"
    );
}

#[test]
fn indexed_radius_pairs_are_the_filtered_pairs_bit_for_bit() {
    // The naive twin of a radius list is the filtered loop over the full list: same
    // neighbours, same order, same r_ij and |r_ij| bits, through rebuilds and refreshes.
    let mut pos = jittered(17, 13, 0.4, 9);
    let mut nb = Neighbours::new(3.1, 0.3);
    nb.update(&pos);
    nb.index_radius(2.1);
    nb.index_radius(3.1);
    nb.index_radius(2.1);
    nb.index_radius(2.6);
    assert_eq!(
        nb.radius_lists.len(),
        2,
        "a radius is registered once, and re_max reads the full list"
    );
    let collect = |p: PairsWithin, i: usize| {
        let mut v = Vec::new();
        p.for_each(i, |j, r, d| {
            v.push((j, r.x.to_bits(), r.y.to_bits(), d.to_bits()))
        });
        v
    };
    let mut s = 5u64;
    for step in 0..12 {
        // 1.5 and 2.0 are not registered: they read the list of 2.1, the smallest that
        // covers them; 2.4 reads that of 2.6.
        for re in [1.5, 2.0, 2.1, 2.4, 2.6] {
            let indexed = nb.pairs_within(re);
            let covering = if re <= 2.1 { 2.1 } else { 2.6 };
            assert_eq!(indexed.list.map(|l| l.re), Some(covering), "re {re}");
            let filtered = PairsWithin {
                list: None,
                ..indexed
            };
            for i in 0..pos.len() {
                let a = collect(indexed, i);
                assert_eq!(a, collect(filtered, i), "step {step} re {re} particle {i}");
                assert!(a.iter().all(|&(_, _, _, d)| Real::from_bits(d) < re));
            }
        }
        for p in pos.iter_mut() {
            p.x += 0.05 * (lcg(&mut s) - 0.5);
            p.y += 0.05 * (lcg(&mut s) - 0.5);
        }
        nb.update(&pos);
    }
    // A radius above every registered one reads the full list, filtered.
    assert!(nb.pairs_within(2.8).list.is_none());
}

#[test]
fn boundary_distances_exactly_at_radius_are_excluded() {
    // Pairs at 0.9999 r, r and 1.0001 r (splashsurf-style hand-built case).
    let pos = vec![
        Vec2::new(0.0, 0.0),
        Vec2::new(0.9999, 0.0),
        Vec2::new(0.0, 1.0),
        Vec2::new(-1.0001, 0.0),
    ];
    let mut nb = Neighbours::new(1.0, 0.0);
    nb.rebuild(&pos);
    assert_eq!(within(&nb, 0, 1.0), vec![1]);
}

#[test]
fn neighbour_counts_on_the_lattice() {
    let pos = jittered(15, 15, 0.0, 1);
    let mut nb = Neighbours::new(4.0, 0.0);
    nb.rebuild(&pos);
    let centre = 7 * 15 + 7;
    for (re, count) in [(2.1, 12), (3.1, 28), (4.0, 44)] {
        assert_eq!(within(&nb, centre, re).len(), count, "re={re}");
    }
}

/// The two-pass twin of [`Neighbours::rebuild`]: a count pass, then a fill pass, then the
/// radius lists filtered from the full list.
fn two_pass_lists(
    pos: &[Vec2],
    cutoff: Real,
    radii: &[Real],
) -> (Vec<u32>, Vec<u32>, Vec<Vec<Vec<u32>>>) {
    let mut grid = CellGrid::default();
    grid.build(pos, cutoff);
    let cut2 = cutoff * cutoff;
    let mut offsets = vec![0u32];
    let mut jn = Vec::new();
    for (i, &pi) in pos.iter().enumerate() {
        let mut count = 0;
        grid.for_each_candidate(&pi, |j, _| {
            if j as usize != i && (pos[j as usize] - pi).norm_squared() < cut2 {
                count += 1;
            }
        });
        grid.for_each_candidate(&pi, |j, _| {
            if j as usize != i && (pos[j as usize] - pi).norm_squared() < cut2 {
                jn.push(j);
            }
        });
        offsets.push(jn.len() as u32);
        assert_eq!(offsets[i + 1] - offsets[i], count);
    }
    let per_radius = radii
        .iter()
        .map(|&re| {
            (0..pos.len())
                .map(|i| {
                    jn[offsets[i] as usize..offsets[i + 1] as usize]
                        .iter()
                        .copied()
                        .filter(|&j| (pos[j as usize] - pos[i]).norm() < re)
                        .collect()
                })
                .collect()
        })
        .collect();
    (offsets, jn, per_radius)
}

#[test]
fn one_pass_rebuild_equals_the_two_pass_twin_across_blocks() {
    // More particles than one block, so chunks of several blocks are appended.
    let pos = jittered(90, 60, 0.5, 13);
    assert!(pos.len() > BLOCK + CHUNK);
    let radii = [3.1, 2.1];
    let mut nb = Neighbours::new(3.1, 0.3);
    for re in radii {
        nb.index_radius(re);
    }
    nb.update(&pos);
    let (offsets, jn, per_radius) = two_pass_lists(&pos, 3.4, &radii);
    assert_eq!(nb.offsets, offsets);
    assert_eq!(nb.j, jn);
    for (re, lists) in radii.iter().zip(&per_radius) {
        let p = nb.pairs_within(*re);
        for (i, want) in lists.iter().enumerate() {
            let mut got = Vec::new();
            p.for_each(i, |j, _, _| got.push(j as u32));
            assert_eq!(&got, want, "re {re} particle {i}");
            // The list holds the pairs within re + skin (at the build positions).
            let listed = jn[offsets[i] as usize..offsets[i + 1] as usize]
                .iter()
                .filter(|&&j| (pos[j as usize] - pos[i]).norm() < re + 0.3)
                .count();
            assert_eq!(p.bound(i), listed);
        }
    }
    // A refresh at positions moved by less than skin / 2 (at most 0.089 here) visits the
    // pairs within the radius at the new positions from the same lists.
    let moved: Vec<Vec2> = pos.iter().map(|p| Vec2::new(p.x * 1.001, p.y)).collect();
    nb.refresh(&moved);
    assert_eq!(nb.j, jn, "a refresh keeps the full list");
    let p = nb.pairs_within(2.1);
    for i in (0..moved.len()).step_by(97) {
        let mut got = Vec::new();
        p.for_each(i, |j, _, _| got.push(j as u32));
        let want: Vec<u32> = jn[offsets[i] as usize..offsets[i + 1] as usize]
            .iter()
            .copied()
            .filter(|&j| (moved[j as usize] - moved[i]).norm() < 2.1)
            .collect();
        assert_eq!(got, want, "refreshed particle {i}");
    }
}

#[test]
fn complete_within_bounds_the_displacement_since_the_build() {
    // cutoff 3.1 + 0.3 = 3.4: the list holds every pair within r = 1.5 while no particle has
    // moved 0.95 or more since the build; the brute-force twin confirms it just below, and a
    // particle moved 0.96 makes the check fail (the list may then miss a pair).
    let pos = jittered(12, 12, 0.3, 4);
    let mut nb = Neighbours::new(3.1, 0.3);
    nb.rebuild(&pos);
    let mut moved = pos.clone();
    for (k, p) in moved.iter_mut().enumerate() {
        let a = k as Real * 0.7;
        *p += Vec2::new(a.cos(), a.sin()) * 0.94;
    }
    assert!(nb.complete_within(&moved, 1.5));
    for i in 0..moved.len() {
        let listed: Vec<usize> = nb.j[nb.range(i)].iter().map(|&j| j as usize).collect();
        for j in 0..moved.len() {
            if j != i && (moved[j] - moved[i]).norm() < 1.5 {
                assert!(listed.contains(&j), "pair ({i}, {j}) within 1.5 is listed");
            }
        }
    }
    moved[5] = pos[5] + Vec2::new(0.96, 0.0);
    assert!(!nb.complete_within(&moved, 1.5));
    assert!(
        !nb.complete_within(&moved[1..], 1.5),
        "another particle count"
    );
    assert!(!nb.complete_within(&pos, 3.5), "a radius beyond the cutoff");
}
