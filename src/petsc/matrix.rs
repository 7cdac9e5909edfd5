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

/// The rows a rank owns, `first_row..first_row + row_count` of the global matrix, pushed in
/// order, each with global column indices strictly increasing. Each row is split as it is
/// pushed into the diagonal block (columns in the owned range, stored as local indices) and
/// the off-diagonal block (the other columns, global indices): the arrays PETSc will use in
/// place, so the rows are held once. Made a [`DistMatrix`] by [`DistMatrix::from_rows`].
pub struct MatrixRows {
    first_row: Index,
    row_count: usize,
    diagonal: BlockArrays,
    off_diagonal: BlockArrays,
}

impl MatrixRows {
    /// No rows yet of the `row_count` rows from global row `first_row`, with room for
    /// `entries` entries in the diagonal block (the off-diagonal one, rows next to other
    /// ranks' only, grows as needed).
    pub fn new(first_row: usize, row_count: usize, entries: usize) -> Result<MatrixRows> {
        to_index(first_row + row_count)?;
        Ok(MatrixRows {
            first_row: to_index(first_row)?,
            row_count,
            diagonal: BlockArrays::with_capacity(row_count, entries),
            off_diagonal: BlockArrays::with_capacity(row_count, 0),
        })
    }

    /// Appends the next owned row: `values[k]` at global column `columns[k]`, the columns
    /// strictly increasing.
    pub fn push_row(&mut self, columns: &[Index], values: &[f64]) -> Result<()> {
        let row = self.first_row as usize + self.len();
        if self.len() == self.row_count {
            return Err(Error::Argument(format!(
                "global row {row}: more than the {} rows from {}",
                self.row_count, self.first_row
            )));
        }
        if columns.len() != values.len() {
            return Err(Error::Argument(format!(
                "global row {row}: {} columns but {} values",
                columns.len(),
                values.len()
            )));
        }
        if let Some(pair) = columns.windows(2).find(|pair| pair[0] >= pair[1]) {
            return Err(Error::Argument(format!(
                "global row {row}: columns not strictly increasing ({} then {})",
                pair[0], pair[1]
            )));
        }
        if let Some(&column) = columns.first().filter(|&&column| column < 0) {
            return Err(Error::Argument(format!(
                "global row {row}: negative column {column}"
            )));
        }
        let owned = self.first_row..self.first_row + self.row_count as Index;
        for (&column, &value) in columns.iter().zip(values) {
            if owned.contains(&column) {
                self.diagonal.columns.push(column - self.first_row);
                self.diagonal.values.push(value);
            } else {
                self.off_diagonal.columns.push(column);
                self.off_diagonal.values.push(value);
            }
        }
        self.diagonal.end_row()?;
        self.off_diagonal.end_row()
    }

    /// The number of rows pushed.
    pub fn len(&self) -> usize {
        self.diagonal.row_offsets.len() - 1
    }

    /// Whether no row has been pushed.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The number of entries pushed, over all rows.
    pub fn entry_count(&self) -> usize {
        self.diagonal.columns.len() + self.off_diagonal.columns.len()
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
    /// The square matrix whose rows owned by this rank are `rows`, every rank's rows its
    /// own contiguous range in rank order (a rank without rows may give any first row). Checks that the ranks' ranges tile the matrix and
    /// every off-diagonal column against the global size. Collective.
    pub fn from_rows<C>(comm: &C, rows: MatrixRows) -> Result<DistMatrix>
    where
        C: AsRaw<Raw = mpi::ffi::MPI_Comm> + Communicator + CommunicatorCollectives,
    {
        let local_rows = rows.len();
        if local_rows != rows.row_count {
            return Err(Error::Argument(format!(
                "{local_rows} rows pushed of the {} from global row {}",
                rows.row_count, rows.first_row
            )));
        }
        let mut counts = vec![0u64; comm.size() as usize];
        comm.all_gather_into(&(local_rows as u64), &mut counts[..]);
        let mut row_layout = Vec::with_capacity(counts.len() + 1);
        row_layout.push(0usize);
        for &count in &counts {
            row_layout.push(row_layout.last().copied().unwrap_or(0) + count as usize);
        }
        let row_start = row_layout[comm.rank() as usize];
        let global_rows = *row_layout.last().unwrap_or(&0);
        if local_rows > 0 && row_start != rows.first_row as usize {
            return Err(Error::Argument(format!(
                "rows from global row {} but the lower ranks own {row_start} rows",
                rows.first_row
            )));
        }
        let (m, global) = (to_index(local_rows)?, to_index(global_rows)?);
        if let Some(column) = rows.off_diagonal.columns.iter().find(|&&c| c >= global) {
            return Err(Error::Argument(format!(
                "column {column} outside the {global} columns"
            )));
        }
        let MatrixRows {
            diagonal,
            off_diagonal,
            ..
        } = rows;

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
    fn rows_are_split_into_the_owned_and_the_other_columns() {
        // rows 2..5 owned: columns 2, 3, 4 are the diagonal block's 0, 1, 2
        let mut rows = MatrixRows::new(2, 3, 8).unwrap();
        rows.push_row(&[0, 2, 4, 7], &[-1.0, 4.0, -2.0, -3.0])
            .unwrap();
        rows.push_row(&[], &[]).unwrap();
        rows.push_row(&[3, 9], &[3.5, 0.5]).unwrap();
        assert_eq!((rows.len(), rows.entry_count()), (3, 6));
        assert_eq!(rows.diagonal.row_offsets, [0, 2, 2, 3]);
        assert_eq!(rows.diagonal.columns, [0, 2, 1]);
        assert_eq!(rows.diagonal.values, [4.0, -2.0, 3.5]);
        assert_eq!(rows.off_diagonal.row_offsets, [0, 2, 2, 3]);
        assert_eq!(rows.off_diagonal.columns, [0, 7, 9]);
        assert_eq!(rows.off_diagonal.values, [-1.0, -3.0, 0.5]);
    }

    #[test]
    fn rows_refuse_bad_columns_mismatched_lengths_and_extra_rows() {
        let mut rows = MatrixRows::new(0, 1, 4).unwrap();
        let message = |result: Result<()>| result.unwrap_err().to_string();
        assert!(message(rows.push_row(&[3, 1], &[1.0, 2.0]))
            .contains("global row 0: columns not strictly increasing (3 then 1)"));
        assert!(message(rows.push_row(&[2, 2], &[1.0, 2.0])).contains("(2 then 2)"));
        assert!(message(rows.push_row(&[-1, 2], &[1.0, 2.0])).contains("negative column -1"));
        assert!(message(rows.push_row(&[0, 1], &[1.0])).contains("2 columns but 1 values"));
        assert!(rows.is_empty(), "a refused row is not kept");
        rows.push_row(&[0], &[1.0]).unwrap();
        assert!(message(rows.push_row(&[0], &[1.0])).contains("more than the 1 rows from 0"));
    }
}
