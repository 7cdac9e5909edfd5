//! Recursive coordinate bisection: the geometry of the decomposition (no MPI), unit-tested
//! here.
//!
//! `P` ranks share the plane by a binary tree of axis-aligned cuts. A node holding the ranks
//! `first .. first + count` (`count >= 2`) cuts its region along one axis at `at`: points
//! whose coordinate is below `at` go to its first `count / 2` ranks, the others (`>= at`) to
//! the rest. So every point has exactly one owner (NaN never compares `>=`: it goes to the
//! first rank of every node, rank 0), each rank owns an axis-aligned box (outer sides at
//! infinity), and a box may be empty (a cut at +inf, when a node's particles fit on fewer
//! ranks). The tree's shape is fixed by `P`; its cuts are the state.
//!
//! Where the cuts go ([`Bisection::balanced`]): at the weighted quantile `(count / 2) / count`
//! of a sample of the node's particles ([`super::quantiles::TieGroups::split`], whole
//! lattice columns kept together), along the axis the [`AxisRule`] picks:
//! - [`AxisRule::Bisection`] (the default, `--decomposition bisection`): of the axes whose
//!   cut balances the node about as well as the best one does ([`BALANCE_SLACK`]), the one
//!   of the longest extent, as recursive coordinate bisection does, so that a long tank or a
//!   wide plate is cut across its long axis until its pieces are about square, then both
//!   ways, and a rank's halo shrinks like `sqrt(N / P)` instead of staying a full column of
//!   the domain. Two refinements for particles that are not spread evenly: the extent leaves
//!   out a tenth of the weight at either end ([`EXTENT_TRIM`]), so that the few wall
//!   particles of the dam break's tank beside its column of water do not make the column
//!   look wide; and another of those axes is taken instead when its cut has less than half
//!   as many particles within the halo width ([`CROSSING_PREFERENCE`]: the particles the cut
//!   puts in a halo), so that a jet's thin plate, which a piece holding the plate and the
//!   inflow far above it would cut lengthwise, is cut across. Where the particles move
//!   (their velocities given, [`Bisection::balanced_in_flow`]), the flow comes first: an
//!   axis whose cut has less than half the normal flux of the one those rules pick (the sum
//!   of |u . n| over the particles within the halo width, [`FLOW_PREFERENCE`]) is taken
//!   instead, so that particles do not migrate across a cut at every step (each migration
//!   makes both ranks search their neighbour candidates again). A developed jet on 2 ranks
//!   is then cut along the jet (x), not across its column (y), whose steps were measured
//!   6-13 % slower for its smaller halo (docs/decomposition.md). With every
//!   velocity zero nothing changes; at t = 0 only the jets' inflow and the elliptical drop
//!   move, and their cuts come out as before (the cuts by extent already follow the jet's
//!   column, and the drop's flow is symmetric about them). The comparison is relative: a
//!   residual velocity (a tank at rest keeps about 2 g dt) decides between two cuts as a
//!   real flow would, so a rebalance of a flow at rest may pick a larger halo without
//!   saving a migration (not seen in the cases shipped);
//! - [`AxisRule::Slabs`] (`--decomposition slabs`): always x, `P` slabs along x by recursive
//!   medians (on 2 ranks the cut of the slabs before bisection; on more, cuts within a
//!   lattice column of the global quantiles they used).
//!
//! On 2 ranks both cut along x at the median of the particles' x at t = 0 for every case file
//! in `cases/`; the dam break at finer resolutions (10^5 particles), whose column of water is
//! twice as high as wide, the bisection cuts across its height. Non-finite positions take no
//! part in placing the cuts (a run stops on one before its next balance).

use super::quantiles::TieGroups;
use crate::particles::{Vector, DIM};
use serde::Serialize;

/// How a node of the tree chooses the axis of its cut.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum AxisRule {
    /// Recursive coordinate bisection: each cut across the longest extent of its part, among
    /// the axes that balance it, or across one whose cut crosses far fewer particles, or one
    /// with far less flow across it.
    #[value(name = "bisection")]
    Bisection,
    /// Slabs along x: every cut across x, where it balances its part.
    #[value(name = "slabs")]
    Slabs,
}

/// The fraction of a node's weight left out at either end of its extent along an axis.
pub const EXTENT_TRIM: f64 = 0.1;
/// Another axis than the longest is taken when its cut has fewer than this fraction of the
/// longest's particles within the halo width of it.
pub const CROSSING_PREFERENCE: f64 = 0.5;
/// An axis takes part in the choice when its cut leaves the first part off target by no more
/// than the best axis's cut does plus this fraction of the node's weight (a lattice column of
/// the part may make a cut miss by up to half the column).
pub const BALANCE_SLACK: f64 = 0.05;
/// Another axis than the one picked by extent and crossing is taken when its cut has less
/// than this fraction of the picked one's normal flux (module docs).
pub const FLOW_PREFERENCE: f64 = 0.5;

