//! Unit tests of the bisection tree ([`super::bisection`]).

use super::bisection::*;
use crate::particles::{Vector, DIM};

/// The nodes of an `nx` x `ny` lattice of spacing 1.
fn lattice(nx: usize, ny: usize) -> Vec<Vector> {
    (0..nx * ny)
        .map(|k| Vector::new((k % nx) as f64, (k / nx) as f64))
        .collect()
}

fn counts(tree: &Bisection, points: &[Vector]) -> Vec<usize> {
    let mut counts = vec![0; tree.ranks()];
    for p in points {
        counts[tree.owner(p)] += 1;
    }
    counts
}

/// Balanced with a band of 1.5 lattice spacings.
fn balanced(points: &[Vector], ranks: usize, rule: AxisRule) -> Bisection {
    Bisection::balanced(points, &vec![1; points.len()], ranks, rule, 1.5)
}

#[test]
fn a_square_on_four_ranks_is_cut_both_ways() {
    let points = lattice(20, 20);
    let tree = balanced(&points, 4, AxisRule::Bisection);
    assert_eq!(counts(&tree, &points), [100; 4]);
    let axes: Vec<&str> = tree.report().iter().map(|s| s.axis).collect();
    assert_eq!(axes, ["x", "y", "y"]);
    // 2 x 2 boxes: the corner ranks meet at (10, 10)
    assert_eq!(tree.owner(&Vector::new(9.0, 9.0)), 0);
    assert_eq!(tree.owner(&Vector::new(9.0, 10.0)), 1);
    assert_eq!(tree.owner(&Vector::new(10.0, 9.0)), 2);
    assert_eq!(tree.owner(&Vector::new(10.0, 10.0)), 3);
    // slabs instead: four columns of 5
    let slabs = balanced(&points, 4, AxisRule::Slabs);
    assert_eq!(counts(&slabs, &points), [100; 4]);
    assert!(slabs.report().iter().all(|s| s.axis == "x"));
    assert_eq!(slabs.owner(&Vector::new(14.0, 0.0)), 2);
}

#[test]
fn a_long_tank_is_cut_across_its_length_first() {
    let points = lattice(60, 20);
    let tree = balanced(&points, 4, AxisRule::Bisection);
    assert_eq!(counts(&tree, &points), [300; 4]);
    assert!(tree.report().iter().all(|s| s.axis == "x"), "{tree:?}");
    assert_eq!(tree, balanced(&points, 4, AxisRule::Slabs));
    // 8 ranks: the slabs of 15 x 20 are then cut along y
    let eight = balanced(&points, 8, AxisRule::Bisection);
    assert_eq!(counts(&eight, &points), [150; 8]);
    let axes: Vec<&str> = eight.report().iter().map(|s| s.axis).collect();
    assert_eq!(axes, ["x", "x", "y", "y", "x", "y", "y"]);
}

/// A dam break's start: a column of water 20 wide and 60 high on a wall row 200 long.
/// The wall stretches the extent along x even with a tenth of the weight trimmed at
/// either end (x from 2 to 59, y from -1 to 52: 57 against 53), but the cut across x at the median
/// (x = 11) has the column's whole height within the band, 3 columns of 61, and the one
/// across y (y = 25: the wall row and 25 rows below it) 3 rows of 20, less than half as
/// many, and balances exactly: bisection cuts along y.
#[test]
fn a_column_beside_a_long_wall_is_cut_across_its_height() {
    let mut points: Vec<Vector> = lattice(20, 60);
    points.extend((0..200).map(|i| Vector::new(i as f64, -1.0)));
    let tree = balanced(&points, 2, AxisRule::Bisection);
    assert_eq!(
        tree.report(),
        [SplitReport {
            axis: "y",
            at: 25.0
        }]
    );
    assert_eq!(counts(&tree, &points), [700, 700]);
    let slabs = balanced(&points, 2, AxisRule::Slabs);
    assert_eq!(
        slabs.report(),
        [SplitReport {
            axis: "x",
            at: 11.0
        }]
    );
}

/// A jet's start: a plate 3 rows thick and 200 long, and far above it (y = 100) an
/// inflow 20 wide. The piece holding the plate's left half and the inflow extends
/// farther in y, but its cut across y would run along the plate: across x it is.
#[test]
fn a_thin_plate_is_cut_across_its_length() {
    let mut points: Vec<Vector> = lattice(200, 3);
    points.extend(lattice(20, 4).iter().map(|p| p + Vector::new(90.0, 100.0)));
    let tree = balanced(&points, 4, AxisRule::Bisection);
    assert!(tree.report().iter().all(|s| s.axis == "x"), "{tree:?}");
}

#[test]
fn two_ranks_cut_at_the_median_of_x() {
    let points = lattice(7, 3);
    let tree = balanced(&points, 2, AxisRule::Bisection);
    // 21 points, target 10.5: the tie column x = 3 (3 points, 9..12) goes right
    assert_eq!(tree.report(), [SplitReport { axis: "x", at: 3.0 }]);
}

