//! Shape-preserving cubic interpolation of uniformly spaced plane positions
//! (PCHIP: piecewise cubic Hermite with Fritsch–Carlson slopes, per axis).
//!
//! The executor needs a reference between the samples of a plan whose
//! dynamics say nothing about the motion between samples (explicit
//! discrete-time `A`, `B`). A force-driven body can only follow a curve with
//! a continuous velocity, so straight segments will not do; an ordinary cubic
//! spline rings and can swing out of the cells the plan visits. PCHIP is C¹,
//! passes through every sample and is monotone on every interval in each
//! axis, so on each step the curve stays inside the axis-aligned box of its
//! two samples. Fritsch & Carlson, "Monotone piecewise cubic interpolation",
//! SIAM J. Numer. Anal. 17 (1980).

/// The slopes (m/s) at uniformly spaced knots `y` (m), `h` seconds apart:
/// zero where the secants on either side differ in sign, their harmonic mean
/// otherwise; at the ends the three-point estimate, limited so that the end
/// intervals stay monotone. One knot gets slope 0, two the secant.
pub fn slopes(y: &[[f64; 2]], h: f64) -> Vec<[f64; 2]> {
    let n = y.len();
    let mut d = vec![[0.0; 2]; n];
    if n < 2 {
        return d;
    }
    let secants: Vec<[f64; 2]> = y
        .windows(2)
        .map(|w| [(w[1][0] - w[0][0]) / h, (w[1][1] - w[0][1]) / h])
        .collect();
    if n == 2 {
        d[0] = secants[0];
        d[1] = secants[0];
        return d;
    }
    for (di, pair) in d[1..n - 1].iter_mut().zip(secants.windows(2)) {
        for (a, v) in di.iter_mut().enumerate() {
            let (l, r) = (pair[0][a], pair[1][a]);
            *v = if l * r > 0.0 {
                2.0 * l * r / (l + r)
            } else {
                0.0
            };
        }
    }
    let m = secants.len();
    let end =
        |near: [f64; 2], far: [f64; 2]| [end_slope(near[0], far[0]), end_slope(near[1], far[1])];
    d[0] = end(secants[0], secants[1]);
    d[n - 1] = end(secants[m - 1], secants[m - 2]);
    d
}

/// The slope at an end knot from the secant next to it (`near`) and the one
/// after (`far`): the one-sided three-point estimate, set to 0 when its sign
/// differs from `near`'s and capped at 3·`near` when the data turn, the
/// Fritsch–Carlson conditions for a monotone end interval.
fn end_slope(near: f64, far: f64) -> f64 {
    let d = (3.0 * near - far) / 2.0;
    if d * near <= 0.0 {
        0.0
    } else if near * far < 0.0 && d.abs() > 3.0 * near.abs() {
        3.0 * near
    } else {
        d
    }
}

/// Position (m), velocity (m/s) and acceleration (m/s²) of the cubic Hermite
/// curve from `p0` with slope `d0` to `p1` with slope `d1` over `h` seconds,
/// `tau` seconds after `p0`, in each axis.
pub fn hermite(
    p: [[f64; 2]; 2],
    d: [[f64; 2]; 2],
    h: f64,
    tau: f64,
) -> ([f64; 2], [f64; 2], [f64; 2]) {
    let t = tau / h;
    let (t2, t3) = (t * t, t * t * t);
    let mut out = ([0.0; 2], [0.0; 2], [0.0; 2]);
    for a in 0..2 {
        let (y0, y1, m0, m1) = (p[0][a], p[1][a], h * d[0][a], h * d[1][a]);
        out.0[a] = (2.0 * t3 - 3.0 * t2 + 1.0) * y0
            + (t3 - 2.0 * t2 + t) * m0
            + (-2.0 * t3 + 3.0 * t2) * y1
            + (t3 - t2) * m1;
        out.1[a] = ((6.0 * t2 - 6.0 * t) * (y0 - y1)
            + (3.0 * t2 - 4.0 * t + 1.0) * m0
            + (3.0 * t2 - 2.0 * t) * m1)
            / h;
        out.2[a] =
            ((12.0 * t - 6.0) * (y0 - y1) + (6.0 * t - 4.0) * m0 + (6.0 * t - 2.0) * m1) / (h * h);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn a_straight_line_is_reproduced() {
        let y: Vec<[f64; 2]> = (0..5)
            .map(|i| [0.2 * i as f64, 1.0 - 0.1 * i as f64])
            .collect();
        let d = slopes(&y, 0.5);
        for di in &d {
            assert!((di[0] - 0.4).abs() < 1e-12 && (di[1] + 0.2).abs() < 1e-12);
        }
        let (p, v, acc) = hermite([y[1], y[2]], [d[1], d[2]], 0.5, 0.2);
        assert!((p[0] - 0.28).abs() < 1e-12 && (p[1] - 0.86).abs() < 1e-12);
        assert!((v[0] - 0.4).abs() < 1e-12 && acc[0].abs() < 1e-12);
    }

    #[test]
    fn a_turn_has_zero_slope() {
        let y = [[0.0, 0.0], [1.0, 0.0], [0.5, 0.0]];
        let d = slopes(&y, 1.0);
        assert_eq!(d[1][0], 0.0);
    }

    proptest! {
        /// The curve meets the knots, its velocity is continuous (the
        /// derivative at the end of one interval is the slope the next one
        /// starts with), velocity and acceleration are the derivatives of
        /// position and velocity, and every interval stays in the box of its
        /// two knots.
        #[test]
        fn interpolates_monotonically(
            y in proptest::collection::vec(prop::array::uniform2(-3.0..3.0f64), 2..12),
            h in 0.1..2.0f64,
        ) {
            let d = slopes(&y, h);
            for i in 0..y.len() - 1 {
                let (p, d2) = ([y[i], y[i + 1]], [d[i], d[i + 1]]);
                let (start, v0, _) = hermite(p, d2, h, 0.0);
                let (end, v1, _) = hermite(p, d2, h, h);
                for a in 0..2 {
                    prop_assert!((start[a] - y[i][a]).abs() < 1e-12);
                    prop_assert!((end[a] - y[i + 1][a]).abs() < 1e-12);
                    prop_assert!((v0[a] - d[i][a]).abs() < 1e-9);
                    prop_assert!((v1[a] - d[i + 1][a]).abs() < 1e-9);
                }
                for q in 0..=20 {
                    let tau = h * q as f64 / 20.0;
                    let (x, v, acc) = hermite(p, d2, h, tau);
                    // Central differences inside the step (the cubic's
                    // third derivative is bounded, so the error is ~e²).
                    let e = 1e-6 * h;
                    let inside = q > 0 && q < 20;
                    let (xe, ve, _) = hermite(p, d2, h, tau + e);
                    let (xb, vb, _) = hermite(p, d2, h, tau - e);
                    for a in 0..2 {
                        let (lo, hi) = (y[i][a].min(y[i + 1][a]), y[i][a].max(y[i + 1][a]));
                        prop_assert!(x[a] >= lo - 1e-12 && x[a] <= hi + 1e-12);
                        if inside {
                            let dv = (xe[a] - xb[a]) / (2.0 * e);
                            let da = (ve[a] - vb[a]) / (2.0 * e);
                            prop_assert!((v[a] - dv).abs() < 1e-5 * (1.0 + v[a].abs()));
                            prop_assert!((acc[a] - da).abs() < 1e-5 * (1.0 + acc[a].abs()));
                        }
                    }
                }
            }
        }
    }
}
