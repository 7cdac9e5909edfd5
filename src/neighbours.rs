//! Cell-list neighbour search, O(N), and a reusable CSR neighbour list.
//!
//! For each target particle `i` (the first `n_targets` particles, normally the owned ones) the
//! list holds every `j != i` of the whole store (owned + halo) with `0 < |r_j - r_i| <= re`,
//! sorted by index so that sums over neighbours are reproducible bit for bit.
//!
//! The distance test is `d.norm_squared()` with `d = r_j - r_i`, compared as
//! `0 < |d|^2 <= re^2`: coincident particles (`|d| = 0`) are excluded, a particle at exactly
//! `re` is included. Any brute-force check must use the same expression to agree on ties.
//!
//! Choices:
//! - Cell size `h = re (1 + 1e-9) + 8 eps max|x|`: a hair above `re`, so that rounding in the cell
//!   index can never push a neighbour at distance `<= re` out of the 3^DIM stencil.
//! - If the bounding box is sparse (more than `4 N + 64` cells), `h` is doubled until it is not.
//!   The 3^DIM stencil stays correct for any `h >= re`; this only bounds memory for stray
//!   particles far away.
//! - Buffers (cell heads, sorted particles, CSR arrays) are kept between calls, so a search
//!   repeated every step allocates only when the particle count or the grid grows.

use crate::particles::{Vector, DIM};

/// Compressed (CSR) neighbour list: the neighbours of target `i` are
/// `indices[offsets[i]..offsets[i + 1]]`, in increasing order.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct NeighbourList {
    offsets: Vec<usize>,
    indices: Vec<u32>,
}

impl NeighbourList {
    /// An empty list.
    pub fn new() -> Self {
        Self::default()
    }

    /// Number of target particles the list was built for.
    pub fn n_targets(&self) -> usize {
        self.offsets.len().saturating_sub(1)
    }

    /// Neighbours of target `i`, sorted by index.
    #[inline]
    pub fn of(&self, i: usize) -> &[u32] {
        &self.indices[self.offsets[i]..self.offsets[i + 1]]
    }

    /// Total number of (directed) pairs.
    pub fn n_pairs(&self) -> usize {
        self.indices.len()
    }

    /// CSR offsets, `n_targets() + 1` entries.
    pub fn offsets(&self) -> &[usize] {
        &self.offsets
    }

    /// CSR column indices.
    pub fn indices(&self) -> &[u32] {
        &self.indices
    }

    fn clear(&mut self) {
        self.offsets.clear();
        self.indices.clear();
    }
}

/// A particle position that is NaN or infinite (the simulation has blown up).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct NonFinitePosition {
    pub index: usize,
}

impl std::fmt::Display for NonFinitePosition {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "particle {} has a non-finite position", self.index)
    }
}

impl std::error::Error for NonFinitePosition {}

/// Reusable cell-list search for a fixed support radius.
#[derive(Clone, Debug)]
pub struct NeighbourSearch {
    re: f64,
    origin: Vector,
    cell_size: f64,
    cells_per_dim: [usize; DIM],
    /// `cell_start[c]..cell_start[c + 1]` indexes `sorted` for the particles in cell `c`.
    cell_start: Vec<usize>,
    /// Particle indices sorted by cell (stable: increasing index within a cell).
    sorted: Vec<u32>,
    cell_of: Vec<usize>,
}

impl NeighbourSearch {
    /// A search for neighbours within `re` (the kernel's support radius).
    pub fn new(re: f64) -> Self {
        assert!(
            re.is_finite() && re > 0.0,
            "support radius must be positive"
        );
        Self {
            re,
            origin: Vector::zeros(),
            cell_size: re,
            cells_per_dim: [1; DIM],
            cell_start: Vec::new(),
            sorted: Vec::new(),
            cell_of: Vec::new(),
        }
    }

    /// Support radius of the search.
    pub fn re(&self) -> f64 {
        self.re
    }

    /// Builds `list` for targets `0..n_targets` against all `positions`.
    pub fn build(
        &mut self,
        positions: &[Vector],
        n_targets: usize,
        list: &mut NeighbourList,
    ) -> Result<(), NonFinitePosition> {
        // r2 > 0 excludes i itself and coincident copies
        self.collect(positions, n_targets, list, |_, r2| r2 > 0.0)
    }

