//! A distributed AIJ (compressed sparse row) matrix.

use super::{check, ffi, to_index, Error, Index, Result};
use mpi::traits::{AsRaw, Communicator};

/// A square distributed AIJ matrix. Each rank owns a contiguous block of global rows
/// (`row_start..row_start + local_rows`); rows are set by global index and may only be set by
/// their owner. The matrix is preallocated exactly: inserting outside the preallocated pattern
/// is a PETSc error (`MAT_NEW_NONZERO_ALLOCATION_ERR`), never a silent slow-down.
pub struct DistMatrix {
    raw: ffi::Mat,
    row_start: usize,
    local_rows: usize,
    global_rows: usize,
    /// The first row of every rank, then the global row count (`size + 1` entries).
    row_layout: Vec<usize>,
}

impl DistMatrix {
    /// Creates the matrix with `diagonal_counts.len()` local rows. `diagonal_counts[r]` is the
    /// number of entries of local row `r` in columns owned by this rank (the diagonal block),
    /// `off_diagonal_counts[r]` the number in columns owned by other ranks. Collective.
    pub fn new<C: AsRaw<Raw = mpi::ffi::MPI_Comm> + Communicator>(
        comm: &C,
        diagonal_counts: &[Index],
        off_diagonal_counts: &[Index],
    ) -> Result<DistMatrix> {
        if diagonal_counts.len() != off_diagonal_counts.len() {
            return Err(Error::Argument(format!(
                "{} diagonal-block counts but {} off-diagonal-block counts",
                diagonal_counts.len(),
                off_diagonal_counts.len()
            )));
        }
        let local = to_index(diagonal_counts.len())?;
        let mut raw: ffi::Mat = std::ptr::null_mut();
        // SAFETY: `raw` receives a new Mat owned by the returned value (destroyed on drop, also
        // if a later call here fails).
        check("MatCreate", unsafe {
            ffi::MatCreate(comm.as_raw(), &mut raw)
        })?;
        let mut matrix = DistMatrix {
            raw,
            row_start: 0,
            local_rows: diagonal_counts.len(),
            global_rows: 0,
            row_layout: Vec::new(),
        };
        let determine = ffi::PETSC_DETERMINE;
        // SAFETY: `matrix.raw` is a valid Mat; the count slices outlive the calls, which copy
        // them.
        unsafe {
            check(
                "MatSetSizes",
                ffi::MatSetSizes(matrix.raw, local, local, determine, determine),
            )?;
            check("MatSetType", ffi::MatSetType(matrix.raw, c"aij".as_ptr()))?;
            check(
                "MatSeqAIJSetPreallocation",
                ffi::MatSeqAIJSetPreallocation(matrix.raw, 0, diagonal_counts.as_ptr()),
            )?;
            check(
                "MatMPIAIJSetPreallocation",
                ffi::MatMPIAIJSetPreallocation(
                    matrix.raw,
                    0,
                    diagonal_counts.as_ptr(),
                    0,
                    off_diagonal_counts.as_ptr(),
                ),
            )?;
            check(
                "MatSetOption",
                ffi::MatSetOption(
                    matrix.raw,
                    ffi::MAT_NEW_NONZERO_ALLOCATION_ERR,
                    ffi::PETSC_TRUE,
                ),
            )?;
        }
        let (mut start, mut end, mut global_rows, mut global_cols): (Index, Index, Index, Index) =
            (0, 0, 0, 0);
        // SAFETY: valid Mat and out-pointers.
        unsafe {
            check(
                "MatGetOwnershipRange",
                ffi::MatGetOwnershipRange(matrix.raw, &mut start, &mut end),
            )?;
            check(
                "MatGetSize",
                ffi::MatGetSize(matrix.raw, &mut global_rows, &mut global_cols),
            )?;
        }
        let mut ranges: *const Index = std::ptr::null();
        // SAFETY: valid Mat; PETSc returns its own array of `size + 1` row starts, which
        // lives as long as the matrix and is copied here at once.
        unsafe {
            check(
                "MatGetOwnershipRanges",
                ffi::MatGetOwnershipRanges(matrix.raw, &mut ranges),
            )?;
            let size = comm.size() as usize;
            matrix.row_layout = std::slice::from_raw_parts(ranges, size + 1)
                .iter()
                .map(|&r| r as usize)
                .collect();
        }
        matrix.row_start = start as usize;
        matrix.global_rows = global_rows as usize;
        debug_assert_eq!((end - start) as usize, matrix.local_rows);
        Ok(matrix)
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

    /// Promises PETSc (`MAT_SORTED_FULL`) that every owned row will be set by exactly one
    /// [`DistMatrix::set_row`] call holding all its preallocated entries, columns in
    /// increasing order; AIJ then copies each row instead of searching the insertion place of
    /// each entry. Breaking the promise corrupts the matrix silently: call it only where the
    /// caller guarantees it (the Poisson assembly). Measured there (tank, d0 2.5 mm, 1 rank):
    /// MatSetValues 3.0-4.0 -> 0.9 ms per assembly.
    pub fn promise_sorted_full_rows(&mut self) -> Result<()> {
        // SAFETY: valid Mat.
        check("MatSetOption", unsafe {
            ffi::MatSetOption(self.raw, ffi::MAT_SORTED_FULL, ffi::PETSC_TRUE)
        })
    }

    /// Sets (inserts, replacing) the entries of one owned row: `values[k]` at column
    /// `columns[k]`, global indices.
    pub fn set_row(&mut self, row: Index, columns: &[Index], values: &[f64]) -> Result<()> {
        if columns.len() != values.len() {
            return Err(Error::Argument(format!(
                "row {row}: {} columns but {} values",
                columns.len(),
                values.len()
            )));
        }
        let count = to_index(columns.len())?;
        // SAFETY: valid Mat; the slices hold `count` elements and are copied by PETSc.
        check("MatSetValues", unsafe {
            ffi::MatSetValues(
                self.raw,
                1,
                &row,
                count,
                columns.as_ptr(),
                values.as_ptr(),
                ffi::INSERT_VALUES,
            )
        })
    }

    /// Finishes assembly (`MatAssemblyBegin/End`, final). Collective.
    pub fn assemble(&mut self) -> Result<()> {
        // SAFETY: valid Mat.
        unsafe {
            check(
                "MatAssemblyBegin",
                ffi::MatAssemblyBegin(self.raw, ffi::MAT_FINAL_ASSEMBLY),
            )?;
            check(
                "MatAssemblyEnd",
                ffi::MatAssemblyEnd(self.raw, ffi::MAT_FINAL_ASSEMBLY),
            )
        }
    }

    /// Zeroes every stored entry, keeping the nonzero pattern, so that the matrix can be
    /// re-filled for a new step without reallocation.
    pub fn zero_entries(&mut self) -> Result<()> {
        // SAFETY: valid Mat.
        check("MatZeroEntries", unsafe { ffi::MatZeroEntries(self.raw) })
    }

    pub(crate) fn raw(&self) -> ffi::Mat {
        self.raw
    }
}

impl Drop for DistMatrix {
    fn drop(&mut self) {
        // SAFETY: `raw` is a Mat created by MatCreate and destroyed once, here.
        unsafe {
            ffi::MatDestroy(&mut self.raw);
        }
    }
}
