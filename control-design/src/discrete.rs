//! Discretisation of continuous-time models for a DSP running at a fixed sample time.

use nalgebra::DMatrix;

use crate::error::DesignError;
use crate::lti::StateSpace;

/// How to discretise.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Discretization {
    /// Zero-order hold on the input: exact for piecewise-constant inputs.
    Zoh,
    /// Tustin (bilinear), optionally pre-warped to be exact at `prewarp` rad/s.
    Tustin {
        /// Frequency (rad/s) at which the discrete response matches the continuous one.
        prewarp: Option<f64>,
    },
}

/// Discretise `sys` with sample time `ts` (s); the same matrices as python-control's
/// `sample_system` (scipy's `cont2discrete` for Tustin, with its pre-warping).
pub fn c2d(sys: &StateSpace, ts: f64, method: Discretization) -> Result<StateSpace, DesignError> {
    if !(ts.is_finite() && ts > 0.0) {
        return Err(DesignError::NotFinite(
            "sample time (must be a finite positive number)",
        ));
    }
    let (n, m) = (sys.order(), sys.b.ncols());
    let (a, b, c, d) = match method {
        Discretization::Zoh => {
            let mut aug = DMatrix::zeros(n + m, n + m);
            aug.view_mut((0, 0), (n, n)).copy_from(&(&sys.a * ts));
            aug.view_mut((0, n), (n, m)).copy_from(&(&sys.b * ts));
            let e = aug.exp();
            (
                e.view((0, 0), (n, n)).into_owned(),
                e.view((0, n), (n, m)).into_owned(),
                sys.c.clone(),
                sys.d.clone(),
            )
        }
        Discretization::Tustin { prewarp } => {
            let dt = match prewarp {
                Some(w) if w > 0.0 && w * ts < std::f64::consts::PI => {
                    2.0 * (w * ts / 2.0).tan() / w
                }
                Some(w) => {
                    return Err(DesignError::BadPoles(format!(
                        "pre-warp frequency {w} rad/s must be in (0, pi/ts)"
                    )))
                }
                None => ts,
            };
            let id = DMatrix::<f64>::identity(n, n);
            let ima = &id - &sys.a * (0.5 * dt);
            let inv = ima
                .try_inverse()
                .ok_or(DesignError::Singular("I − A·T/2 (Tustin)"))?;
            let ad = &inv * (&id + &sys.a * (0.5 * dt));
            let bd = &inv * &sys.b * dt;
            let cd = &sys.c * &inv;
            let dd = &sys.d + &sys.c * &bd * 0.5;
            (ad, bd, cd, dd)
        }
    };
    Ok(StateSpace {
        a,
        b,
        c,
        d,
        dt: Some(ts),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lti::TransferFunction;
    use nalgebra::Complex;

    #[test]
    fn zoh_of_an_integrator_is_exact() {
        let g = TransferFunction::new(vec![1.0], vec![1.0, 0.0])
            .unwrap()
            .to_ss();
        let gd = c2d(&g, 0.1, Discretization::Zoh).unwrap();
        assert!((gd.a[(0, 0)] - 1.0).abs() < 1e-15);
        assert!((gd.b[(0, 0)] * gd.c[(0, 0)] - 0.1).abs() < 1e-15);
    }

    #[test]
    fn prewarped_tustin_is_exact_at_the_warp_frequency() {
        let g = TransferFunction::new(vec![100.0], vec![1.0, 2.0, 100.0])
            .unwrap()
            .to_ss();
        let w = 9.0;
        let gd = c2d(&g, 0.05, Discretization::Tustin { prewarp: Some(w) }).unwrap();
        let exact = g.eval(Complex::new(0.0, w), 0, 0);
        assert!((gd.freqresp(w) - exact).norm() < 1e-10 * exact.norm());
    }
}