    /// Fills `list` with, for each target `i`, the `j` of the 3^DIM cells around it with
    /// `|r_j - r_i|^2 <= re^2` for which `keep(j, |r_j - r_i|^2)` holds, sorted by index.
    fn collect(
        &mut self,
        positions: &[Vector],
        n_targets: usize,
        list: &mut NeighbourList,
        keep: impl Fn(usize, f64) -> bool,
    ) -> Result<(), NonFinitePosition> {
        assert!(n_targets <= positions.len());
        assert!(
            positions.len() <= u32::MAX as usize,
            "neighbour indices are u32"
        );
        list.clear();
        self.bin(positions)?;
        let re2 = self.re * self.re;
        list.offsets.push(0);
        for i in 0..n_targets {
            let start = list.indices.len();
            let xi = positions[i];
            let home = self.cell_coords(&xi);
            for_each_stencil_cell(&home, &self.cells_per_dim, |cell| {
                let members = &self.sorted[self.cell_start[cell]..self.cell_start[cell + 1]];
                for &j in members {
                    let d = positions[j as usize] - xi;
                    let r2 = d.norm_squared();
                    if r2 <= re2 && keep(j as usize, r2) && j as usize != i {
                        list.indices.push(j);
                    }
                }
            });
            list.indices[start..].sort_unstable();
            list.offsets.push(list.indices.len());
        }
        Ok(())
    }

    /// Sets up the grid and sorts the particles into cells (counting sort).
    fn bin(&mut self, positions: &[Vector]) -> Result<(), NonFinitePosition> {
        let mut lo = Vector::repeat(f64::INFINITY);
        let mut hi = Vector::repeat(f64::NEG_INFINITY);
        for (index, x) in positions.iter().enumerate() {
            if !x.iter().all(|c| c.is_finite()) {
                return Err(NonFinitePosition { index });
            }
            lo = lo.inf(x);
            hi = hi.sup(x);
        }
        if positions.is_empty() {
            lo = Vector::zeros();
            hi = Vector::zeros();
        }
        let max_abs = lo.abs().max().max(hi.abs().max());
        let mut h = self.re * (1.0 + 1e-9) + 8.0 * f64::EPSILON * max_abs;
        let cell_budget = 4.0 * positions.len() as f64 + 64.0;
        let count_cells = |h: f64| -> f64 {
            (0..DIM)
                .map(|d| ((hi[d] - lo[d]) / h).floor() + 1.0)
                .product()
        };
        while count_cells(h) > cell_budget {
            h *= 2.0;
        }
        self.origin = lo;
        self.cell_size = h;
        for d in 0..DIM {
            self.cells_per_dim[d] = ((hi[d] - lo[d]) / h).floor() as usize + 1;
        }
        let n_cells: usize = self.cells_per_dim.iter().product();

        self.cell_start.clear();
        self.cell_start.resize(n_cells + 1, 0);
        self.cell_of.clear();
        for x in positions {
            let cell = self.linear_index(&self.cell_coords(x));
            self.cell_of.push(cell);
            self.cell_start[cell + 1] += 1;
        }
        for c in 0..n_cells {
            self.cell_start[c + 1] += self.cell_start[c];
        }
        self.sorted.clear();
        self.sorted.resize(positions.len(), 0);
        // fill using cell_start as a cursor, then shift back
        for (j, &cell) in self.cell_of.iter().enumerate() {
            let slot = self.cell_start[cell];
            self.sorted[slot] = j as u32;
            self.cell_start[cell] += 1;
        }
        for c in (1..=n_cells).rev() {
            self.cell_start[c] = self.cell_start[c - 1];
        }
        self.cell_start[0] = 0;
        Ok(())
    }

    #[inline]
    fn cell_coords(&self, x: &Vector) -> [usize; DIM] {
        let mut c = [0; DIM];
        for d in 0..DIM {
            let k = ((x[d] - self.origin[d]) / self.cell_size).floor();
            c[d] = (k.max(0.0) as usize).min(self.cells_per_dim[d] - 1);
        }
        c
    }

