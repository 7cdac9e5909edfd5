//! A 5-point finite-difference Poisson problem on the unit square with a manufactured exact
//! solution: the first real distributed solve of the code, and the floor that a pressure
//! Poisson solve of the same size can reach (the benchmarks' limit proxy).
//!
//! Problem: `-lap u = -f` on (0, L)^2 with `u` given on the boundary, on a grid of `n` cells per
//! side (`h = L/n`), unknowns at the `(n-1)^2` interior nodes, the 5-point stencil
//! `(4 u_ij - u_{i-1,j} - u_{i+1,j} - u_{i,j-1} - u_{i,j+1}) / h^2 = -f_ij`. Manufactured
//! solutions ([`ManufacturedSolution`]):
//! - `quadratic`, `u = x^2 + y^2`, `f = 4`: the stencil is exact for polynomials of degree 3 in
//!   each variable, so the discrete solution equals `u` at the nodes and any error is the linear
//!   solver's (or the distribution's, if a row were wrong);
//! - `sin-sin`, `u = sin(pi x/L) sin(pi y/L)`, `f = -2 (pi/L)^2 u`: the error is the stencil's
//!   truncation error, `O(h^2)` (`max |e| ~ (pi h)^2 / 12 * max|u|` for small h).
//!
//! Rows are split over ranks in contiguous blocks, node `(i, j)` (1-based interior indices) is
//! row `(j - 1) (n - 1) + (i - 1)`; the matrix is symmetric positive definite, so the solver
//! defaults are CG with BoomerAMG.

use crate::case::{GridPoissonGeometry, ManufacturedSolution};
use crate::petsc::{self, DistMatrix, DistVector, Index, MatrixRows, SolveReport, Solver};
use crate::timing::PhaseTimes;
use mpi::topology::SimpleCommunicator;
use mpi::traits::*;
use serde::Serialize;

/// The exact solution `u(x, y)` on a square of side `side`.
pub fn exact_solution(solution: ManufacturedSolution, side: f64, x: f64, y: f64) -> f64 {
    match solution {
        ManufacturedSolution::Quadratic => x * x + y * y,
        ManufacturedSolution::SinSin => {
            let k = std::f64::consts::PI / side;
            (k * x).sin() * (k * y).sin()
        }
    }
}

/// Its Laplacian `f = lap u`.
fn laplacian_of_exact(solution: ManufacturedSolution, side: f64, x: f64, y: f64) -> f64 {
    match solution {
        ManufacturedSolution::Quadratic => 4.0,
        ManufacturedSolution::SinSin => {
            let k = std::f64::consts::PI / side;
            -2.0 * k * k * exact_solution(solution, side, x, y)
        }
    }
}

/// What a grid-Poisson solve found.
#[derive(Clone, Debug, Serialize)]
pub struct GridPoissonResult {
    pub cells_per_side: usize,
    pub unknowns: usize,
    /// max |u_h - u| over all nodes (all ranks).
    pub max_error: f64,
    /// root mean square of u_h - u over all nodes.
    pub rms_error: f64,
    pub solve: SolveReport,
}

/// The contiguous block `start..end` of `total` rows owned by `rank` of `size`.
pub fn block_range(total: usize, rank: usize, size: usize) -> (usize, usize) {
    (total * rank / size, total * (rank + 1) / size)
}

/// Assembles and solves the problem on `comm` with the solver `solver` (already configured
/// from the options), timing `assembly` and `solve` into `phases`.
pub fn solve(
    comm: &SimpleCommunicator,
    geometry: &GridPoissonGeometry,
    solver: &mut Solver,
    phases: &mut PhaseTimes,
) -> petsc::Result<GridPoissonResult> {
    let n = geometry.cells as usize;
    let m = n - 1; // interior nodes per side
    let unknowns = m * m;
    let h = geometry.spacing();
    let (solution_kind, side) = (geometry.solution, geometry.side);
    let exact =
        |i: usize, j: usize| exact_solution(solution_kind, side, i as f64 * h, j as f64 * h);
    let (start, end) = block_range(unknowns, comm.rank() as usize, comm.size() as usize);
    let node_of_row = |row: usize| (row % m + 1, row / m + 1);
    let row_of_node = |i: usize, j: usize| (j - 1) * m + (i - 1);
    let stencil = |i: usize, j: usize| [(i, j - 1), (i - 1, j), (i, j), (i + 1, j), (i, j + 1)];
    let is_interior = |i: usize, j: usize| i >= 1 && i <= m && j >= 1 && j <= m;

    let assembled = phases.time("assembly", || -> petsc::Result<_> {
        let mut rhs_values = vec![0.0; end - start];
        let mut rows = MatrixRows::new(start, end - start, 5 * (end - start));
        let (mut columns, mut values): (Vec<Index>, Vec<f64>) = (Vec::new(), Vec::new());
        let inverse_h2 = 1.0 / (h * h);
        for row in start..end {
            let (i, j) = node_of_row(row);
            columns.clear();
            values.clear();
            let mut rhs = -laplacian_of_exact(solution_kind, side, i as f64 * h, j as f64 * h);
            // the 5-point stencil in increasing column order, the row itself in the middle
            for (a, b) in stencil(i, j) {
                if (a, b) == (i, j) {
                    columns.push(row as Index);
                    values.push(4.0 * inverse_h2);
                } else if is_interior(a, b) {
                    columns.push(row_of_node(a, b) as Index);
                    values.push(-inverse_h2);
                } else {
                    rhs += inverse_h2 * exact(a, b);
                }
            }
            rows.push_row(row, &columns, &values);
            rhs_values[row - start] = rhs;
        }
        let matrix = DistMatrix::from_rows(comm, rows)?;
        let mut rhs = DistVector::new(comm, end - start)?;
        rhs.set_local(&rhs_values)?;
        Ok((matrix, rhs))
    })?;
    let (matrix, rhs) = assembled;
    let mut solution = DistVector::new(comm, end - start)?;
    let report = phases.time("solve", || -> petsc::Result<SolveReport> {
        solver.set_operator(&matrix)?;
        solver.solve(&rhs, &mut solution)
    })?;

    let values = solution.to_local_vec()?;
    let (mut local_max, mut local_sum_sq) = (0.0f64, 0.0f64);
    for (offset, value) in values.iter().enumerate() {
        let (i, j) = node_of_row(start + offset);
        let error = value - exact(i, j);
        local_max = local_max.max(error.abs());
        local_sum_sq += error * error;
    }
    let mut max_error = 0.0;
    let mut sum_sq = 0.0;
    comm.all_reduce_into(
        &local_max,
        &mut max_error,
        mpi::collective::SystemOperation::max(),
    );
    comm.all_reduce_into(
        &local_sum_sq,
        &mut sum_sq,
        mpi::collective::SystemOperation::sum(),
    );
    Ok(GridPoissonResult {
        cells_per_side: n,
        unknowns,
        max_error,
        rms_error: (sum_sq / unknowns as f64).sqrt(),
        solve: report,
    })
}

#[cfg(test)]
mod tests {
    use super::block_range;

    #[test]
    fn blocks_cover_all_rows_once() {
        for size in 1..6 {
            let mut next = 0;
            for rank in 0..size {
                let (start, end) = block_range(103, rank, size);
                assert_eq!(start, next);
                next = end;
            }
            assert_eq!(next, 103);
        }
    }
}
