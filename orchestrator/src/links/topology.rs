//! The fixed graphs a scenario can name. Every builder returns an
//! undirected graph (both directions of each link) unless it says
//! otherwise; robot ids are `0..n`.

use protocol::{AgentId, Vec2};

use super::LinkSet;

/// `i <-> i+1` and `n-1 <-> 0`: each robot has two neighbours, as in the
/// dissertation's section 3.3.5. Two robots get one link, one robot none.
pub fn ring(n: usize) -> LinkSet {
    let mut l = line(n);
    if n >= 3 {
        l.add_undirected(id(n - 1), 0);
    }
    l
}

/// `i <-> i+1`: a path, the graph of largest diameter.
pub fn line(n: usize) -> LinkSet {
    let mut l = LinkSet::new(n);
    for i in 1..n {
        l.add_undirected(id(i - 1), id(i));
    }
    l
}

/// Every robot linked to `hub` and to no one else.
///
/// # Panics
/// If `hub` is not one of the `n` robots (the config refuses that first).
pub fn star(n: usize, hub: AgentId) -> LinkSet {
    assert!(usize::from(hub) < n, "star hub {hub} outside robots 0..{n}");
    let mut l = LinkSet::new(n);
    for i in (0..n).map(id).filter(|&i| i != hub) {
        l.add_undirected(hub, i);
    }
    l
}

/// Every robot linked to every other one.
pub fn complete(n: usize) -> LinkSet {
    let mut l = LinkSet::new(n);
    for a in 0..n {
        for b in a + 1..n {
            l.add_undirected(id(a), id(b));
        }
    }
    l
}

/// Robots laid out row by row, `cols` to a row (the last row may be
/// short), each linked to its left/right and up/down neighbours.
///
/// # Panics
/// If `cols` is 0.
pub fn grid(n: usize, cols: usize) -> LinkSet {
    assert!(cols >= 1, "a grid needs at least one column");
    let mut l = LinkSet::new(n);
    for i in 0..n {
        if (i + 1) % cols != 0 && i + 1 < n {
            l.add_undirected(id(i), id(i + 1));
        }
        if i + cols < n {
            l.add_undirected(id(i), id(i + cols));
        }
    }
    l
}

/// Robots strictly closer than `radius` to each other are linked (a disc
/// communication range); `positions[i]` is robot `i`'s.
pub fn random_geometric(radius: f64, positions: &[Vec2]) -> LinkSet {
    let n = positions.len();
    let mut l = LinkSet::new(n);
    for a in 0..n {
        for b in a + 1..n {
            if positions[a].dist(positions[b]) < radius {
                l.add_undirected(id(a), id(b));
            }
        }
    }
    l
}

/// The listed links: each `[a, b]` is `a -> b` if `directed`, else both
/// directions.
///
/// # Panics
/// If a link names a robot outside `0..n` or links a robot to itself (the
/// config refuses both first).
pub fn explicit(n: usize, links: &[[AgentId; 2]], directed: bool) -> LinkSet {
    let mut l = LinkSet::new(n);
    for &[a, b] in links {
        if directed {
            l.add(a, b);
        } else {
            l.add_undirected(a, b);
        }
    }
    l
}