    #[inline]
    fn linear_index(&self, c: &[usize; DIM]) -> usize {
        linear_index(c, &self.cells_per_dim)
    }
}

/// A Verlet list: the neighbour lists of successive particle configurations filtered out of
/// one candidate list, built with a cell-list search of radius `re + skin` and kept while no
/// particle has moved more than `skin / 2` since (and the store holds the same particles in
/// the same order, checked by `global_id`).
///
/// Why it is exact: with `delta_i` the displacement of particle i since the candidate build,
/// `|r_j - r_i| <= re` implies `|r0_j - r0_i| <= re + |delta_i| + |delta_j| <= re + skin`, so
/// every pair within `re` now is a candidate. The filter applies the same test
/// (`0 < |r_j - r_i|^2 <= re^2`, the same expression) to candidates in increasing index
/// order, so the lists equal those of [`NeighbourSearch::build`] bit for bit. Candidates keep
/// coincident pairs (`|r0_j - r0_i| = 0`, `j != i`), which may separate later.
///
/// The margin `skin / 2` is shrunk by 1e-6 of itself and by `64 eps max|x|` for rounding.
#[derive(Clone, Debug)]
pub struct VerletNeighbours {
    re: f64,
    skin: f64,
    search: NeighbourSearch,
    candidates: NeighbourList,
    /// Positions and identifiers of the store when the candidates were built.
    reference_positions: Vec<Vector>,
    reference_ids: Vec<u64>,
    /// Number of candidate builds so far.
    rebuilds: usize,
}

impl VerletNeighbours {
    /// Neighbours within `re`, candidates within `re + skin`.
    pub fn new(re: f64, skin: f64) -> Self {
        assert!(
            skin.is_finite() && skin >= 0.0,
            "the Verlet skin must be finite and non-negative"
        );
        Self {
            re,
            skin,
            search: NeighbourSearch::new(re + skin),
            candidates: NeighbourList::new(),
            reference_positions: Vec::new(),
            reference_ids: Vec::new(),
            rebuilds: 0,
        }
    }

    /// Support radius of the lists.
    pub fn re(&self) -> f64 {
        self.re
    }

    /// How many times the candidates were searched for.
    pub fn rebuilds(&self) -> usize {
        self.rebuilds
    }

    /// Builds `list` (targets `0..n_targets` against all `positions`, within `re`), from the
    /// candidates if they still cover the configuration, else after searching them again.
    /// `ids[j]` identifies particle `j` over the run. Returns whether candidates were searched.
    pub fn build(
        &mut self,
        positions: &[Vector],
        ids: &[u64],
        n_targets: usize,
        list: &mut NeighbourList,
    ) -> Result<bool, NonFinitePosition> {
        assert_eq!(positions.len(), ids.len());
        let rebuilt = !self.covers(positions, ids, n_targets);
        if rebuilt {
            // coincident copies (r2 = 0, j != i) are candidates too: they may separate
            self.search
                .collect(positions, n_targets, &mut self.candidates, |_, _| true)?;
            self.reference_positions.clear();
            self.reference_positions.extend_from_slice(positions);
            self.reference_ids.clear();
            self.reference_ids.extend_from_slice(ids);
            self.rebuilds += 1;
        }
        let re2 = self.re * self.re;
        list.clear();
        list.offsets.push(0);
        for i in 0..n_targets {
            let xi = positions[i];
            for &j in self.candidates.of(i) {
                let d = positions[j as usize] - xi;
                let r2 = d.norm_squared();
                if r2 > 0.0 && r2 <= re2 {
                    list.indices.push(j);
                }
            }
            list.offsets.push(list.indices.len());
        }
        Ok(rebuilt)
    }