#[test]
fn odd_rank_counts_and_every_point_one_owner() {
    let points = lattice(30, 30);
    for ranks in 1..=7 {
        let tree = balanced(&points, ranks, AxisRule::Bisection);
        let c = counts(&tree, &points);
        let (lo, hi) = (c.iter().min().unwrap(), c.iter().max().unwrap());
        assert!(hi - lo <= 30, "{ranks} ranks: {c:?}");
        for p in &points {
            let r = tree.owner(p);
            let (a, b) = tree.rank_box(r);
            assert!((0..DIM).all(|k| a[k] <= p[k] && p[k] < b[k]), "{p} in {r}");
        }
    }
    assert_eq!(tree_owner_of_nan(), 0);
}

fn tree_owner_of_nan() -> usize {
    let tree = balanced(&lattice(8, 8), 4, AxisRule::Bisection);
    tree.owner(&Vector::new(f64::NAN, f64::NAN))
}

#[test]
fn all_on_first_and_empty_boxes() {
    let tree = Bisection::all_on_first(3);
    assert_eq!(tree.owner(&Vector::new(1e300, -1e300)), 0);
    let mut near = Vec::new();
    tree.ranks_near(&Vector::new(0.0, 0.0), 1e300, &mut near);
    assert_eq!(near, [0], "empty boxes reach nothing");
    // more ranks than distinct positions: one rank owns them all, the others nothing, and
    // no rank gets a halo copy (the ranks that own nothing are sent none)
    let points = vec![Vector::new(1.0, 1.0); 5];
    let crowded = balanced(&points, 4, AxisRule::Bisection);
    let (owned, halo) = crowded.census(&points, 1.0);
    assert_eq!(owned.iter().filter(|&&n| n == 5).count(), 1, "{owned:?}");
    assert_eq!(halo, [0; 4]);
}

/// A heavy column at one end of the longest axis: 70 points at x = 0 and 30 at x = 100, on
/// 3 ranks, with a halo band (50) that every cut's particles lie within, so that the
/// crossing counts cannot tell the axes apart. Across x no cut gets near a third on the
/// first rank (0 or 70 of 100), so the longest extent must give way to y, whose 21 rows
/// (y = 0 .. 20 within each column) split evenly: no rank may be left empty.
#[test]
fn the_longest_axis_gives_way_to_one_that_balances() {
    let mut points: Vec<Vector> = (0..70).map(|k| Vector::new(0.0, (k % 21) as f64)).collect();
    points.extend((0..30).map(|k| Vector::new(100.0, (k % 21) as f64)));
    let tree = Bisection::balanced(&points, &[1; 100], 3, AxisRule::Bisection, 50.0);
    let c = counts(&tree, &points);
    assert!(c.iter().all(|&n| n >= 20), "{c:?} ({:?})", tree.report());
}

/// Positions that are not finite take no part in the cuts (a run stops on them before its
/// next balance): the cuts are those of the finite points alone. With 150 NaN points beside
/// 100 finite ones the median would otherwise fall among the NaNs (sorted last) and the cut
/// be NaN, which no point is on either side of, and which gives its node no halo.
#[test]
fn non_finite_points_leave_the_cuts_alone() {
    let points = lattice(10, 10);
    let mut with_nan = points.clone();
    with_nan.extend((0..150).map(|k| Vector::new(f64::NAN, k as f64)));
    with_nan.push(Vector::new(f64::INFINITY, f64::NEG_INFINITY));
    let tree = balanced(&with_nan, 4, AxisRule::Bisection);
    assert_eq!(tree, balanced(&points, 4, AxisRule::Bisection));
    assert!(tree.report().iter().all(|s| s.at.is_finite()));
}

#[test]
fn halo_ranks_are_exactly_the_boxes_within_reach() {
    let points = lattice(40, 40);
    let tree = balanced(&points, 6, AxisRule::Bisection);
    let mut near = Vec::new();
    for (k, p) in points.iter().enumerate().step_by(7) {
        let width = 1.0 + (k % 5) as f64;
        tree.ranks_near(p, width, &mut near);
        // by brute force: a rank is near if one of its lattice points is within width,
        // or (off the lattice) its box is
        let brute: Vec<usize> = (0..6).filter(|&r| tree.box_reaches(r, p, width)).collect();
        assert_eq!(near, brute, "{p} width {width}");
        assert!(near.contains(&tree.owner(p)));
        for q in &points {
            if (q - p).norm() <= width {
                assert!(near.contains(&tree.owner(q)), "{q} near {p} missed");
            }
        }
    }
}