impl AxisRule {
    /// The name `summary.json` gives the decomposition.
    pub fn describe(self) -> &'static str {
        match self {
            AxisRule::Bisection => "recursive coordinate bisection",
            AxisRule::Slabs => "slabs along x",
        }
    }
}

/// One cut of the tree: along `axis` (0 = x, 1 = y) at `at`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Split {
    pub axis: usize,
    pub at: f64,
}

/// A cut as `summary.json` shows it (an `at` of +inf, nothing beyond it, is `null`).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SplitReport {
    pub axis: &'static str,
    pub at: f64,
}

/// The decomposition of `ranks` ranks as a tree of cuts (see the module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct Bisection {
    ranks: usize,
    /// The `ranks - 1` cuts in pre-order: a node, then its first part's subtree, then its
    /// second part's. A node holding `count` ranks at index `k` has its first part at `k + 1`
    /// and its second at `k + count / 2`.
    splits: Vec<Split>,
    /// Each rank's box `[lo, hi)`, axis by axis.
    boxes: Vec<(Vector, Vector)>,
}

impl Bisection {
    /// Every particle on rank 0 (every cut along x at +inf): the state before the first
    /// balance.
    pub fn all_on_first(ranks: usize) -> Bisection {
        let split = Split {
            axis: 0,
            at: f64::INFINITY,
        };
        Bisection::from_splits(ranks, vec![split; ranks.saturating_sub(1)])
    }

    /// The cuts that balance the weighted `points` over `ranks` ranks, each node cutting
    /// along the axis `rule` picks, counting the particles within `band` (the halo width) of
    /// a cut as the ones it crosses. Every rank computes the same tree from the same sample.
    pub fn balanced(
        points: &[Vector],
        weights: &[u64],
        ranks: usize,
        rule: AxisRule,
        band: f64,
    ) -> Bisection {
        Bisection::balanced_in_flow(points, &[], weights, ranks, rule, band)
    }

    /// [`Bisection::balanced`] for points moving at `velocities` (one per point), whose
    /// normal flux across a cut weighs in the choice of its axis (module docs); empty
    /// `velocities`: at rest.
    pub fn balanced_in_flow(
        points: &[Vector],
        velocities: &[Vector],
        weights: &[u64],
        ranks: usize,
        rule: AxisRule,
        band: f64,
    ) -> Bisection {
        assert!(
            velocities.is_empty() || velocities.len() == points.len(),
            "one velocity per point"
        );
        let mut splits = Vec::with_capacity(ranks.saturating_sub(1));
        let members: Vec<usize> = (0..points.len())
            .filter(|&i| points[i].iter().all(|c| c.is_finite()))
            .collect();
        let node = Node {
            points,
            velocities,
            weights,
            rule,
            band,
        };
        node.split(members, ranks, &mut splits);
        Bisection::from_splits(ranks, splits)
    }

    fn from_splits(ranks: usize, splits: Vec<Split>) -> Bisection {
        let ranks = ranks.max(1);
        debug_assert_eq!(splits.len(), ranks - 1);
        let whole = (
            Vector::repeat(f64::NEG_INFINITY),
            Vector::repeat(f64::INFINITY),
        );
        let mut boxes = vec![whole; ranks];
        fill_boxes(&splits, 0, 0, ranks, whole, &mut boxes);
        Bisection {
            ranks,
            splits,
            boxes,
        }
    }

    /// The cuts as numbers, `axis, at` for each in pre-order (a checkpoint's record).
    pub fn encode(&self) -> Vec<f64> {
        self.splits
            .iter()
            .flat_map(|s| [s.axis as f64, s.at])
            .collect()
    }

    /// The tree of `ranks` ranks that [`Bisection::encode`] wrote, or `None` if `numbers`
    /// are not one (another rank count, an axis out of range, a NaN cut).
    pub fn decode(ranks: usize, numbers: &[f64]) -> Option<Bisection> {
        if ranks == 0 || numbers.len() != 2 * (ranks - 1) {
            return None;
        }
        let splits = numbers
            .chunks_exact(2)
            .map(|pair| {
                let axis = (0..DIM).find(|&a| a as f64 == pair[0])?;
                (!pair[1].is_nan()).then_some(Split { axis, at: pair[1] })
            })
            .collect::<Option<Vec<Split>>>()?;
        Some(Bisection::from_splits(ranks, splits))
    }