/// Builders take `n` as a count; `LinkSet::new` has already checked that
/// every index below it fits an agent id.
fn id(i: usize) -> AgentId {
    AgentId::try_from(i).expect("robot index fits an agent id")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn degrees(l: &LinkSet) -> Vec<usize> {
        (0..l.n()).map(|i| l.out_neighbours(id(i)).len()).collect()
    }

    /// The largest hop distance over all pairs, `None` if some pair is
    /// unreachable.
    fn diameter(l: &LinkSet) -> Option<u32> {
        (0..l.n()).flat_map(|i| l.hop_distances(id(i))).try_fold(0, |m, d| d.map(|d| m.max(d)))
    }

    #[test]
    fn ring_of_six() {
        let l = ring(6);
        assert_eq!(degrees(&l), vec![2; 6]);
        assert!(l.is_symmetric());
        assert_eq!(l.len(), 12);
        assert_eq!(l.out_neighbours(0), vec![1, 5]);
        assert_eq!(l.hop_distances(0), vec![Some(0), Some(1), Some(2), Some(3), Some(2), Some(1)]);
        assert_eq!(diameter(&l), Some(3));
        assert!(l.is_strongly_connected());
    }

    #[test]
    fn small_rings() {
        assert!(ring(0).is_empty());
        assert!(ring(1).is_empty());
        assert_eq!(ring(2).edges(), vec![(0, 1), (1, 0)]);
        assert_eq!(degrees(&ring(3)), vec![2; 3]);
    }

    #[test]
    fn line_of_five() {
        let l = line(5);
        assert_eq!(degrees(&l), vec![1, 2, 2, 2, 1]);
        assert!(l.is_symmetric());
        assert_eq!(l.hop_distances(0), (0..5).map(Some).collect::<Vec<_>>());
        assert_eq!(diameter(&l), Some(4));
    }

    #[test]
    fn star_around_two() {
        let l = star(5, 2);
        assert_eq!(degrees(&l), vec![1, 1, 4, 1, 1]);
        assert!(l.is_symmetric());
        assert_eq!(l.hop_distances(0), vec![Some(0), Some(2), Some(1), Some(2), Some(2)]);
        assert_eq!(diameter(&l), Some(2));
        assert!(star(1, 0).is_empty());
    }

    #[test]
    #[should_panic(expected = "star hub")]
    fn star_hub_out_of_range() {
        star(3, 3);
    }

    #[test]
    fn complete_of_five() {
        let l = complete(5);
        assert_eq!(degrees(&l), vec![4; 5]);
        assert_eq!(l.len(), 20);
        assert_eq!(diameter(&l), Some(1));
    }

    #[test]
    fn grid_three_columns() {
        // 0 1 2
        // 3 4 5
        // 6 7
        let l = grid(8, 3);
        assert!(l.is_symmetric());
        assert_eq!(degrees(&l), vec![2, 3, 2, 3, 4, 2, 2, 2]);
        assert_eq!(l.out_neighbours(4), vec![1, 3, 5, 7]);
        assert!(!l.is_up(2, 3), "no wrap-around between rows");
        assert_eq!(l.hop_distances(0)[7], Some(3));
        assert_eq!(diameter(&l), Some(4));
        // One column is a line, a full row is a line too.
        assert_eq!(grid(4, 1), line(4));
        assert_eq!(grid(4, 4), line(4));
    }

    #[test]
    fn random_geometric_uses_strict_radius() {
        let p = [Vec2::new(0.0, 0.0), Vec2::new(3.0, 4.0), Vec2::new(10.0, 0.0)];
        // |p0 p1| = 5, |p1 p2| = sqrt(65) ~ 8.06, |p0 p2| = 10.
        assert!(random_geometric(5.0, &p).is_empty(), "distance 5 is not closer than 5");
        assert_eq!(random_geometric(5.1, &p).edges(), vec![(0, 1), (1, 0)]);
        let l = random_geometric(9.0, &p);
        assert_eq!(degrees(&l), vec![1, 2, 1]);
        assert!(l.is_symmetric());
        assert_eq!(random_geometric(100.0, &p), complete(3));
    }

    #[test]
    fn explicit_links() {
        let l = explicit(4, &[[0, 1], [1, 2]], false);
        assert_eq!(l.edges(), vec![(0, 1), (1, 0), (1, 2), (2, 1)]);
        assert_eq!(l.hop_distances(0), vec![Some(0), Some(1), Some(2), None]);
        assert!(!l.is_strongly_connected());
        let d = explicit(3, &[[0, 1], [1, 2], [2, 0]], true);
        assert_eq!(d.edges(), vec![(0, 1), (1, 2), (2, 0)]);
        assert!(!d.is_symmetric());
        assert!(d.is_strongly_connected());
        assert_eq!(d.hop_distances(1), vec![Some(2), Some(0), Some(1)]);
    }

    proptest::proptest! {
        /// Undirected builders give symmetric graphs whose hop distances
        /// are symmetric too, and connected ones whenever they should be.
        #[test]
        fn undirected_builders_are_symmetric(n in 0usize..40, cols in 1usize..8) {
            for l in [ring(n), line(n), complete(n), grid(n, cols)] {
                proptest::prop_assert!(l.is_symmetric());
                proptest::prop_assert!(l.is_strongly_connected());
                for a in 0..n {
                    let da = l.hop_distances(id(a));
                    for (b, d) in da.iter().enumerate() {
                        proptest::prop_assert_eq!(*d, l.hop_distances(id(b))[a]);
                    }
                }
            }
        }
    }
}
