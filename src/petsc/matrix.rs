//! A distributed AIJ (compressed sparse row) matrix, built at once from its owned rows.
//!
//! The rows are handed to PETSc as compressed-row arrays that PETSc uses in place
//! (`MatCreateSeqAIJWithArrays` on one rank, `MatCreateMPIAIJWithSplitArrays` on more), not
//! inserted entry by entry with `MatSetValues`. On more than one rank `MatSetValues_MPIAIJ`
//! searches the insertion place of every entry (the `MAT_SORTED_FULL` row copy is SeqAIJ's
//! alone): on the §4.3 jet at d0 = 2.5 mm it took 3.3 ms per step and rank for 9 450 rows on 2
//! ranks against 1.2 ms for 18 900 rows on 1. The stored matrix is the same either way
//! (the same entries in the same order), so solves are unchanged bit for bit.
//!
//! PETSc does not copy or free arrays handed over this way, and objects other than the
//! matrix may hold its blocks (a block-Jacobi preconditioner keeps the diagonal block): each
//! block's arrays are therefore owned by a `PetscContainer` composed on that block, and freed
//! when PETSc destroys the block, not when the [`DistMatrix`] is dropped.

use super::{check, ffi, to_index, Error, Index, Result};
use mpi::traits::{AsRaw, Communicator, CommunicatorCollectives};
use std::os::raw::c_void;

/// The owned rows of a matrix in compressed-row form: global column indices, strictly
/// increasing within each row. Filled row by row, then made a [`DistMatrix`] by
/// [`DistMatrix::from_rows`].
#[derive(Debug, Clone)]
pub struct MatrixRows {
    /// Where each row starts in `columns` and `values`, then their length (`rows + 1`).
    row_offsets: Vec<usize>,
    columns: Vec<Index>,
    values: Vec<f64>,
}

impl Default for MatrixRows {
    fn default() -> Self {
        MatrixRows::with_capacity(0, 0)
    }
}

impl MatrixRows {
    /// No rows yet, with room for `rows` rows of `entries` entries in all.
    pub fn with_capacity(rows: usize, entries: usize) -> MatrixRows {
        let mut row_offsets = Vec::with_capacity(rows + 1);
        row_offsets.push(0);
        MatrixRows {
            row_offsets,
            columns: Vec::with_capacity(entries),
            values: Vec::with_capacity(entries),
        }
    }

    /// Appends the next owned row: `values[k]` at global column `columns[k]`, the columns
    /// strictly increasing.
    pub fn push_row(&mut self, columns: &[Index], values: &[f64]) -> Result<()> {
        let row = self.len();
        if columns.len() != values.len() {
            return Err(Error::Argument(format!(
                "row {row}: {} columns but {} values",
                columns.len(),
                values.len()
            )));
        }
        if let Some(pair) = columns.windows(2).find(|pair| pair[0] >= pair[1]) {
            return Err(Error::Argument(format!(
                "row {row}: columns not strictly increasing ({} then {})",
                pair[0], pair[1]
            )));
        }
        self.columns.extend_from_slice(columns);
        self.values.extend_from_slice(values);
        self.row_offsets.push(self.columns.len());
        Ok(())
    }

    /// The number of rows pushed.
    pub fn len(&self) -> usize {
        self.row_offsets.len() - 1
    }

    /// The number of entries pushed, over all rows.
    pub fn entry_count(&self) -> usize {
        self.columns.len()
    }

    /// Whether no row has been pushed.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The columns and values of row `row`.
    fn row(&self, row: usize) -> (&[Index], &[f64]) {
        let range = self.row_offsets[row]..self.row_offsets[row + 1];
        (&self.columns[range.clone()], &self.values[range])
    }
}

/// One block's compressed-row arrays as PETSc reads them (`PetscInt` offsets).
struct BlockArrays {
    row_offsets: Vec<Index>,
    columns: Vec<Index>,
    values: Vec<f64>,
}

impl BlockArrays {
    fn with_capacity(rows: usize, entries: usize) -> BlockArrays {
        let mut row_offsets = Vec::with_capacity(rows + 1);
        row_offsets.push(0);
        BlockArrays {
            row_offsets,
            columns: Vec::with_capacity(entries),
            values: Vec::with_capacity(entries),
        }
    }

    fn end_row(&mut self) -> Result<()> {
        self.row_offsets.push(to_index(self.columns.len())?);
        Ok(())
    }
}

/// A square distributed AIJ matrix. Each rank owns a contiguous block of global rows
/// (`row_start..row_start + local_rows`), in rank order.
pub struct DistMatrix {
    raw: ffi::Mat,
    row_start: usize,
    local_rows: usize,
    global_rows: usize,
    /// The first row of every rank, then the global row count (`size + 1` entries).
    row_layout: Vec<usize>,
}

