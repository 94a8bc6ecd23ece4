//! In-place dense LU solve with partial pivoting, for the saddle-point systems
//! of the Gauss forward dynamics (no allocation).

use nalgebra::{DMatrix, DVector};

/// Solves `a x = b` in place (`b` becomes `x`; `a` is overwritten by its LU
/// factors). Returns `Err(column)` when a pivot is negligible relative to the
/// matrix scale.
pub(crate) fn lu_solve_in_place(a: &mut DMatrix<f64>, b: &mut DVector<f64>) -> Result<(), usize> {
    let n = a.nrows();
    let scale = a.iter().fold(0.0f64, |m, v| m.max(v.abs())).max(f64::MIN_POSITIVE);
    for k in 0..n {
        let (mut p, mut best) = (k, a[(k, k)].abs());
        for r in k + 1..n {
            if a[(r, k)].abs() > best {
                best = a[(r, k)].abs();
                p = r;
            }
        }
        if !(best > 1e-13 * scale) {
            return Err(k);
        }
        if p != k {
            a.swap_rows(k, p);
            b.swap_rows(k, p);
        }
        let pivot = a[(k, k)];
        for r in k + 1..n {
            let f = a[(r, k)] / pivot;
            if f != 0.0 {
                a[(r, k)] = f;
                for c in k + 1..n {
                    a[(r, c)] -= f * a[(k, c)];
                }
                b[r] -= f * b[k];
            }
        }
    }
    for k in (0..n).rev() {
        let mut s = b[k];
        for c in k + 1..n {
            s -= a[(k, c)] * b[c];
        }
        b[k] = s / a[(k, k)];
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn solves_a_pivoting_system() {
        let a0 = DMatrix::from_row_slice(3, 3, &[0.0, 2.0, 1.0, 1.0, 1.0, 0.0, 3.0, 0.0, 1.0]);
        let x = DVector::from_column_slice(&[1.0, -2.0, 0.5]);
        let mut b = &a0 * &x;
        let mut a = a0.clone();
        lu_solve_in_place(&mut a, &mut b).unwrap();
        assert!((b - x).norm() < 1e-14);
    }

    #[test]
    fn reports_a_singular_system() {
        let mut a = DMatrix::from_row_slice(2, 2, &[1.0, 2.0, 2.0, 4.0]);
        let mut b = DVector::from_column_slice(&[1.0, 1.0]);
        assert_eq!(lu_solve_in_place(&mut a, &mut b), Err(1));
    }
}
