//! State-feedback and observer design: pole placement, LQR through the continuous algebraic
//! Riccati equation, observer gains and the reference scaling of Kailath (p. 207).

use nalgebra::{Complex, DMatrix};

use crate::analysis::is_controllable;
use crate::error::DesignError;
use crate::lti::poles;

/// Diagonal similarity `x = D x̃` that balances `A` (powers of two, so it is exact).
fn balancing(a: &DMatrix<f64>) -> DMatrix<f64> {
    let mut balanced = a.clone();
    let d = nalgebra::linalg::balancing::balance_parlett_reinsch(&mut balanced);
    DMatrix::from_diagonal(&d)
}

fn check_square_pair(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    what: &'static str,
) -> Result<(), DesignError> {
    if a.nrows() != a.ncols() {
        return Err(DesignError::Dimension {
            what: "A",
            expected: "square".into(),
            found: format!("{}x{}", a.nrows(), a.ncols()),
        });
    }
    if b.nrows() != a.nrows() {
        return Err(DesignError::Dimension {
            what,
            expected: format!("{} rows", a.nrows()),
            found: format!("{} rows", b.nrows()),
        });
    }
    if a.iter().chain(b.iter()).any(|v| !v.is_finite()) {
        return Err(DesignError::NotFinite(what));
    }
    Ok(())
}

/// Desired poles must be finite and come in conjugate pairs.
fn check_poles(p: &[Complex<f64>], n: usize) -> Result<(), DesignError> {
    if p.len() != n {
        return Err(DesignError::Dimension {
            what: "poles",
            expected: format!("{n} values (one per state)"),
            found: format!("{} values", p.len()),
        });
    }
    if p.iter().any(|z| !(z.re.is_finite() && z.im.is_finite())) {
        return Err(DesignError::NotFinite("poles"));
    }
    let mut unmatched: Vec<Complex<f64>> = p.iter().copied().filter(|z| z.im != 0.0).collect();
    while let Some(z) = unmatched.pop() {
        let tol = 1e-9 * z.norm().max(1.0);
        let Some(k) = unmatched.iter().position(|w| (w - z.conj()).norm() <= tol) else {
            return Err(DesignError::BadPoles(format!(
                "{z} has no complex-conjugate partner"
            )));
        };
        unmatched.swap_remove(k);
    }
    Ok(())
}

/// `Π (A − pᵢ I)` in real arithmetic (conjugate pairs as real quadratics).
fn characteristic_of(a: &DMatrix<f64>, p: &[Complex<f64>]) -> DMatrix<f64> {
    let n = a.nrows();
    let id = DMatrix::<f64>::identity(n, n);
    let mut result = id.clone();
    let mut skip_conjugate: Vec<Complex<f64>> = Vec::new();
    for z in p {
        if z.im == 0.0 {
            result = &result * (a - &id * z.re);
        } else if let Some(k) = skip_conjugate
            .iter()
            .position(|w| (w - z).norm() <= 1e-9 * z.norm().max(1.0))
        {
            skip_conjugate.swap_remove(k);
        } else {
            skip_conjugate.push(z.conj());
            let quadratic = a * a - a * (2.0 * z.re) + &id * z.norm_sqr();
            result = &result * quadratic;
        }
    }
    result
}

/// State feedback `u = −K x` placing the eigenvalues of `A − B K` at `p` (single input).
///
/// Ackermann's formula on the balanced model with time rescaled by the largest pole
/// magnitude, which keeps the controllability matrix well conditioned for models such as the
/// thesis's (entries from 1e-3 to 4e5). Multi-input placement is not offered: its gain is not
/// unique.
pub fn place(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    p: &[Complex<f64>],
) -> Result<DMatrix<f64>, DesignError> {
    check_square_pair(a, b, "B")?;
    if b.ncols() != 1 {
        return Err(DesignError::NotSingleInput("place"));
    }
    let n = a.nrows();
    check_poles(p, n)?;
    if !is_controllable(a, b).full_rank {
        return Err(DesignError::Uncontrollable("place"));
    }
    let d = balancing(a);
    let d_inv = DMatrix::from_diagonal(&d.diagonal().map(|v| 1.0 / v));
    let scale = p.iter().map(|z| z.norm()).fold(0.0, f64::max).max(1e-300);
    let a_s = &d_inv * a * &d / scale;
    let b_s = &d_inv * b / scale;
    let p_s: Vec<Complex<f64>> = p.iter().map(|z| z / scale).collect();
    let mut ctrb = DMatrix::zeros(n, n);
    let mut column = b_s.clone();
    for k in 0..n {
        ctrb.set_column(k, &column.column(0));
        column = &a_s * column;
    }
    let mut e_n = DMatrix::zeros(n, 1);
    e_n[(n - 1, 0)] = 1.0;
    let y = ctrb
        .transpose()
        .lu()
        .solve(&e_n)
        .ok_or(DesignError::Uncontrollable("place"))?;
    let k_scaled = y.transpose() * characteristic_of(&a_s, &p_s);
    Ok(k_scaled * d_inv)
}

