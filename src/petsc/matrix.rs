//! A distributed AIJ (compressed sparse row) matrix, made at once from its owned rows.
//!
//! The rows are handed to PETSc as compressed-row arrays that PETSc uses in place
//! (`MatCreateSeqAIJWithArrays` on one rank, `MatCreateMPIAIJWithSplitArrays` on more), not
//! inserted entry by entry (README "Benchmarks" and the jet's scaling: inserting cost five
//! times as much per row on 2 ranks as on 1). PETSc neither copies nor frees arrays handed
//! over this way, and rewrites the off-diagonal block's columns as local indices in place;
//! objects other than the matrix may hold its blocks (a block-Jacobi preconditioner keeps the
//! diagonal block). So each block's arrays are owned by a `PetscContainer` composed on that
//! block and freed when PETSc destroys the block, not when the [`DistMatrix`] is dropped.
//!
//! Every check on the rows is decided collectively in [`DistMatrix::from_rows`]: a rank that
//! refuses its rows makes every rank return an error, so that no rank is left waiting in a
//! collective call that its peers never reach.

use super::{check, ffi, to_index, Error, Index, Result};
use mpi::traits::{AsRaw, Communicator, CommunicatorCollectives};
use std::os::raw::c_void;

/// The rows a rank owns, `first_row..first_row + row_count` of the global matrix, pushed in
/// order, each with global column indices strictly increasing. Each row is split as it is
/// pushed into the diagonal block (columns in the owned range, stored as local indices) and
/// the off-diagonal block (the other columns, global indices): the arrays PETSc will use in
/// place, so the rows are held once. Made a [`DistMatrix`] by [`DistMatrix::from_rows`],
/// which also reports the first row refused here (on every rank).
pub struct MatrixRows {
    first_row: usize,
    row_count: usize,
    diagonal: BlockArrays,
    off_diagonal: BlockArrays,
    /// Why the first refused row was refused (later rows are then ignored).
    refusal: Option<String>,
}

impl MatrixRows {
    /// No rows yet of the `row_count` rows from global row `first_row`, with room for
    /// `diagonal_capacity` entries in the diagonal block (the off-diagonal one, rows next to
    /// other ranks' only, grows as needed).
    pub fn new(first_row: usize, row_count: usize, diagonal_capacity: usize) -> MatrixRows {
        let refusal = to_index(first_row + row_count)
            .err()
            .map(|error| format!("rows {first_row}..{}: {error}", first_row + row_count));
        MatrixRows {
            first_row,
            row_count,
            diagonal: BlockArrays::with_capacity(row_count, diagonal_capacity),
            off_diagonal: BlockArrays::with_capacity(row_count, 0),
            refusal,
        }
    }

    /// Appends global row `row`, which must be the next one: `values[k]` at global column
    /// `columns[k]`, the columns strictly increasing. A row that breaks this is refused
    /// (kept as the reason [`DistMatrix::from_rows`] gives), and so is every row after it.
    pub fn push_row(&mut self, row: usize, columns: &[Index], values: &[f64]) {
        if self.refusal.is_none() {
            self.refusal = self.split_row(row, columns, values).err();
        }
    }