    /// Number of ranks.
    pub fn ranks(&self) -> usize {
        self.ranks
    }

    /// Rank `r`'s box `[lo, hi)`, axis by axis (outer sides at infinity).
    pub fn rank_box(&self, r: usize) -> (Vector, Vector) {
        self.boxes[r]
    }

    /// The cuts for `summary.json`, in pre-order.
    pub fn report(&self) -> Vec<SplitReport> {
        self.splits
            .iter()
            .map(|s| SplitReport {
                axis: ["x", "y", "z"][s.axis],
                at: s.at,
            })
            .collect()
    }

    /// The rank that owns a particle at `point`.
    pub fn owner(&self, point: &Vector) -> usize {
        let (mut first, mut count, mut node) = (0, self.ranks, 0);
        while count > 1 {
            let left = count / 2;
            let split = self.splits[node];
            if point[split.axis] >= split.at {
                node += left;
                first += left;
                count -= left;
            } else {
                node += 1;
                count = left;
            }
        }
        first
    }

    /// What each rank would own of `points`, and how many halo copies within `width` it
    /// would receive: the copies [`super::MpiDomain`] sends (every point to every other
    /// rank near it that owns a point), counted without a message (`chlmps check --ranks`).
    pub fn census(&self, points: &[Vector], width: f64) -> (Vec<usize>, Vec<usize>) {
        let owners: Vec<usize> = points.iter().map(|p| self.owner(p)).collect();
        let mut owned = vec![0; self.ranks];
        for &r in &owners {
            owned[r] += 1;
        }
        let mut halo = vec![0; self.ranks];
        let mut receivers = Vec::new();
        for (p, &owner) in points.iter().zip(&owners) {
            self.halo_ranks(p, owner, &owned, width, &mut receivers);
            for &r in &receivers {
                halo[r] += 1;
            }
        }
        (owned, halo)
    }

    /// The ranks (ascending) that receive a halo copy of `owner`'s particle at `point`: those
    /// near it ([`Bisection::ranks_near`]) but its owner, and only those that own particles
    /// (`owned[r] > 0`; a rank with none needs no neighbours). `out` is cleared first.
    pub fn halo_ranks(
        &self,
        point: &Vector,
        owner: usize,
        owned: &[usize],
        width: f64,
        out: &mut Vec<usize>,
    ) {
        self.ranks_near(point, width, out);
        out.retain(|&r| r != owner && owned[r] > 0);
    }

    /// The ranks (ascending) whose non-empty box holds a point within `width` of `point`:
    /// a particle there may be a neighbour of one of theirs and is sent to them as a halo
    /// copy. Any box within reach counts, not only the adjacent ones, so a box thinner than
    /// `width` still gets every copy it needs. `out` is cleared first.
    pub fn ranks_near(&self, point: &Vector, width: f64, out: &mut Vec<usize>) {
        out.clear();
        self.collect_near(0, 0, self.ranks, point, width, out);
    }

    fn collect_near(
        &self,
        node: usize,
        first: usize,
        count: usize,
        point: &Vector,
        width: f64,
        out: &mut Vec<usize>,
    ) {
        if count == 1 {
            if self.box_reaches(first, point, width) {
                out.push(first);
            }
            return;
        }
        let left = count / 2;
        let split = self.splits[node];
        let x = point[split.axis];
        if x - width <= split.at {
            self.collect_near(node + 1, first, left, point, width, out);
        }
        if x + width >= split.at {
            self.collect_near(node + left, first + left, count - left, point, width, out);
        }
    }

    /// Whether rank `r`'s box is non-empty and within `width` of `point`: within `width` on
    /// every axis (the slabs' test, written as they had it), and, where the point lies off the
    /// box on two axes or more, within `width` of its corner (Euclidean).
    pub(super) fn box_reaches(&self, r: usize, point: &Vector, width: f64) -> bool {
        let (lo, hi) = &self.boxes[r];
        let (mut off_axes, mut squared) = (0, 0.0);
        for a in 0..DIM {
            let inside = lo[a] < hi[a] && lo[a] <= point[a] + width && hi[a] >= point[a] - width;
            if !inside {
                return false;
            }
            let gap = (lo[a] - point[a]).max(point[a] - hi[a]);
            if gap > 0.0 {
                off_axes += 1;
                squared += gap * gap;
            }
        }
        off_axes < 2 || squared <= width * width
    }
}

/// What every node of the tree cuts from: the sample and the rule.
struct Node<'a> {
    points: &'a [Vector],
    /// Empty (at rest) or one per point.
    velocities: &'a [Vector],
    weights: &'a [u64],
    rule: AxisRule,
    band: f64,
}