impl DistMatrix {
    /// The square matrix whose rows owned by this rank are `rows` (every rank its own, in
    /// rank order: this rank's first row is the sum of the lower ranks' row counts). Checks
    /// every column against the global size. Collective.
    pub fn from_rows<C>(comm: &C, rows: &MatrixRows) -> Result<DistMatrix>
    where
        C: AsRaw<Raw = mpi::ffi::MPI_Comm> + Communicator + CommunicatorCollectives,
    {
        let local_rows = rows.len();
        let mut counts = vec![0u64; comm.size() as usize];
        comm.all_gather_into(&(local_rows as u64), &mut counts[..]);
        let mut row_layout = Vec::with_capacity(counts.len() + 1);
        row_layout.push(0usize);
        for &count in &counts {
            row_layout.push(row_layout.last().copied().unwrap_or(0) + count as usize);
        }
        let row_start = row_layout[comm.rank() as usize];
        let global_rows = *row_layout.last().unwrap_or(&0);
        let (m, global) = (to_index(local_rows)?, to_index(global_rows)?);
        let (start, end) = (to_index(row_start)?, to_index(row_start + local_rows)?);

        // Split each row at the owned columns: the diagonal block with local column indices,
        // the off-diagonal block with global ones; both stay in increasing order.
        let mut diagonal = BlockArrays::with_capacity(local_rows, rows.columns.len());
        let mut off_diagonal = BlockArrays::with_capacity(local_rows, 0);
        for row in 0..local_rows {
            let (columns, values) = rows.row(row);
            for (&column, &value) in columns.iter().zip(values) {
                if !(0..global).contains(&column) {
                    return Err(Error::Argument(format!(
                        "global row {}: column {column} outside the {global} columns",
                        row_start + row
                    )));
                }
                let block = if (start..end).contains(&column) {
                    diagonal.columns.push(column - start);
                    &mut diagonal
                } else {
                    off_diagonal.columns.push(column);
                    &mut off_diagonal
                };
                block.values.push(value);
            }
            diagonal.end_row()?;
            off_diagonal.end_row()?;
        }

        // Declared before the matrix: if a call below fails, the matrix is dropped (and
        // destroyed) first, and only then the arrays it points into.
        let mut diagonal = Box::new(diagonal);
        let mut off_diagonal = Box::new(off_diagonal);
        let mut raw: ffi::Mat = std::ptr::null_mut();
        let single = comm.size() == 1;
        // SAFETY: the arrays are valid compressed-row arrays of `m` rows (offsets from 0,
        // non-decreasing, ending at the entry count; diagonal columns in 0..m, off-diagonal
        // ones in 0..global and outside start..end), live on the heap (their Box may move,
        // the buffers do not), and outlive the matrix: they go to containers composed on its
        // blocks below, or are dropped after it.
        let created = unsafe {
            if single {
                check(
                    "MatCreateSeqAIJWithArrays",
                    ffi::MatCreateSeqAIJWithArrays(
                        comm.as_raw(),
                        m,
                        m,
                        diagonal.row_offsets.as_mut_ptr(),
                        diagonal.columns.as_mut_ptr(),
                        diagonal.values.as_mut_ptr(),
                        &mut raw,
                    ),
                )
            } else {
                check(
                    "MatCreateMPIAIJWithSplitArrays",
                    ffi::MatCreateMPIAIJWithSplitArrays(
                        comm.as_raw(),
                        m,
                        m,
                        global,
                        global,
                        diagonal.row_offsets.as_mut_ptr(),
                        diagonal.columns.as_mut_ptr(),
                        diagonal.values.as_mut_ptr(),
                        off_diagonal.row_offsets.as_mut_ptr(),
                        off_diagonal.columns.as_mut_ptr(),
                        off_diagonal.values.as_mut_ptr(),
                        &mut raw,
                    ),
                )
            }
        };
        if let Err(error) = created {
            // PETSc may have kept a half-built matrix pointing into the arrays: leak both
            // rather than free memory it might still reach (the run stops on this error).
            std::mem::forget(diagonal);
            std::mem::forget(off_diagonal);
            return Err(error);
        }
        let matrix = DistMatrix {
            raw,
            row_start,
            local_rows,
            global_rows,
            row_layout,
        };
        let (mut diagonal_block, mut off_diagonal_block) = (raw, std::ptr::null_mut());
        if !single {
            let mut column_map: *const Index = std::ptr::null();
            // SAFETY: valid MPIAIJ Mat; PETSc returns borrowed pointers to its blocks.
            check("MatMPIAIJGetSeqAIJ", unsafe {
                ffi::MatMPIAIJGetSeqAIJ(
                    raw,
                    &mut diagonal_block,
                    &mut off_diagonal_block,
                    &mut column_map,
                )
            })?;
        }
        hand_to_block(diagonal_block, c"chlmps-diagonal-arrays", diagonal)?;
        if single {
            drop(off_diagonal); // no off-diagonal block: nothing points into it
        } else {
            hand_to_block(
                off_diagonal_block,
                c"chlmps-off-diagonal-arrays",
                off_diagonal,
            )?;
        }
        matrix.check_layout(comm.size() as usize)?;
        Ok(matrix)
    }