    fn split_row(
        &mut self,
        row: usize,
        columns: &[Index],
        values: &[f64],
    ) -> std::result::Result<(), String> {
        let next = self.first_row + self.len();
        if self.len() == self.row_count {
            return Err(format!(
                "global row {row}: more than the {} rows from {}",
                self.row_count, self.first_row
            ));
        }
        if row != next {
            return Err(format!("global row {row} pushed where row {next} is next"));
        }
        if columns.len() != values.len() {
            return Err(format!(
                "global row {row}: {} columns but {} values",
                columns.len(),
                values.len()
            ));
        }
        if let Some(pair) = columns.windows(2).find(|pair| pair[0] >= pair[1]) {
            return Err(format!(
                "global row {row}: columns not strictly increasing ({} then {})",
                pair[0], pair[1]
            ));
        }
        if let Some(&column) = columns.first().filter(|&&column| column < 0) {
            return Err(format!("global row {row}: negative column {column}"));
        }
        if let Err(error) = to_index(self.entry_count() + columns.len()) {
            return Err(format!("global row {row}: {error}"));
        }
        // in range: checked by `new`
        let (first, end) = (
            self.first_row as Index,
            (self.first_row + self.row_count) as Index,
        );
        for (&column, &value) in columns.iter().zip(values) {
            if (first..end).contains(&column) {
                self.diagonal.columns.push(column - first);
                self.diagonal.values.push(value);
            } else {
                self.off_diagonal.columns.push(column);
                self.off_diagonal.values.push(value);
            }
        }
        self.diagonal.end_row();
        self.off_diagonal.end_row();
        Ok(())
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

    /// Closes a row. The entry count fits `PetscInt` (checked before the row was split).
    fn end_row(&mut self) {
        self.row_offsets.push(self.columns.len() as Index);
    }
}

/// A square distributed AIJ matrix. Each rank owns a contiguous block of global rows, in
/// rank order (`row_layout`).
pub struct DistMatrix {
    raw: ffi::Mat,
    /// The first row of every rank, then the global row count (`size + 1` entries).
    row_layout: Vec<usize>,
}

impl DistMatrix {
    /// The square matrix whose rows owned by this rank are `rows`, every rank's rows its
    /// own contiguous range in rank order (a rank without rows may give any first row).
    /// Collective, checks included: a refused row, a missing row, a range that does not
    /// follow the lower ranks' or a column past the global size on any rank is an error on
    /// every rank.
    pub fn from_rows<C>(comm: &C, rows: MatrixRows) -> Result<DistMatrix>
    where
        C: AsRaw<Raw = mpi::ffi::MPI_Comm> + Communicator + CommunicatorCollectives,
    {
        let local_rows = rows.len();
        let mut refusal = rows.refusal.clone();
        if refusal.is_none() && local_rows != rows.row_count {
            refusal = Some(format!(
                "{local_rows} rows pushed of the {} from global row {}",
                rows.row_count, rows.first_row
            ));
        }
        let column_end = rows
            .off_diagonal
            .columns
            .iter()
            .max()
            .map_or(0, |&c| c as u64 + 1);
        // per rank: rows, first row, one past its largest off-diagonal column, refused
        let mine = [
            local_rows as u64,
            rows.first_row as u64,
            column_end,
            u64::from(refusal.is_some()),
        ];
        let size = comm.size() as usize;
        let mut every = vec![0u64; mine.len() * size];
        comm.all_gather_into(&mine[..], &mut every[..]);
        let mut row_layout = Vec::with_capacity(size + 1);
        row_layout.push(0usize);
        for rank in every.chunks(mine.len()) {
            row_layout.push(row_layout.last().copied().unwrap_or(0) + rank[0] as usize);
        }
        let global_rows = row_layout[size];
        // The same verdict on every rank (from the gathered figures), this rank's own reason
        // where it is the one that refused.
        let verdict = every
            .chunks(mine.len())
            .enumerate()
            .find_map(|(rank, figures)| {
                let own = rank == comm.rank() as usize;
                if figures[3] == 1 {
                    Some(match (&refusal, own) {
                        (Some(reason), true) => reason.clone(),
                        _ => format!("rank {rank} refused one of its matrix rows"),
                    })
                } else if figures[0] > 0 && figures[1] as usize != row_layout[rank] {
                    Some(format!(
                        "rank {rank}'s rows start at global row {} but the lower ranks own {}",
                        figures[1], row_layout[rank]
                    ))
                } else if figures[2] > global_rows as u64 {
                    Some(format!(
                        "rank {rank} has a column {} outside the {global_rows} columns",
                        figures[2] - 1
                    ))
                } else {
                    None
                }
            });
        if let Some(reason) = verdict {
            return Err(Error::Argument(format!("matrix rows: {reason}")));
        }
        let (m, global) = (local_rows as Index, to_index(global_rows)?);
        let MatrixRows {
            diagonal,
            off_diagonal,
            ..
        } = rows;

        // Declared before the matrix: if getting its blocks fails, the matrix is dropped (and
        // destroyed) first, and only then the arrays it points into; once an array is given
        // to its block, the block's container frees it (or, if that failed, it is leaked).
        let mut diagonal = Box::new(diagonal);
        let mut off_diagonal = Box::new(off_diagonal);
        let mut raw: ffi::Mat = std::ptr::null_mut();
        let one_rank = comm.size() == 1;
        // SAFETY: the arrays are valid compressed-row arrays of `m` rows (offsets from 0,
        // non-decreasing, ending at the entry count; diagonal columns in 0..m, off-diagonal
        // ones in 0..global, outside this rank's rows, increasing: checked above and by
        // `MatrixRows`), live on the heap (their Box may move, the buffers do not), are not
        // read by us again (PETSc rewrites the off-diagonal columns in place), and outlive
        // the matrix: they go to containers composed on its blocks below, or are dropped
        // after it.
        let created = unsafe {
            if one_rank {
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
        let matrix = DistMatrix { raw, row_layout };
        let (mut diagonal_block, mut off_diagonal_block) = (raw, std::ptr::null_mut());
        if !one_rank {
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
        give_arrays_to_block(diagonal_block, c"chlmps-diagonal-arrays", diagonal)?;
        if one_rank {
            // no off-diagonal block (every column is this rank's): nothing points into it
            debug_assert!(off_diagonal.columns.is_empty());
            drop(off_diagonal);
        } else {
            give_arrays_to_block(
                off_diagonal_block,
                c"chlmps-off-diagonal-arrays",
                off_diagonal,
            )?;
        }
        Ok(matrix)
    }

    /// The first row of every rank, then the global row count (the same on every rank).
    pub fn row_layout(&self) -> &[usize] {
        &self.row_layout
    }

    /// The number of rows of the whole matrix.
    pub fn global_rows(&self) -> usize {
        self.row_layout[self.row_layout.len() - 1]
    }

    pub(crate) fn raw(&self) -> ffi::Mat {
        self.raw
    }
}

/// Makes `arrays` owned by the PETSc matrix `block` (which points into them): a container
/// composed on the block under `name` frees them when PETSc destroys the block. If a call
/// before the compose fails the arrays are leaked, not freed, since the block still points
/// into them (the run stops on the error).
fn give_arrays_to_block(
    block: ffi::Mat,
    name: &std::ffi::CStr,
    arrays: Box<BlockArrays>,
) -> Result<()> {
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
    // (`give_arrays_to_block`), which calls this once, when PETSc no longer reaches the arrays.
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
        let mut rows = MatrixRows::new(2, 3, 8);
        rows.push_row(2, &[0, 2, 4, 7], &[-1.0, 4.0, -2.0, -3.0]);
        rows.push_row(3, &[], &[]);
        rows.push_row(4, &[3, 9], &[3.5, 0.5]);
        assert_eq!(rows.refusal, None);
        assert_eq!((rows.len(), rows.entry_count()), (3, 6));
        assert_eq!(rows.diagonal.row_offsets, [0, 2, 2, 3]);
        assert_eq!(rows.diagonal.columns, [0, 2, 1]);
        assert_eq!(rows.diagonal.values, [4.0, -2.0, 3.5]);
        assert_eq!(rows.off_diagonal.row_offsets, [0, 2, 2, 3]);
        assert_eq!(rows.off_diagonal.columns, [0, 7, 9]);
        assert_eq!(rows.off_diagonal.values, [-1.0, -3.0, 0.5]);
    }

    /// The reason a single bad row leaves, pushed as row 0 of one.
    fn refusal(row: usize, columns: &[Index], values: &[f64]) -> String {
        let mut rows = MatrixRows::new(0, 1, 4);
        rows.push_row(row, columns, values);
        assert!(rows.is_empty(), "a refused row is not kept");
        rows.refusal.expect("the row is refused")
    }

    #[test]
    fn rows_refuse_bad_columns_mismatched_lengths_and_rows_out_of_turn() {
        assert_eq!(
            refusal(0, &[3, 1], &[1.0, 2.0]),
            "global row 0: columns not strictly increasing (3 then 1)"
        );
        assert!(refusal(0, &[2, 2], &[1.0, 2.0]).contains("(2 then 2)"));
        assert!(refusal(0, &[-1, 2], &[1.0, 2.0]).contains("negative column -1"));
        assert!(refusal(0, &[0, 1], &[1.0]).contains("2 columns but 1 values"));
        assert!(refusal(1, &[0], &[1.0]).contains("global row 1 pushed where row 0 is next"));
    }

    #[test]
    fn the_first_refusal_is_kept_and_later_rows_are_ignored() {
        let mut rows = MatrixRows::new(0, 2, 4);
        rows.push_row(0, &[0], &[1.0]);
        rows.push_row(1, &[1, 0], &[1.0, 2.0]);
        rows.push_row(1, &[1], &[1.0]);
        assert_eq!(rows.len(), 1);
        assert!(rows.refusal.unwrap().contains("(1 then 0)"));
        let mut full = MatrixRows::new(0, 1, 4);
        full.push_row(0, &[0], &[1.0]);
        full.push_row(1, &[0], &[1.0]);
        assert!(full
            .refusal
            .unwrap()
            .contains("more than the 1 rows from 0"));
    }
}
