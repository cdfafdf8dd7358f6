//! Robot dynamics helpers: the exact zero-order-hold discretisation of a
//! chain of integrators per axis (the paper's benchmark dynamics, §V-A).

use nalgebra::DMatrix;

/// Largest integrator-chain order accepted from a world file. The paper's
/// largest case is 10 integrators (20 states); beyond a few dozen, `dt^K/K!`
/// underflows and the matrices say nothing.
pub const MAX_INTEGRATORS: usize = 32;

/// The discrete-time matrices (A, B) of `k` integrators per axis in the plane,
/// sampled with step `dt` under a zero-order hold on the input.
///
/// The state is ordered `[x, y, x', y', x'', y'', …]` (dimension `2k`,
/// positions at indices 0 and 1) and the input `u = [ux, uy]` is the `k`-th
/// derivative. For derivative orders `i ≤ j < k` and axis `a ∈ {0, 1}`:
/// `A[2i+a][2j+a] = dt^(j−i)/(j−i)!` and `B[2i+a][a] = dt^(k−i)/(k−i)!`,
/// the exact solution of the continuous chain over one step.
pub fn integrator_chain(k: usize, dt: f64) -> (DMatrix<f64>, DMatrix<f64>) {
    let n = 2 * k;
    // coef[m] = dt^m / m!
    let mut coef = vec![1.0; k + 1];
    for m in 1..=k {
        coef[m] = coef[m - 1] * dt / m as f64;
    }
    let mut a = DMatrix::zeros(n, n);
    let mut b = DMatrix::zeros(n, 2);
    for axis in 0..2 {
        for i in 0..k {
            for j in i..k {
                a[(2 * i + axis, 2 * j + axis)] = coef[j - i];
            }
            b[(2 * i + axis, axis)] = coef[k - i];
        }
    }
    (a, b)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn double_integrator() {
        let (a, b) = integrator_chain(2, 0.5);
        let a_expected = DMatrix::from_row_slice(
            4,
            4,
            &[
                1.0, 0.0, 0.5, 0.0, //
                0.0, 1.0, 0.0, 0.5, //
                0.0, 0.0, 1.0, 0.0, //
                0.0, 0.0, 0.0, 1.0,
            ],
        );
        let b_expected =
            DMatrix::from_row_slice(4, 2, &[0.125, 0.0, 0.0, 0.125, 0.5, 0.0, 0.0, 0.5]);
        assert_eq!(a, a_expected);
        assert_eq!(b, b_expected);
    }

    #[test]
    fn single_integrator() {
        let (a, b) = integrator_chain(1, 0.25);
        assert_eq!(a, DMatrix::identity(2, 2));
        assert_eq!(b, DMatrix::identity(2, 2) * 0.25);
    }
}
