//! The discrete algebraic Riccati equation, solved by the structure-preserving doubling
//! algorithm (Chu, Fan, Lin & Wang 2004).

use nalgebra::DMatrix;

/// The stabilising solution `P` of `P = A'PA - A'PB (R + B'PB)^-1 B'PA + Q`, or why not.
///
/// Doubling: `A_{k+1} = A_k (I + G_k H_k)^-1 A_k`, `G_{k+1} = G_k + A_k (I + G_k H_k)^-1 G_k A_k'`,
/// `H_{k+1} = H_k + A_k' H_k (I + G_k H_k)^-1 A_k`, from `A_0 = A`, `G_0 = B R^-1 B'`, `H_0 = Q`;
/// `H_k` converges quadratically to `P` where `(A, B)` is stabilisable and `(A, Q)` detectable.
/// A slow mode `|lambda| = 1 - eps` costs about `log2(1 / eps)` doublings.
pub fn dare(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
) -> Result<DMatrix<f64>, String> {
    let n = a.nrows();
    let r_inv = r.clone().try_inverse().ok_or("the input weight R is singular")?;
    let mut ak = a.clone();
    let mut gk = b * r_inv * b.transpose();
    let mut hk = q.clone();
    let eye = DMatrix::<f64>::identity(n, n);
    for _ in 0..200 {
        let w = (&eye + &gk * &hk).lu().try_inverse().ok_or("doubling met a singular I + G H")?;
        let wa = &w * &ak;
        let a_next = &ak * &wa;
        let g_next = &gk + &ak * &w * &gk * ak.transpose();
        let h_next = &hk + ak.transpose() * &hk * &wa;
        let change = (&h_next - &hk).norm();
        let scale = h_next.norm().max(f64::MIN_POSITIVE);
        ak = a_next;
        gk = g_next;
        hk = h_next;
        if !hk.iter().all(|x| x.is_finite()) {
            return Err("doubling diverged (not stabilisable or not detectable?)".into());
        }
        if change <= 1e-13 * scale {
            // symmetrise rounding
            return Ok((&hk + hk.transpose()) * 0.5);
        }
    }
    Err("doubling did not converge in 200 iterations".into())
}

/// The LQ gain `K = (R + B'PB)^-1 B'PA` for `u = -K x`.
pub fn lq_gain(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    p: &DMatrix<f64>,
    r: &DMatrix<f64>,
) -> Result<DMatrix<f64>, String> {
    let s = r + b.transpose() * p * b;
    let s_inv = s.try_inverse().ok_or("R + B'PB is singular")?;
    Ok(s_inv * b.transpose() * p * a)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Scalar DARE `p = a² p - a² b² p² / (r + b² p) + q` has the closed form root of
    /// `b² p² + (r (1 - a²) - q b²) p - q r = 0`.
    #[test]
    fn scalar_matches_the_closed_form() {
        for (a, b, q, r) in [(0.9, 1.0, 1.0, 1.0), (1.2, 0.5, 2.0, 0.1), (0.999, 1e-3, 1.0, 1e-6)] {
            let m = |x: f64| DMatrix::from_element(1, 1, x);
            let p = dare(&m(a), &m(b), &m(q), &m(r)).unwrap()[(0, 0)];
            let (qa, qb, qc) = (b * b, r * (1.0 - a * a) - q * b * b, -q * r);
            let exact = (-qb + (qb * qb - 4.0 * qa * qc).sqrt()) / (2.0 * qa);
            assert!(
                (p - exact).abs() <= 1e-9 * exact,
                "a {a} b {b} q {q} r {r}: doubling {p}, closed form {exact}"
            );
        }
    }

    /// A double integrator (unstable open loop, `Q` on position only): the solution satisfies
    /// the equation to rounding and the closed loop is stable.
    #[test]
    fn double_integrator_residual_and_stability() {
        let dt = 0.01;
        let a = DMatrix::from_row_slice(2, 2, &[1.0, dt, 0.0, 1.0]);
        let b = DMatrix::from_row_slice(2, 1, &[0.5 * dt * dt, dt]);
        let q = DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, 0.0]);
        let r = DMatrix::from_element(1, 1, 1e-3);
        let p = dare(&a, &b, &q, &r).unwrap();
        let k = lq_gain(&a, &b, &p, &r).unwrap();
        let res = a.transpose() * &p * &a - &p + &q - a.transpose() * &p * &b * &k;
        assert!(res.norm() <= 1e-9 * p.norm(), "residual {}", res.norm());
        let cl = &a - &b * &k;
        let rho = cl.complex_eigenvalues().iter().map(|l| l.norm()).fold(0.0, f64::max);
        assert!(rho < 1.0, "closed-loop spectral radius {rho}");
    }
}
