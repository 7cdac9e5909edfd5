//! Weighted quantiles of particle coordinates: the arithmetic behind the decomposition's
//! cuts (no MPI), unit-tested here.
//!
//! On a lattice whole columns (or rows) of particles share one coordinate, and a cut can only
//! go between two distinct values; a cut takes the side of its tie group that leaves the
//! weight on its left closer to the target ([`TieGroups::split`]).

/// A sample of the sorted values `sorted` of at most about `max_len` entries, each with the
/// number of values it stands for: all of them (weight 1) when there are no more than
/// `max_len`, otherwise every k-th value with weight k (the last one takes the remainder).
/// The quantiles of the sample (in the order `sorted` is sorted by) are then exact to within
/// k values per rank.
pub fn regular_sample<T: Copy>(sorted: &[T], max_len: usize) -> (Vec<T>, Vec<u64>) {
    let n = sorted.len();
    let stride = n.div_ceil(max_len.max(1)).max(1);
    let mut values = Vec::with_capacity(n / stride + 1);
    let mut weights = Vec::with_capacity(n / stride + 1);
    let mut start = 0;
    while start < n {
        let end = (start + stride).min(n);
        values.push(sorted[start]);
        weights.push((end - start) as u64);
        start = end;
    }
    (values, weights)
}

/// The tie groups of equal values of a weighted sample, ascending: what the cuts and the
/// extents along one axis are read from (the sample sorted once).
pub struct TieGroups {
    /// (value, weight before the group, weight through it).
    groups: Vec<(f64, u64, u64)>,
    total: u64,
}

impl TieGroups {
    /// The groups of `(values, weights)` (any order; every value finite).
    pub fn of(values: &[f64], weights: &[u64]) -> TieGroups {
        let mut order: Vec<usize> = (0..values.len()).collect();
        order.sort_by(|&a, &b| values[a].total_cmp(&values[b]));
        let mut groups: Vec<(f64, u64, u64)> = Vec::new();
        let mut total = 0u64;
        for &i in &order {
            let before = total;
            total += weights[i];
            match groups.last_mut() {
                Some(group) if group.0 == values[i] => group.2 = total,
                _ => groups.push((values[i], before, total)),
            }
        }
        TieGroups { groups, total }
    }

    /// The total weight.
    pub fn total(&self) -> u64 {
        self.total
    }

    /// The index of the group that holds the `target`-th unit of weight.
    fn holding(&self, target: f64) -> usize {
        self.groups
            .partition_point(|group| (group.2 as f64) < target)
    }

    /// The cut that leaves about `target` of the weight on its left (values below the cut),
    /// as well as ties allow: the group holding the `target`-th unit goes right (the cut at
    /// its value) or left (the cut at the next distinct value), whichever leaves the weight
    /// left of the cut closer to `target`. Past the last value (or with no weight at all) the
    /// cut is +inf: everything goes left.
    pub fn split(&self, target: f64) -> f64 {
        if self.total == 0 {
            return f64::INFINITY;
        }
        let g = self.holding(target);
        let Some(&(value, before, through)) = self.groups.get(g) else {
            return f64::INFINITY;
        };
        let next = self
            .groups
            .get(g + 1)
            .map_or(f64::INFINITY, |group| group.0);
        if target - before as f64 <= through as f64 - target {
            value
        } else {
            next
        }
    }

    /// The range between the quantiles `trim` and `1 - trim` (the value of the group holding
    /// each): the extent with a fraction `trim` of the weight left out at either end, so
    /// that a few values far out do not stretch it. 0 without weight.
    pub fn trimmed_extent(&self, trim: f64) -> f64 {
        let quantile = |fraction: f64| {
            let g = self.holding(fraction * self.total as f64);
            self.groups
                .get(g.min(self.groups.len().saturating_sub(1)))
                .map(|group| group.0)
        };
        match (quantile(trim), quantile(1.0 - trim)) {
            (Some(lo), Some(hi)) if self.total > 0 && hi > lo => hi - lo,
            _ => 0.0,
        }
    }
}

/// max/mean of the per-rank counts (1 when there is nothing to balance).
pub fn imbalance(counts: &[usize]) -> f64 {
    let total: usize = counts.iter().sum();
    if total == 0 || counts.is_empty() {
        return 1.0;
    }
    let max = counts.iter().copied().max().unwrap_or(0);
    max as f64 * counts.len() as f64 / total as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The cut that splits `values` (weight 1 each) into `parts` equal parts, `k` on the left.
    fn cut(values: &[f64], k: usize, parts: usize) -> f64 {
        let target = k as f64 * values.len() as f64 / parts as f64;
        TieGroups::of(values, &vec![1; values.len()]).split(target)
    }

    #[test]
    fn cuts_balance_distinct_values() {
        let values: Vec<f64> = (0..100).map(|i| i as f64).collect();
        let cuts: Vec<f64> = (1..4).map(|k| cut(&values, k, 4)).collect();
        assert_eq!(cuts, [25.0, 50.0, 75.0]);
    }

    #[test]
    fn cuts_respect_columns() {
        // 3 columns of 10 equal x, split in 2: the middle column goes to one side
        let values: Vec<f64> = (0..30).map(|i| (i / 10) as f64).collect();
        let at = cut(&values, 1, 2);
        let left = values.iter().filter(|&&x| x < at).count();
        assert!(left == 10 || left == 20, "left {left}");
    }

    #[test]
    fn ties_and_no_weight() {
        // one tie group goes to one side whole
        let at = cut(&[3.0, 3.0], 1, 2);
        assert!(at == 3.0 || at == f64::INFINITY, "{at}");
        assert_eq!(TieGroups::of(&[], &[]).split(0.0), f64::INFINITY);
        assert_eq!(TieGroups::of(&[1.0], &[0]).split(0.0), f64::INFINITY);
        // weights count: the heavy value holds the median
        assert_eq!(TieGroups::of(&[1.0, 2.0, 3.0], &[1, 10, 1]).split(6.0), 2.0);
    }

    #[test]
    fn trimmed_extents() {
        // 0..=99, a tenth off either end: from 9 (the 10th unit) to 89 (the 90th)
        let values: Vec<f64> = (0..100).map(f64::from).collect();
        assert_eq!(TieGroups::of(&values, &[1; 100]).trimmed_extent(0.1), 80.0);
        assert_eq!(TieGroups::of(&values, &[1; 100]).trimmed_extent(0.0), 99.0);
        // two far values of little weight do not stretch it
        assert_eq!(
            TieGroups::of(&[-1e3, 0.0, 1.0, 1e3], &[1, 50, 50, 1]).trimmed_extent(0.1),
            1.0
        );
        assert_eq!(TieGroups::of(&[5.0, 5.0], &[1, 1]).trimmed_extent(0.1), 0.0);
        assert_eq!(TieGroups::of(&[], &[]).trimmed_extent(0.1), 0.0);
    }

    #[test]
    fn sample_weights_sum_to_the_count() {
        let sorted: Vec<f64> = (0..1001).map(f64::from).collect();
        let (values, weights) = regular_sample(&sorted, 100);
        assert!(values.len() <= 101);
        assert_eq!(weights.iter().sum::<u64>(), 1001);
        let (all, ones) = regular_sample(&sorted[..50], 100);
        assert_eq!(all.len(), 50);
        assert!(ones.iter().all(|&w| w == 1));
    }

    #[test]
    fn imbalance_of_counts() {
        assert_eq!(imbalance(&[10, 0]), 2.0);
        assert_eq!(imbalance(&[5, 5]), 1.0);
        assert_eq!(imbalance(&[0, 0]), 1.0);
    }
}