    /// Checks that PETSc's row ownership is the layout the rows were split by.
    fn check_layout(&self, size: usize) -> Result<()> {
        let mut ranges: *const Index = std::ptr::null();
        // SAFETY: valid Mat; PETSc returns its own array of `size + 1` row starts, which
        // lives as long as the matrix and is read here at once.
        let petsc_layout: Vec<usize> = unsafe {
            check(
                "MatGetOwnershipRanges",
                ffi::MatGetOwnershipRanges(self.raw, &mut ranges),
            )?;
            std::slice::from_raw_parts(ranges, size + 1)
                .iter()
                .map(|&r| r as usize)
                .collect()
        };
        if petsc_layout != self.row_layout {
            return Err(Error::Argument(format!(
                "PETSc's row layout {petsc_layout:?} is not the rows' {:?}",
                self.row_layout
            )));
        }
        Ok(())
    }

    /// The first global row owned by this rank.
    pub fn row_start(&self) -> usize {
        self.row_start
    }

    /// The number of rows owned by this rank.
    pub fn local_rows(&self) -> usize {
        self.local_rows
    }

    /// The first row of every rank, then the global row count (the same on every rank).
    pub fn row_layout(&self) -> &[usize] {
        &self.row_layout
    }

    /// The number of rows of the whole matrix.
    pub fn global_rows(&self) -> usize {
        self.global_rows
    }

    pub(crate) fn raw(&self) -> ffi::Mat {
        self.raw
    }
}

/// Makes `arrays` owned by the PETSc matrix `block` (which points into them): a container
/// composed on the block under `name` frees them when PETSc destroys the block. If a call
/// fails the arrays are leaked, not freed, since the block still points into them (the run
/// stops on the error).
fn hand_to_block(block: ffi::Mat, name: &std::ffi::CStr, arrays: Box<BlockArrays>) -> Result<()> {
    let context = Box::into_raw(arrays).cast::<c_void>();
    let self_comm = mpi::topology::SimpleCommunicator::self_comm();
    let mut container: ffi::PetscContainer = std::ptr::null_mut();
    // SAFETY: `container` receives a new PetscContainer (one reference, ours), which is given
    // `context` and, with `free_block_arrays`, its ownership; composing it on the valid
    // `block` (a block of the matrix just created) takes a second reference, and ours is
    // dropped last, so the arrays live until PETSc destroys the block.
    unsafe {
        check(
            "PetscContainerCreate",
            ffi::PetscContainerCreate(self_comm.as_raw(), &mut container),
        )?;
        check(
            "PetscContainerSetPointer",
            ffi::PetscContainerSetPointer(container, context),
        )?;
        check(
            "PetscContainerSetUserDestroy",
            ffi::PetscContainerSetUserDestroy(container, Some(free_block_arrays)),
        )?;
        check(
            "PetscObjectCompose",
            ffi::PetscObjectCompose(
                block.cast::<ffi::_p_PetscObject>(),
                name.as_ptr(),
                container.cast::<ffi::_p_PetscObject>(),
            ),
        )?;
        check(
            "PetscContainerDestroy",
            ffi::PetscContainerDestroy(&mut container),
        )
    }
}

/// The container's destructor: frees the arrays of a destroyed block.
unsafe extern "C" fn free_block_arrays(context: *mut c_void) -> ffi::PetscErrorCode {
    // SAFETY: `context` is the `Box::into_raw` of a BlockArrays given to exactly one container
    // (`hand_to_block`), which calls this once, when PETSc no longer reaches the arrays.
    drop(unsafe { Box::from_raw(context.cast::<BlockArrays>()) });
    0
}

impl Drop for DistMatrix {
    fn drop(&mut self) {
        // SAFETY: `raw` is a Mat created in `from_rows` and released once, here (PETSc frees
        // it, and its blocks' arrays, when no other object holds a reference).
        unsafe {
            ffi::MatDestroy(&mut self.raw);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_keep_their_entries_and_offsets() {
        let mut rows = MatrixRows::default();
        rows.push_row(&[0, 2, 7], &[4.0, -1.0, -2.0]).unwrap();
        rows.push_row(&[], &[]).unwrap();
        rows.push_row(&[1], &[3.5]).unwrap();
        assert_eq!(rows.len(), 3);
        assert_eq!(rows.entry_count(), 4);
        assert_eq!(rows.row(0), (&[0, 2, 7][..], &[4.0, -1.0, -2.0][..]));
        assert_eq!(rows.row(1), (&[][..], &[][..]));
        assert_eq!(rows.row(2), (&[1][..], &[3.5][..]));
    }

    #[test]
    fn rows_refuse_unsorted_or_repeated_columns_and_mismatched_lengths() {
        let mut rows = MatrixRows::default();
        let unsorted = rows.push_row(&[3, 1], &[1.0, 2.0]).unwrap_err();
        assert!(unsorted
            .to_string()
            .contains("not strictly increasing (3 then 1)"));
        let repeated = rows.push_row(&[2, 2], &[1.0, 2.0]).unwrap_err();
        assert!(repeated.to_string().contains("(2 then 2)"));
        let lengths = rows.push_row(&[0, 1], &[1.0]).unwrap_err();
        assert!(lengths.to_string().contains("2 columns but 1 values"));
        assert!(rows.is_empty(), "a refused row is not kept");
    }
}
