//! Linear time-invariant models: state space and single-input single-output transfer functions.

use nalgebra::{Complex, DMatrix};

use crate::error::DesignError;

/// `x' = A x + B u`, `y = C x + D u` (continuous time, or discrete with `dt`).
#[derive(Clone, Debug, PartialEq)]
pub struct StateSpace {
    /// State matrix (n×n).
    pub a: DMatrix<f64>,
    /// Input matrix (n×m).
    pub b: DMatrix<f64>,
    /// Output matrix (p×n).
    pub c: DMatrix<f64>,
    /// Feedthrough (p×m).
    pub d: DMatrix<f64>,
    /// Sample time (s) of a discrete-time model; `None` for continuous time.
    pub dt: Option<f64>,
}

fn shape(m: &DMatrix<f64>) -> String {
    format!("{}x{}", m.nrows(), m.ncols())
}

fn check(
    what: &'static str,
    m: &DMatrix<f64>,
    rows: usize,
    cols: usize,
) -> Result<(), DesignError> {
    if m.nrows() != rows || m.ncols() != cols {
        return Err(DesignError::Dimension {
            what,
            expected: format!("{rows}x{cols}"),
            found: shape(m),
        });
    }
    if m.iter().any(|v| !v.is_finite()) {
        return Err(DesignError::NotFinite(what));
    }
    Ok(())
}

impl StateSpace {
    /// A continuous-time model, with every dimension and entry checked.
    pub fn new(
        a: DMatrix<f64>,
        b: DMatrix<f64>,
        c: DMatrix<f64>,
        d: DMatrix<f64>,
    ) -> Result<Self, DesignError> {
        let n = a.nrows();
        check("A", &a, n, n)?;
        check("B", &b, n, b.ncols())?;
        check("C", &c, c.nrows(), n)?;
        check("D", &d, c.nrows(), b.ncols())?;
        Ok(Self {
            a,
            b,
            c,
            d,
            dt: None,
        })
    }

    /// Number of states.
    pub fn order(&self) -> usize {
        self.a.nrows()
    }

    /// Response `C (sI − A)⁻¹ B + D` from input `input` to output `output` at complex `s`
    /// (continuous) or `z` (discrete).
    pub fn eval(&self, s: Complex<f64>, output: usize, input: usize) -> Complex<f64> {
        let n = self.order();
        let m = DMatrix::<Complex<f64>>::identity(n, n) * s - self.a.map(Complex::from);
        let rhs = self.b.column(input).map(Complex::from);
        let d = Complex::from(self.d[(output, input)]);
        match m.lu().solve(&rhs) {
            Some(x) => {
                (0..n)
                    .map(|j| Complex::from(self.c[(output, j)]) * x[j])
                    .sum::<Complex<f64>>()
                    + d
            }
            None => Complex::new(f64::INFINITY, 0.0),
        }
    }

    /// Frequency response of the single-input single-output path at `w` rad/s.
    pub fn freqresp(&self, w: f64) -> Complex<f64> {
        let s = match self.dt {
            None => Complex::new(0.0, w),
            Some(dt) => Complex::new(0.0, w * dt).exp(),
        };
        self.eval(s, 0, 0)
    }

    /// Steady-state gain of the single-input single-output path.
    pub fn dcgain(&self) -> f64 {
        let s = if self.dt.is_some() { 1.0 } else { 0.0 };
        self.eval(Complex::from(s), 0, 0).re
    }

    /// Whether the model has one input and one output.
    pub fn is_siso(&self) -> bool {
        self.b.ncols() == 1 && self.c.nrows() == 1
    }
}

/// Eigenvalues of a square matrix (the poles of a model with that state matrix).
pub fn poles(a: &DMatrix<f64>) -> Vec<Complex<f64>> {
    if a.nrows() == 0 {
        return Vec::new();
    }
    // Iteration-limited: nalgebra's unlimited Schur iteration can cycle on rare inputs.
    let Some(schur) = nalgebra::Schur::try_new(a.clone(), f64::EPSILON, 100_000) else {
        return vec![Complex::new(f64::NAN, f64::NAN); a.nrows()];
    };
    let mut p: Vec<Complex<f64>> = schur.complex_eigenvalues().iter().copied().collect();
    p.sort_by(|x, y| x.re.total_cmp(&y.re).then(x.im.total_cmp(&y.im)));
    p
}

/// A single-input single-output transfer function `num(s) / den(s)`, coefficients from the
/// highest power down (python-control's convention).
#[derive(Clone, Debug, PartialEq)]
pub struct TransferFunction {
    /// Numerator coefficients.
    pub num: Vec<f64>,
    /// Denominator coefficients (leading coefficient non-zero).
    pub den: Vec<f64>,
}

fn polymul(a: &[f64], b: &[f64]) -> Vec<f64> {
    let mut out = vec![0.0; a.len() + b.len() - 1];
    for (i, x) in a.iter().enumerate() {
        for (j, y) in b.iter().enumerate() {
            out[i + j] += x * y;
        }
    }
    out
}

fn polyval(p: &[f64], s: Complex<f64>) -> Complex<f64> {
    p.iter().fold(Complex::from(0.0), |acc, &c| acc * s + c)
}

