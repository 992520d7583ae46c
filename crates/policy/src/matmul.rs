//! A bounds-checked, safe front to the `gemm` crate (the matrix kernel candle's CPU
//! backend uses) for the fused network: every call checks that each strided view fits its
//! slice before handing raw pointers to `gemm`.
#![allow(unsafe_code)]

/// A read-only strided matrix view: element (r, c) is `data[r·rs + c·cs]`.
#[derive(Clone, Copy)]
pub(crate) struct View<'a> {
    pub(crate) data: &'a [f32],
    pub(crate) rows: usize,
    pub(crate) cols: usize,
    pub(crate) rs: usize,
    pub(crate) cs: usize,
}

impl<'a> View<'a> {
    /// A row-major `rows × cols` matrix.
    pub(crate) fn rows(data: &'a [f32], rows: usize, cols: usize) -> Self {
        Self {
            data,
            rows,
            cols,
            rs: cols,
            cs: 1,
        }
    }

    /// The transpose (no copy).
    pub(crate) fn t(self) -> Self {
        Self {
            data: self.data,
            rows: self.cols,
            cols: self.rows,
            rs: self.cs,
            cs: self.rs,
        }
    }

    /// Columns `from..from + cols` (no copy).
    pub(crate) fn cols(self, from: usize, cols: usize) -> Self {
        assert!(from + cols <= self.cols, "column range out of the view");
        Self {
            data: &self.data[from * self.cs..],
            cols,
            ..self
        }
    }

    fn fits(&self) -> bool {
        self.rows == 0
            || self.cols == 0
            || (self.rows - 1) * self.rs + (self.cols - 1) * self.cs < self.data.len()
    }
}

/// `dst (m × n, row-major) = [dst +] lhs · rhs`, on the calling thread.
///
/// Why one thread: this network's products are small (a few hundred rows), and splitting
/// each one over threads cost more than it gained (a PPO iteration took 0.27 s with
/// `gemm`'s two-thread split and 0.19 s without, `cargo xtask bench train`); the kernel
/// splits whole batches over threads instead (`kernel::forward_split`).
pub(crate) fn gemm(dst: &mut [f32], accumulate: bool, lhs: View<'_>, rhs: View<'_>) {
    let (m, k, n) = (lhs.rows, lhs.cols, rhs.cols);
    assert_eq!(rhs.rows, k, "inner dimensions differ");
    assert!(dst.len() >= m * n, "destination too small");
    assert!(lhs.fits() && rhs.fits(), "matrix view out of its slice");
    if m == 0 || n == 0 {
        return;
    }
    if k == 0 {
        if !accumulate {
            dst[..m * n].fill(0.0);
        }
        return;
    }
    let parallelism = gemm::Parallelism::None;
    // SAFETY: every view was checked to lie inside its slice (`fits`), `dst` holds m × n
    // row-major values, and the borrows keep all three alive and `dst` exclusive for the call.
    unsafe {
        gemm::gemm(
            m,
            n,
            k,
            dst.as_mut_ptr(),
            1,
            n as isize,
            accumulate,
            lhs.data.as_ptr(),
            lhs.cs as isize,
            lhs.rs as isize,
            rhs.data.as_ptr(),
            rhs.cs as isize,
            rhs.rs as isize,
            1.0,
            1.0,
            false,
            false,
            false,
            parallelism,
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_a_plain_triple_loop_with_strides() {
        let a: Vec<f32> = (0..12).map(|x| x as f32 * 0.5 - 2.0).collect(); // 3 × 4
        let b: Vec<f32> = (0..10).map(|x| 1.0 - x as f32 * 0.25).collect(); // 5 × 2 read as 2×5ᵀ
        // lhs 3 × 4, rhs = columns 1..3 of (b as 2 × 5) transposed: 5 × 2 → take rows 0..4.
        let lhs = View::rows(&a, 3, 4);
        let rhs_full = View::rows(&b, 2, 5).t(); // 5 × 2
        let rhs = View {
            rows: 4,
            ..rhs_full
        };
        let mut dst = vec![1.0f32; 6];
        gemm(&mut dst, true, lhs, rhs);
        for i in 0..3 {
            for j in 0..2 {
                let want: f32 = 1.0 + (0..4).map(|k| a[i * 4 + k] * b[j * 5 + k]).sum::<f32>();
                assert!((dst[i * 2 + j] - want).abs() < 1e-5);
            }
        }
        let cols = View::rows(&a, 3, 4).cols(1, 2); // 3 × 2
        let mut d2 = vec![0.0f32; 4];
        gemm(
            &mut d2,
            false,
            cols.t(),
            View::rows(&[1.0, 0.0, 0.0, 1.0, 1.0, 1.0], 3, 2),
        );
        let want = [a[1] + a[9], a[5] + a[9], a[2] + a[10], a[6] + a[10]];
        for (g, w) in d2.iter().zip(want) {
            assert!((g - w).abs() < 1e-5);
        }
    }
}