    /// Whether the candidates cover `positions`: same targets and store (by id, in order),
    /// every displacement at most the margin. False for non-finite positions.
    fn covers(&self, positions: &[Vector], ids: &[u64], n_targets: usize) -> bool {
        if self.candidates.n_targets() != n_targets || self.reference_ids != ids {
            return false;
        }
        let mut max_displacement2: f64 = 0.0;
        let mut max_abs: f64 = 0.0;
        for (x, x0) in positions.iter().zip(&self.reference_positions) {
            let d2 = (x - x0).norm_squared();
            if !d2.is_finite() {
                return false; // a search follows and reports the non-finite position
            }
            max_displacement2 = max_displacement2.max(d2);
            max_abs = max_abs.max(x.amax());
        }
        let margin = 0.5 * self.skin * (1.0 - 1e-6) - 64.0 * f64::EPSILON * max_abs;
        margin > 0.0 && max_displacement2 <= margin * margin
    }
}

#[inline]
fn linear_index(c: &[usize; DIM], dims: &[usize; DIM]) -> usize {
    let mut index = 0;
    for d in (0..DIM).rev() {
        index = index * dims[d] + c[d];
    }
    index
}

/// Calls `visit` for each existing cell of the 3^DIM block around `home`, in increasing
/// linear index order.
#[inline]
fn for_each_stencil_cell(home: &[usize; DIM], dims: &[usize; DIM], mut visit: impl FnMut(usize)) {
    let mut lo = [0; DIM];
    let mut hi = [0; DIM];
    for d in 0..DIM {
        lo[d] = home[d].saturating_sub(1);
        hi[d] = (home[d] + 1).min(dims[d] - 1);
    }
    let mut c = lo;
    loop {
        visit(linear_index(&c, dims));
        // odometer increment, fastest index first
        let mut d = 0;
        loop {
            if c[d] < hi[d] {
                c[d] += 1;
                break;
            }
            c[d] = lo[d];
            d += 1;
            if d == DIM {
                return;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn brute_force(positions: &[Vector], n_targets: usize, re: f64) -> Vec<Vec<u32>> {
        let re2 = re * re;
        (0..n_targets)
            .map(|i| {
                (0..positions.len())
                    .filter(|&j| {
                        let r2 = (positions[j] - positions[i]).norm_squared();
                        j != i && r2 > 0.0 && r2 <= re2
                    })
                    .map(|j| j as u32)
                    .collect()
            })
            .collect()
    }

    fn assert_matches_brute_force(
        search: &mut NeighbourSearch,
        list: &mut NeighbourList,
        positions: &[Vector],
        n_targets: usize,
    ) {
        search.build(positions, n_targets, list).unwrap();
        let expected = brute_force(positions, n_targets, search.re());
        assert_eq!(list.n_targets(), n_targets);
        for (i, want) in expected.iter().enumerate() {
            assert_eq!(list.of(i), want.as_slice(), "target {i}");
        }
    }

    #[test]
    fn random_clouds_match_brute_force() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let mut search = NeighbourSearch::new(0.12);
        let mut list = NeighbourList::new();
        for &n in &[0usize, 1, 2, 17, 300, 2000] {
            let positions: Vec<Vector> = (0..n)
                .map(|_| Vector::from_fn(|_, _| rng.random_range(-1.0..1.0)))
                .collect();
            assert_matches_brute_force(&mut search, &mut list, &positions, n);
            assert_matches_brute_force(&mut search, &mut list, &positions, n / 2);
        }
    }

    #[test]
    fn lattice_with_distances_equal_to_re_and_points_on_cell_borders() {
        // integer lattice, re = 2: many pairs at exactly re, every point on a cell border
        let mut positions: Vec<Vector> = crate::operators::clouds::cube_offsets(5)
            .map(|k| Vector::from_fn(|d, _| k[d] as f64))
            .collect();
        // coincident points and a duplicate far away
        let mut two_along_x = Vector::zeros();
        two_along_x[0] = 2.0;
        positions.push(Vector::zeros());
        positions.push(two_along_x);
        positions.push(Vector::repeat(40.0));
        positions.push(Vector::repeat(40.0));
        let mut search = NeighbourSearch::new(2.0);
        let mut list = NeighbourList::new();
        assert_matches_brute_force(&mut search, &mut list, &positions, positions.len());
        // interior lattice point: 12 lattice neighbours at r <= 2, plus the coincident copy
        // of (2, 0) at distance 2; the copy of (0, 0) itself is at r = 0 and excluded
        let origin = positions
            .iter()
            .position(|x| *x == Vector::zeros())
            .unwrap();
        if DIM == 2 {
            assert_eq!(list.of(origin).len(), 13);
        }
        let last = positions.len() - 1;
        assert!(list.of(last).is_empty());
    }

    #[test]
    fn sparse_bounding_box_and_scaled_coordinates() {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let mut positions: Vec<Vector> = (0..500)
            .map(|_| Vector::from_fn(|_, _| 1.0e4 + rng.random_range(0.0..0.5)))
            .collect();
        positions.push(Vector::repeat(-1.0e6)); // stray particle, huge bounding box
        let mut search = NeighbourSearch::new(0.03);
        let mut list = NeighbourList::new();
        assert_matches_brute_force(&mut search, &mut list, &positions, positions.len());
        assert!(search.cell_start.len() <= 4 * positions.len() + 66);
    }

    #[test]
    fn buffers_are_reused() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let positions: Vec<Vector> = (0..400)
            .map(|_| Vector::from_fn(|_, _| rng.random_range(0.0..1.0)))
            .collect();
        let mut search = NeighbourSearch::new(0.1);
        let mut list = NeighbourList::new();
        search.build(&positions, 400, &mut list).unwrap();
        let first = list.clone();
        let pointers = (list.indices().as_ptr(), list.offsets().as_ptr());
        let sorted_pointer = search.sorted.as_ptr();
        search.build(&positions, 400, &mut list).unwrap();
        assert_eq!(list, first);
        assert_eq!((list.indices().as_ptr(), list.offsets().as_ptr()), pointers);
        assert_eq!(search.sorted.as_ptr(), sorted_pointer);
    }

    #[test]
    fn verlet_lists_match_brute_force_as_particles_move() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let re = 0.1;
        let mut positions: Vec<Vector> = (0..600)
            .map(|_| Vector::from_fn(|_, _| rng.random_range(0.0..1.0)))
            .collect();
        // a coincident pair that separates: a candidate although at distance 0 when searched
        positions[1] = positions[0];
        let mut ids: Vec<u64> = (0..600).collect();
        let mut verlet = VerletNeighbours::new(re, 0.05);
        let mut list = NeighbourList::new();
        let mut searched = 0;
        for step in 0..40 {
            if step == 20 {
                ids.swap(3, 4); // another store order: the candidates no longer apply
            }
            searched += usize::from(verlet.build(&positions, &ids, 500, &mut list).unwrap());
            let expected = brute_force(&positions, 500, re);
            for (i, want) in expected.iter().enumerate() {
                assert_eq!(list.of(i), want.as_slice(), "step {step}, target {i}");
            }
            for x in positions.iter_mut() {
                *x += Vector::from_fn(|_, _| rng.random_range(-0.003..0.003));
            }
            positions[1][0] += 0.001;
        }
        assert_eq!(searched, verlet.rebuilds());
        // 40 configurations, at most about 0.003 sqrt(DIM) per step against a margin of 0.025
        assert!((3..40).contains(&searched), "{searched} searches");
    }

    #[test]
    fn verlet_list_reports_a_non_finite_position() {
        let mut positions = vec![Vector::zeros(), Vector::repeat(0.5)];
        let mut verlet = VerletNeighbours::new(1.0, 0.5);
        let mut list = NeighbourList::new();
        assert!(verlet.build(&positions, &[0, 1], 2, &mut list).unwrap());
        assert_eq!(list.of(0), &[1]);
        positions[1][0] = f64::NAN;
        assert_eq!(
            verlet.build(&positions, &[0, 1], 2, &mut list),
            Err(NonFinitePosition { index: 1 })
        );
    }

    #[test]
    fn non_finite_position_is_reported() {
        let mut broken = Vector::zeros();
        broken[0] = f64::NAN;
        let positions = vec![Vector::zeros(), broken];
        let mut search = NeighbourSearch::new(1.0);
        let mut list = NeighbourList::new();
        assert_eq!(
            search.build(&positions, 2, &mut list),
            Err(NonFinitePosition { index: 1 })
        );
    }
}