/// Observer gain `L` placing the eigenvalues of `A − L C` at `p` (single output).
pub fn observer_gain(
    a: &DMatrix<f64>,
    c: &DMatrix<f64>,
    p: &[Complex<f64>],
) -> Result<DMatrix<f64>, DesignError> {
    if c.nrows() != 1 {
        return Err(DesignError::NotSingleInput("observer (single output)"));
    }
    place(&a.transpose(), &c.transpose(), p)
        .map(|k| k.transpose())
        .map_err(|e| match e {
            DesignError::Uncontrollable(_) => {
                DesignError::Uncontrollable("observer: (A, C) is not observable")
            }
            other => other,
        })
}

/// Reference scaling `N = H_k(0)⁻¹` so that `u = −K x + N r` tracks a constant `r` with unit
/// steady-state gain, `H_k(s) = (C − D K)(sI − A + B K)⁻¹ B + D`.
pub fn reference_gain(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    c: &DMatrix<f64>,
    d: &DMatrix<f64>,
    k: &DMatrix<f64>,
) -> Result<f64, DesignError> {
    let closed = a - b * k;
    let x = closed
        .clone()
        .lu()
        .solve(&(-b))
        .ok_or(DesignError::Singular("A − B K (closed loop at DC)"))?;
    let dc = ((c - d * k) * x + d)[(0, 0)];
    if dc.abs() < 1e-300 || !dc.is_finite() {
        return Err(DesignError::Singular("closed-loop DC gain"));
    }
    Ok(1.0 / dc)
}

/// An LQR design: gain, Riccati solution, closed-loop poles and the relative residual of the
/// Riccati equation (a check that can fail).
#[derive(Clone, Debug)]
pub struct Lqr {
    /// State-feedback gain `K = R⁻¹ Bᵀ X`.
    pub k: DMatrix<f64>,
    /// Stabilising solution of `AᵀX + XA − XBR⁻¹BᵀX + Q = 0`.
    pub x: DMatrix<f64>,
    /// Eigenvalues of `A − B K`.
    pub closed_loop_poles: Vec<Complex<f64>>,
    /// `‖AᵀX + XA − XBR⁻¹BᵀX + Q‖_F / (‖Q‖_F + ‖AᵀX + XA‖_F + ‖XBR⁻¹BᵀX‖_F)`.
    pub residual: f64,
}

fn symmetric_check(
    m: &DMatrix<f64>,
    what: &'static str,
    definite: bool,
) -> Result<(), DesignError> {
    let asym = (m - m.transpose()).norm();
    if asym > 1e-10 * m.norm().max(1e-300) {
        return Err(DesignError::BadWeight(format!("{what} is not symmetric")));
    }
    let eig = nalgebra::SymmetricEigen::try_new(m.clone(), f64::EPSILON, 100_000)
        .ok_or_else(|| {
            DesignError::BadWeight(format!("{what}: eigenvalue iteration did not converge"))
        })?
        .eigenvalues;
    let min = eig.iter().copied().fold(f64::INFINITY, f64::min);
    let tol = 1e-12 * m.norm();
    if (definite && min <= tol) || (!definite && min < -tol) {
        let kind = if definite {
            "positive definite"
        } else {
            "positive semidefinite"
        };
        return Err(DesignError::BadWeight(format!(
            "{what} is not {kind} (smallest eigenvalue {min})"
        )));
    }
    Ok(())
}

/// Matrix sign function by Newton's iteration with determinant scaling.
fn matrix_sign(h: &DMatrix<f64>) -> Result<DMatrix<f64>, DesignError> {
    let n = h.nrows();
    let mut z = h.clone();
    for _ in 0..100 {
        let lu = z.clone().lu();
        let det = lu.determinant();
        let inv = lu.try_inverse().ok_or_else(|| {
            DesignError::NoStabilizingSolution(
                "the Hamiltonian has eigenvalues on the imaginary axis".into(),
            )
        })?;
        let c = if det.is_finite() && det != 0.0 {
            det.abs().powf(-1.0 / n as f64)
        } else {
            1.0
        };
        let next = (&z * c + inv / c) * 0.5;
        let change = (&next - &z).norm();
        z = next;
        if change <= 1e-13 * z.norm() {
            return Ok(z);
        }
    }
    Err(DesignError::NoStabilizingSolution(
        "the sign-function iteration did not converge".into(),
    ))
}