#[test]
fn a_corner_beyond_reach_is_left_out() {
    let points = lattice(20, 20);
    let tree = balanced(&points, 4, AxisRule::Bisection);
    let mut near = Vec::new();
    // 0.8 off both cuts: within 1 of ranks 1 and 2 on one axis each, but 1.13 from the
    // corner of rank 3
    tree.ranks_near(&Vector::new(9.2, 9.2), 1.0, &mut near);
    assert_eq!(near, [0, 1, 2]);
    tree.ranks_near(&Vector::new(9.2, 9.2), 1.2, &mut near);
    assert_eq!(near, [0, 1, 2, 3]);
}

/// The §4.5 lattice of L/D = 100 (101 x 101 nodes, spacing 1 here) on 4 ranks, halo width
/// 2.4: the counts tests/distribution.rs derives by hand and reads from a run.
#[test]
fn census_of_the_diffusion_lattice() {
    let points = lattice(101, 101);
    let tree = Bisection::balanced(&points, &vec![1; points.len()], 4, AxisRule::Bisection, 2.4);
    let (owned, halo) = tree.census(&points, 2.4);
    assert_eq!(owned, [2500, 2550, 2550, 2601]);
    assert_eq!(halo, [308, 258, 258, 207]);
    let slabs = Bisection::balanced(&points, &vec![1; points.len()], 4, AxisRule::Slabs, 2.4);
    assert_eq!(slabs.census(&points, 2.4).1.iter().max(), Some(&505));
}

#[test]
fn encode_and_decode() {
    let tree = balanced(&lattice(30, 20), 5, AxisRule::Bisection);
    let numbers = tree.encode();
    assert_eq!(Bisection::decode(5, &numbers), Some(tree));
    assert_eq!(Bisection::decode(4, &numbers), None);
    let mut bad = numbers.clone();
    bad[0] = 2.0;
    assert_eq!(Bisection::decode(5, &bad), None);
    bad[0] = 0.0;
    bad[1] = f64::NAN;
    assert_eq!(Bisection::decode(5, &bad), None);
    assert_eq!(Bisection::decode(1, &[]), Some(Bisection::all_on_first(1)));
}

/// A jet's column, 10 wide and 60 high, falling (v = -1) onto a plate, 60 long and 2 thick,
/// at rest, the column's foot at the plate's middle. At rest the two are cut across y (the
/// column's height: the longest trimmed extent, and a cut through 3 rows of 10 against 3
/// columns of the column across x); falling, that cut has all the normal flux and the cut
/// across x none, so x is taken. And the square of the first test keeps its x cut at rest
/// and flowing along y, not flowing along x.
#[test]
fn a_cut_with_the_flow_through_it_gives_way_to_one_without() {
    let column: Vec<Vector> = lattice(10, 60)
        .iter()
        .map(|p| p + Vector::new(25.0, 2.0))
        .collect();
    let points: Vec<Vector> = lattice(60, 2).into_iter().chain(column).collect();
    let falling: Vec<Vector> = (0..points.len())
        .map(|k| Vector::new(0.0, if k < 120 { 0.0 } else { -1.0 }))
        .collect();
    let weights = vec![1; points.len()];
    let cut = |velocities: &[Vector]| {
        let tree =
            Bisection::balanced_in_flow(&points, velocities, &weights, 2, AxisRule::Bisection, 1.5);
        tree.report()[0].axis
    };
    assert_eq!(cut(&[]), "y");
    assert_eq!(cut(&falling), "x");
    let square = lattice(20, 20);
    let along = |u: Vector| {
        let velocities = vec![u; square.len()];
        let weights = vec![1; square.len()];
        let tree = Bisection::balanced_in_flow(
            &square,
            &velocities,
            &weights,
            2,
            AxisRule::Bisection,
            1.5,
        );
        tree.report()[0].axis
    };
    assert_eq!(along(Vector::zeros()), "x");
    assert_eq!(along(Vector::new(0.0, 1.0)), "x");
    assert_eq!(along(Vector::new(1.0, 0.0)), "y");
}

/// Velocities all zero give the tree of no velocities, bit for bit (the tree before the flow
/// rule); NaN velocities (a blowing-up run) leave the pick of extent and crossing alone.
#[test]
fn a_flow_at_rest_or_of_nan_leaves_the_cuts_alone() {
    let points = lattice(30, 12);
    let weights = vec![1; points.len()];
    let tree = |velocities: &[Vector], ranks: usize| {
        Bisection::balanced_in_flow(
            &points,
            velocities,
            &weights,
            ranks,
            AxisRule::Bisection,
            1.5,
        )
        .encode()
    };
    let (rest, nan) = (
        vec![Vector::zeros(); points.len()],
        vec![Vector::new(f64::NAN, f64::NAN); points.len()],
    );
    for ranks in [2, 3, 4, 7] {
        let without = tree(&[], ranks);
        assert_eq!(tree(&rest, ranks), without, "{ranks} ranks at rest");
        assert_eq!(tree(&nan, ranks), without, "{ranks} ranks, NaN velocities");
    }
}