impl Node<'_> {
    /// Appends the cut of the node holding `count` ranks and the sample's `members`, then
    /// those of its two parts (pre-order).
    fn split(&self, members: Vec<usize>, count: usize, splits: &mut Vec<Split>) {
        if count < 2 {
            return;
        }
        let left = count / 2;
        let axes = match self.rule {
            AxisRule::Slabs => 0..1,
            AxisRule::Bisection => 0..DIM,
        };
        let weights: Vec<u64> = members.iter().map(|&i| self.weights[i]).collect();
        let total: u64 = weights.iter().sum();
        let target = left as f64 * total as f64 / count as f64;
        let cuts: Vec<AxisCut> = axes
            .map(|axis| {
                let values: Vec<f64> = members.iter().map(|&i| self.points[i][axis]).collect();
                let groups = TieGroups::of(&values, &weights);
                let at = groups.split(target);
                let (mut upper, mut crossed, mut flux) = (0u64, 0u64, 0.0);
                for ((&v, &w), &i) in values.iter().zip(&weights).zip(&members) {
                    if v >= at {
                        upper += w;
                    }
                    if (v - at).abs() <= self.band {
                        crossed += w;
                        if let Some(u) = self.velocities.get(i) {
                            flux += w as f64 * u[axis].abs();
                        }
                    }
                }
                AxisCut {
                    split: Split { axis, at },
                    extent: groups.trimmed_extent(EXTENT_TRIM),
                    off_target: ((total - upper) as f64 - target).abs(),
                    crossed,
                    flux,
                }
            })
            .collect();
        let split = choose(&cuts, BALANCE_SLACK * total as f64);
        splits.push(split);
        // the owner's rule: `>= at` goes to the second part, anything else (NaN too) to the
        // first
        let (upper, lower): (Vec<usize>, Vec<usize>) = members
            .into_iter()
            .partition(|&i| self.points[i][split.axis] >= split.at);
        self.split(lower, left, splits);
        self.split(upper, count - left, splits);
    }
}

/// A node's balanced cut along one axis, and what it is chosen by.
struct AxisCut {
    split: Split,
    /// The node's trimmed extent along the axis.
    extent: f64,
    /// |weight left of the cut - target|.
    off_target: f64,
    /// The weight within the halo width of the cut.
    crossed: u64,
    /// The weighted sum of |u . n| within the halo width of the cut (0 at rest).
    flux: f64,
}

/// Of the cuts that balance within `slack` of the best one's `off_target`, the one across the
/// longest extent (the first on a tie), or the one that crosses the fewest particles if that
/// is fewer than [`CROSSING_PREFERENCE`] of the longest's; but the one of the least normal
/// flux if that is below [`FLOW_PREFERENCE`] of the pick's (module docs).
fn choose(cuts: &[AxisCut], slack: f64) -> Split {
    let best_balance = cuts
        .iter()
        .map(|c| c.off_target)
        .fold(f64::INFINITY, f64::min);
    let eligible: Vec<&AxisCut> = cuts
        .iter()
        .filter(|cut| cut.off_target <= best_balance + slack)
        .collect();
    let longest = eligible
        .iter()
        .copied()
        .reduce(|best, cut| if cut.extent > best.extent { cut } else { best })
        .expect("the best balanced cut is eligible");
    let pick = eligible
        .iter()
        .copied()
        .filter(|cut| (cut.crossed as f64) < CROSSING_PREFERENCE * longest.crossed as f64)
        .min_by_key(|cut| cut.crossed)
        .unwrap_or(longest);
    eligible
        .iter()
        .copied()
        .filter(|cut| cut.flux < FLOW_PREFERENCE * pick.flux)
        .min_by(|a, b| a.flux.total_cmp(&b.flux))
        .unwrap_or(pick)
        .split
}

/// Sets the boxes of the ranks `first .. first + count` of the node at `node` with region
/// `region` (a part's region is its parent's on the near side of the cut).
fn fill_boxes(
    splits: &[Split],
    node: usize,
    first: usize,
    count: usize,
    region: (Vector, Vector),
    boxes: &mut [(Vector, Vector)],
) {
    if count == 1 {
        boxes[first] = region;
        return;
    }
    let left = count / 2;
    let Split { axis, at } = splits[node];
    let (mut lower, mut upper) = (region, region);
    lower.1[axis] = region.1[axis].min(at);
    upper.0[axis] = region.0[axis].max(at);
    fill_boxes(splits, node + 1, first, left, lower, boxes);
    fill_boxes(
        splits,
        node + left,
        first + left,
        count - left,
        upper,
        boxes,
    );
}