/// The Lyapunov equation `Mᵀ X + X M = −N`, solved by Kronecker products
/// (the design models here have at most a dozen states).
fn lyapunov(m: &DMatrix<f64>, rhs: &DMatrix<f64>) -> Option<DMatrix<f64>> {
    let n = m.nrows();
    let id = DMatrix::<f64>::identity(n, n);
    let mt = m.transpose();
    let kron = id.kronecker(&mt) + mt.kronecker(&id);
    let vec_rhs = DMatrix::from_column_slice(n * n, 1, (-rhs).as_slice());
    let x = kron.lu().solve(&vec_rhs)?;
    let x = DMatrix::from_column_slice(n, n, x.as_slice());
    Some((&x + x.transpose()) * 0.5)
}

fn riccati_residual(a: &DMatrix<f64>, g: &DMatrix<f64>, q: &DMatrix<f64>, x: &DMatrix<f64>) -> f64 {
    let lin = a.transpose() * x + x * a;
    let quad = x * g * x;
    let res = &lin - &quad + q;
    res.norm() / (q.norm() + lin.norm() + quad.norm()).max(1e-300)
}

/// Linear-quadratic regulator: minimises `∫ xᵀQx + uᵀRu dt` (python-control's `lqr`).
///
/// The stabilising Riccati solution comes from the matrix sign function of the Hamiltonian,
/// polished by Newton-Kleinman steps; the result carries the residual of the equation.
pub fn lqr(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
) -> Result<Lqr, DesignError> {
    check_square_pair(a, b, "B")?;
    let (n, m) = (a.nrows(), b.ncols());
    for (what, mat, rows) in [("Q", q, n), ("R", r, m)] {
        if mat.nrows() != rows || mat.ncols() != rows {
            return Err(DesignError::Dimension {
                what,
                expected: format!("{rows}x{rows}"),
                found: format!("{}x{}", mat.nrows(), mat.ncols()),
            });
        }
        if mat.iter().any(|v| !v.is_finite()) {
            return Err(DesignError::NotFinite(what));
        }
    }
    symmetric_check(q, "Q", false)?;
    symmetric_check(r, "R", true)?;
    let r_inv = r.clone().try_inverse().ok_or(DesignError::Singular("R"))?;
    let g = b * &r_inv * b.transpose();
    let mut h = DMatrix::zeros(2 * n, 2 * n);
    h.view_mut((0, 0), (n, n)).copy_from(a);
    h.view_mut((0, n), (n, n)).copy_from(&(-&g));
    h.view_mut((n, 0), (n, n)).copy_from(&(-q));
    h.view_mut((n, n), (n, n)).copy_from(&(-a.transpose()));
    let w = matrix_sign(&h)?;
    let id = DMatrix::<f64>::identity(n, n);
    let mut lhs = DMatrix::zeros(2 * n, n);
    lhs.view_mut((0, 0), (n, n))
        .copy_from(&w.view((0, n), (n, n)));
    lhs.view_mut((n, 0), (n, n))
        .copy_from(&(w.view((n, n), (n, n)) + &id));
    let mut rhs = DMatrix::zeros(2 * n, n);
    rhs.view_mut((0, 0), (n, n))
        .copy_from(&(-(w.view((0, 0), (n, n)) + &id)));
    rhs.view_mut((n, 0), (n, n))
        .copy_from(&(-w.view((n, 0), (n, n))));
    let mut x = lhs.svd(true, true).solve(&rhs, 1e-14).map_err(|_| {
        DesignError::NoStabilizingSolution("the stable subspace is singular".into())
    })?;
    x = (&x + x.transpose()) * 0.5;
    for _ in 0..3 {
        let k = &r_inv * b.transpose() * &x;
        let closed = a - b * &k;
        let Some(next) = lyapunov(&closed, &(q + k.transpose() * r * &k)) else {
            break;
        };
        if riccati_residual(a, &g, q, &next) > riccati_residual(a, &g, q, &x) {
            break;
        }
        x = next;
    }
    let k = &r_inv * b.transpose() * &x;
    let closed_loop_poles = poles(&(a - b * &k));
    if closed_loop_poles.iter().any(|p| p.re >= 0.0) {
        return Err(DesignError::NoStabilizingSolution(
            "the closed loop is not stable: (A, B) is not stabilisable or (A, Q) not detectable"
                .into(),
        ));
    }
    let residual = riccati_residual(a, &g, q, &x);
    if residual.is_nan() || residual >= 1e-8 {
        return Err(DesignError::NoStabilizingSolution(format!(
            "Riccati residual {residual:e} is too large"
        )));
    }
    Ok(Lqr {
        k,
        x,
        closed_loop_poles,
        residual,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The thesis's published 3-state rate-loop model (docs/MODEL.md §3).
    fn thesis() -> (DMatrix<f64>, DMatrix<f64>) {
        let a = DMatrix::from_row_slice(
            3,
            3,
            &[
                -3.36, -457.8, -4.3098e5, -0.0038, -188.5, -1.4212e5, 0.0, 1.0, 0.0,
            ],
        );
        let b = DMatrix::from_column_slice(3, 1, &[844.8, 273.63, 0.0]);
        (a, b)
    }

    fn hz(p: &[f64]) -> Vec<Complex<f64>> {
        p.iter()
            .map(|f| Complex::from(2.0 * std::f64::consts::PI * f))
            .collect()
    }

    fn assert_close(got: &DMatrix<f64>, expected: &[f64], rel: f64) {
        for (g, e) in got.iter().zip(expected) {
            assert!((g - e).abs() <= rel * e.abs(), "{got} vs {expected:?}");
        }
    }

    #[test]
    fn thesis_pole_placement_matches_python_control() {
        let (a, b) = thesis();
        let k = place(&a, &b, &hz(&[-30.0, -35.0, -40.0])).unwrap();
        assert_close(&k, &[4.89891688, -13.41494179, -558.47398664], 1e-7);
        let got = poles(&(&a - &b * &k));
        for (g, e) in got.iter().zip(hz(&[-40.0, -35.0, -30.0])) {
            assert!((g - e).norm() < 1e-8 * e.norm());
        }
    }

    #[test]
    fn thesis_lqr_matches_python_control() {
        let (a, b) = thesis();
        let q = DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(&[1.0, 0.1, 0.1]));
        let r = DMatrix::from_element(1, 1, q.norm());
        let design = lqr(&a, &b, &q, &r).unwrap();
        assert_close(&design.k, &[0.83469339, -0.09420479, -88.40898975], 1e-7);
        assert!(design.residual < 1e-12, "residual {}", design.residual);
    }

    #[test]
    fn observer_places_the_error_poles() {
        let (a, _) = thesis();
        let c = DMatrix::from_row_slice(1, 3, &[1.0, 0.0, 0.0]);
        let p = hz(&[-500.0, -520.0, -530.0]);
        let l = observer_gain(&a, &c, &p).unwrap();
        let got = poles(&(&a - &l * &c));
        let mut expected = p.clone();
        expected.sort_by(|x, y| x.re.total_cmp(&y.re));
        for (g, e) in got.iter().zip(expected) {
            assert!((g - e).norm() < 1e-7 * e.norm(), "{g} vs {e}");
        }
    }

    #[test]
    fn reference_gain_gives_unit_dc_gain() {
        let (a, b) = thesis();
        let c = DMatrix::from_row_slice(1, 3, &[1.0, 0.0, 0.0]);
        let d = DMatrix::zeros(1, 1);
        let k = place(&a, &b, &hz(&[-10.0, -15.0, -20.0])).unwrap();
        let n = reference_gain(&a, &b, &c, &d, &k).unwrap();
        let x = (&a - &b * &k).lu().solve(&(-(&b * n))).unwrap();
        assert!(((&c * x)[(0, 0)] - 1.0).abs() < 1e-10);
    }

    #[test]
    fn bad_requests_are_refused_with_reasons() {
        let (a, b) = thesis();
        assert!(matches!(
            place(&a, &b, &hz(&[-1.0, -2.0])),
            Err(DesignError::Dimension { what: "poles", .. })
        ));
        let unpaired = [
            Complex::new(-1.0, 1.0),
            Complex::from(-2.0),
            Complex::from(-3.0),
        ];
        assert!(matches!(
            place(&a, &b, &unpaired),
            Err(DesignError::BadPoles(_))
        ));
        let uncontrollable = DMatrix::from_column_slice(3, 1, &[0.0, 0.0, 0.0]);
        assert!(matches!(
            place(&a, &uncontrollable, &hz(&[-1.0, -2.0, -3.0])),
            Err(DesignError::Uncontrollable(_))
        ));
        let q = DMatrix::identity(3, 3);
        assert!(matches!(
            lqr(&a, &b, &q, &DMatrix::from_element(1, 1, 0.0)),
            Err(DesignError::BadWeight(_))
        ));
        // An unstable mode that the input cannot reach: not stabilisable.
        let a2 = DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, -1.0]);
        let b2 = DMatrix::from_column_slice(2, 1, &[0.0, 1.0]);
        let e = lqr(&a2, &b2, &DMatrix::identity(2, 2), &DMatrix::identity(1, 1));
        assert!(
            matches!(e, Err(DesignError::NoStabilizingSolution(_))),
            "{e:?}"
        );
    }
}