impl TransferFunction {
    /// `num / den`; refuses an improper or empty function.
    pub fn new(num: Vec<f64>, den: Vec<f64>) -> Result<Self, DesignError> {
        let trim = |p: Vec<f64>| -> Vec<f64> {
            let first = p
                .iter()
                .position(|&c| c != 0.0)
                .unwrap_or(p.len().saturating_sub(1));
            p[first..].to_vec()
        };
        let (num, den) = (trim(num), trim(den));
        if den.is_empty() || den[0] == 0.0 {
            return Err(DesignError::Singular("transfer-function denominator"));
        }
        if num.len() > den.len() {
            return Err(DesignError::Dimension {
                what: "transfer-function numerator",
                expected: format!("degree <= {}", den.len() - 1),
                found: format!("degree {}", num.len() - 1),
            });
        }
        if num.iter().chain(&den).any(|c| !c.is_finite()) {
            return Err(DesignError::NotFinite("transfer function"));
        }
        Ok(Self { num, den })
    }

    /// The series connection `self · other`.
    pub fn series(&self, other: &TransferFunction) -> TransferFunction {
        TransferFunction {
            num: polymul(&self.num, &other.num),
            den: polymul(&self.den, &other.den),
        }
    }

    /// Value at complex `s`.
    pub fn eval(&self, s: Complex<f64>) -> Complex<f64> {
        polyval(&self.num, s) / polyval(&self.den, s)
    }

    /// A controllable-canonical state-space realisation.
    pub fn to_ss(&self) -> StateSpace {
        let n = self.den.len() - 1;
        let lead = self.den[0];
        let den: Vec<f64> = self.den.iter().map(|c| c / lead).collect();
        let mut num = vec![0.0; n + 1 - self.num.len()];
        num.extend(self.num.iter().map(|c| c / lead));
        let d = num[0];
        let mut a = DMatrix::zeros(n, n);
        for j in 0..n {
            a[(0, j)] = -den[j + 1];
        }
        for i in 1..n {
            a[(i, i - 1)] = 1.0;
        }
        let mut b = DMatrix::zeros(n, 1);
        if n > 0 {
            b[(0, 0)] = 1.0;
        }
        let c = DMatrix::from_fn(1, n, |_, j| num[j + 1] - d * den[j + 1]);
        StateSpace {
            a,
            b,
            c,
            d: DMatrix::from_element(1, 1, d),
            dt: None,
        }
    }
}

impl StateSpace {
    /// The feedback-free series connection `second ∘ self` (SISO): output of `self` into `second`.
    pub fn series(&self, second: &StateSpace) -> StateSpace {
        let (n1, n2) = (self.order(), second.order());
        let mut a = DMatrix::zeros(n1 + n2, n1 + n2);
        a.view_mut((0, 0), (n1, n1)).copy_from(&self.a);
        a.view_mut((n1, n1), (n2, n2)).copy_from(&second.a);
        a.view_mut((n1, 0), (n2, n1))
            .copy_from(&(&second.b * &self.c));
        let mut b = DMatrix::zeros(n1 + n2, self.b.ncols());
        b.view_mut((0, 0), (n1, self.b.ncols())).copy_from(&self.b);
        b.view_mut((n1, 0), (n2, self.b.ncols()))
            .copy_from(&(&second.b * &self.d));
        let mut c = DMatrix::zeros(second.c.nrows(), n1 + n2);
        c.view_mut((0, 0), (second.c.nrows(), n1))
            .copy_from(&(&second.d * &self.c));
        c.view_mut((0, n1), (second.c.nrows(), n2))
            .copy_from(&second.c);
        StateSpace {
            a,
            b,
            c,
            d: &second.d * &self.d,
            dt: self.dt,
        }
    }

    /// Unity negative feedback around a SISO loop `self`: `y = L/(1+L) r`.
    pub fn unity_feedback(&self) -> Result<StateSpace, DesignError> {
        let d = self.d[(0, 0)];
        if (1.0 + d).abs() < 1e-14 {
            return Err(DesignError::Singular("1 + D of the loop"));
        }
        let k = 1.0 / (1.0 + d);
        let a = &self.a - &self.b * &self.c * k;
        let b = &self.b * k;
        let c = &self.c * k;
        Ok(StateSpace {
            a,
            b,
            c,
            d: DMatrix::from_element(1, 1, d * k),
            dt: self.dt,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn transfer_function_realisation_has_the_same_response() {
        let tf = TransferFunction::new(vec![2.0, 3.0, 1.0], vec![1.0, 4.0, 5.0, 2.0]).unwrap();
        let ss = tf.to_ss();
        for w in [0.1, 1.0, 7.0] {
            let s = Complex::new(0.0, w);
            assert!((ss.eval(s, 0, 0) - tf.eval(s)).norm() < 1e-12);
        }
        let biproper = TransferFunction::new(vec![3.0, 1.0], vec![1.0, 2.0]).unwrap();
        let s = Complex::new(0.0, 2.0);
        assert!((biproper.to_ss().eval(s, 0, 0) - biproper.eval(s)).norm() < 1e-12);
    }

    #[test]
    fn series_and_feedback() {
        let g = TransferFunction::new(vec![1.0], vec![1.0, 1.0]).unwrap();
        let h = TransferFunction::new(vec![2.0], vec![1.0, 3.0]).unwrap();
        let s = Complex::new(0.0, 1.5);
        let both = g.to_ss().series(&h.to_ss());
        assert!((both.eval(s, 0, 0) - g.series(&h).eval(s)).norm() < 1e-12);
        let closed = both.unity_feedback().unwrap();
        let l = g.series(&h).eval(s);
        assert!((closed.eval(s, 0, 0) - l / (1.0 + l)).norm() < 1e-12);
    }

    #[test]
    fn wrong_sizes_are_named() {
        let e = StateSpace::new(
            DMatrix::zeros(2, 2),
            DMatrix::zeros(3, 1),
            DMatrix::zeros(1, 2),
            DMatrix::zeros(1, 1),
        );
        assert!(matches!(e, Err(DesignError::Dimension { what: "B", .. })));
    }
}
