//! Analysis: controllability and observability (PBH with SVD), gain and phase margins,
//! closed-loop bandwidth, and step-response metrics from a time series.

use nalgebra::{Complex, DMatrix};

use crate::discrete::{c2d, Discretization};
use crate::error::DesignError;
use crate::lti::{poles, StateSpace};

/// Result of a PBH rank test.
#[derive(Clone, Debug, PartialEq)]
pub struct RankTest {
    /// Whether `[A − λI, B]` has full row rank at every eigenvalue λ.
    pub full_rank: bool,
    /// The smallest relative singular value over the eigenvalues: how far from losing rank.
    pub margin: f64,
    /// The eigenvalue where that margin occurs.
    pub weakest_mode: Complex<f64>,
}

/// Relative threshold below which a singular value counts as zero.
const RANK_TOLERANCE: f64 = 1e-9;

/// Popov-Belevitch-Hautus test on the balanced pair: `(A, B)` is controllable iff
/// `[A − λI, B]` has full rank n for every eigenvalue λ of A. Balancing first (a diagonal
/// similarity by powers of two) keeps models with widely spread entries (the thesis's motor pole
/// and encoder filter) from the spurious rank loss Matlab's `ctrb` showed.
pub fn is_controllable(a: &DMatrix<f64>, b: &DMatrix<f64>) -> RankTest {
    let n = a.nrows();
    let mut a_bal = a.clone();
    let d = nalgebra::linalg::balancing::balance_parlett_reinsch(&mut a_bal);
    let b_bal = DMatrix::from_fn(n, b.ncols(), |i, j| b[(i, j)] / d[i]);
    let scale = a_bal.norm().max(b_bal.norm()).max(1e-300);
    let mut worst = RankTest {
        full_rank: true,
        margin: f64::INFINITY,
        weakest_mode: Complex::from(0.0),
    };
    for lambda in poles(&a_bal) {
        let smallest = smallest_pbh_singular_value(&a_bal, &b_bal, lambda) / scale;
        if smallest < worst.margin {
            worst.margin = smallest;
            worst.weakest_mode = lambda;
        }
    }
    worst.full_rank = n == 0 || worst.margin > RANK_TOLERANCE;
    worst
}

/// Smallest singular value of `[A − λI, B]`, through the real embedding
/// `[[Re, −Im], [Im, Re]]` (same singular values, each twice) and an iteration-limited SVD;
/// if that does not converge, from the eigenvalues of `M Mᵀ`.
fn smallest_pbh_singular_value(a: &DMatrix<f64>, b: &DMatrix<f64>, lambda: Complex<f64>) -> f64 {
    let (n, m) = (a.nrows(), b.ncols());
    let mut real = DMatrix::<f64>::zeros(2 * n, 2 * (n + m));
    for i in 0..n {
        for j in 0..n {
            let re = a[(i, j)] - if i == j { lambda.re } else { 0.0 };
            let im = if i == j { -lambda.im } else { 0.0 };
            real[(i, j)] = re;
            real[(n + i, n + m + j)] = re;
            real[(i, n + m + j)] = -im;
            real[(n + i, j)] = im;
        }
        for j in 0..m {
            real[(i, n + j)] = b[(i, j)];
            real[(n + i, 2 * n + m + j)] = b[(i, j)];
        }
    }
    let smallest = |v: &nalgebra::DVector<f64>| v.iter().copied().fold(f64::INFINITY, f64::min);
    match nalgebra::linalg::SVD::try_new(real.clone(), false, false, f64::EPSILON, 10_000) {
        Some(svd) => smallest(&svd.singular_values),
        None => nalgebra::SymmetricEigen::try_new(&real * real.transpose(), f64::EPSILON, 100_000)
            .map_or(0.0, |e| smallest(&e.eigenvalues).max(0.0).sqrt()),
    }
}

/// Observability of `(A, C)`: controllability of the dual `(Aᵀ, Cᵀ)`.
pub fn is_observable(a: &DMatrix<f64>, c: &DMatrix<f64>) -> RankTest {
    is_controllable(&a.transpose(), &c.transpose())
}

/// Stability margins of a SISO loop transfer `L`, as python-control's `margin` reports them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Margins {
    /// Gain margin (absolute, not dB) at the phase crossover closest to |L| = 1; ∞ if none.
    pub gain_margin: f64,
    /// Phase margin (deg) at the gain crossover with the smallest |margin|; ∞ if none.
    pub phase_margin_deg: f64,
    /// Phase-crossover frequency (rad/s) of the gain margin; NaN if none.
    pub phase_crossover: f64,
    /// Gain-crossover frequency (rad/s) of the phase margin; NaN if none.
    pub gain_crossover: f64,
}

/// A log-spaced frequency grid spanning the model's dynamics (a discrete pole `z` counts at
/// its continuous equivalent `|ln z| / dt`).
fn frequency_grid(sys: &StateSpace, points: usize) -> Vec<f64> {
    let mags: Vec<f64> = poles(&sys.a)
        .iter()
        .map(|p| match sys.dt {
            None => p.norm(),
            Some(dt) => p.ln().norm() / dt,
        })
        .filter(|m| m.is_finite() && *m > 0.0)
        .collect();
    let lo = mags.iter().copied().fold(f64::INFINITY, f64::min).min(1.0) * 1e-3;
    let hi = mags.iter().copied().fold(0.0, f64::max).max(1.0) * 1e3;
    let hi = match sys.dt {
        Some(dt) => hi.min(std::f64::consts::PI / dt),
        None => hi,
    };
    let (l0, l1) = (lo.log10(), hi.log10());
    (0..points)
        .map(|k| 10f64.powf(l0 + (l1 - l0) * k as f64 / (points - 1) as f64))
        .collect()
}

/// Root of `f` in `[lo, hi]` where `f` changes sign (bisection to full precision).
fn bisect(f: impl Fn(f64) -> f64, mut lo: f64, mut hi: f64) -> f64 {
    let mut f_lo = f(lo);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        let f_mid = f(mid);
        if (f_mid > 0.0) == (f_lo > 0.0) {
            lo = mid;
            f_lo = f_mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// All sign changes of `f` on the grid, refined.
fn crossings(grid: &[f64], f: impl Fn(f64) -> f64 + Copy) -> Vec<f64> {
    let values: Vec<f64> = grid.iter().map(|&w| f(w)).collect();
    (1..grid.len())
        .filter(|&k| {
            values[k - 1].is_finite()
                && values[k].is_finite()
                && (values[k - 1] > 0.0) != (values[k] > 0.0)
        })
        .map(|k| bisect(f, grid[k - 1], grid[k]))
        .collect()
}

/// Frequency-grid points of [`margin`] and [`bandwidth`]: fine enough for any lightly damped
/// mode in the models here; a study of thousands of runs may use fewer with the `_on` variants.
pub const GRID_POINTS: usize = 20_000;

/// Gain and phase margins of the loop transfer `sys` (SISO).
pub fn margin(sys: &StateSpace) -> Margins {
    margin_on(sys, GRID_POINTS)
}

/// [`margin`] with crossings searched on `points` log-spaced frequencies, then refined to full
/// precision.
pub fn margin_on(sys: &StateSpace, points: usize) -> Margins {
    let grid = frequency_grid(sys, points);
    let l = |w: f64| sys.freqresp(w);
    let mut phase_crossings: Vec<f64> = crossings(&grid, |w| l(w).im)
        .into_iter()
        .filter(|&w| l(w).re <= 0.0)
        .collect();
    let dc = l(0.0);
    if dc.re.is_finite() && dc.re < 0.0 && dc.im.abs() <= 1e-12 * dc.re.abs() {
        phase_crossings.insert(0, 0.0);
    }
    let gain_crossings = crossings(&grid, |w| l(w).norm() - 1.0);
    let (gain_margin, phase_crossover) = phase_crossings
        .iter()
        .map(|&w| (1.0 / l(w).norm(), w))
        .min_by(|x, y| x.0.ln().abs().total_cmp(&y.0.ln().abs()))
        .unwrap_or((f64::INFINITY, f64::NAN));
    let (phase_margin_deg, gain_crossover) = gain_crossings
        .iter()
        .map(|&w| (l(w).arg().to_degrees().rem_euclid(360.0) - 180.0, w))
        .min_by(|x, y| x.0.abs().total_cmp(&y.0.abs()))
        .unwrap_or((f64::INFINITY, f64::NAN));
    Margins {
        gain_margin,
        phase_margin_deg,
        phase_crossover,
        gain_crossover,
    }
}

/// First frequency (rad/s) where the gain falls `db_drop` dB (a negative number, −3 for the
/// −3 dB bandwidth) below the DC gain; NaN if it never does within the model's range.
pub fn bandwidth(sys: &StateSpace, db_drop: f64) -> f64 {
    bandwidth_on(sys, db_drop, GRID_POINTS)
}

/// [`bandwidth`] with the crossing searched on `points` log-spaced frequencies, then refined.
pub fn bandwidth_on(sys: &StateSpace, db_drop: f64, points: usize) -> f64 {
    let dc = sys.dcgain().abs();
    let level = |w: f64| 20.0 * (sys.freqresp(w).norm() / dc).log10() - db_drop;
    let grid = frequency_grid(sys, points);
    crossings(&grid, level)
        .into_iter()
        .next()
        .unwrap_or(f64::NAN)
}

/// Step-response metrics, as python-control's `step_info` computes them from a time series.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepInfo {
    /// Time from first reaching 10 % to first reaching 90 % of the final value (s).
    pub rise_time: f64,
    /// Time after which the response stays within 2 % of the final value (s).
    pub settling_time: f64,
    /// Peak overshoot above the final value (%).
    pub overshoot_percent: f64,
    /// Largest |y|.
    pub peak: f64,
    /// Time of the peak (s).
    pub peak_time: f64,
    /// The final value used.
    pub steady_state: f64,
}

/// Metrics of a step response `y(t)` against `final_value` (the last sample when `None`):
/// sample-exact like python-control (the first sample at or past each level counts).
pub fn step_info(t: &[f64], y: &[f64], final_value: Option<f64>) -> Option<StepInfo> {
    if t.len() != y.len() || t.is_empty() {
        return None;
    }
    let inf = final_value.unwrap_or(*y.last()?);
    if !inf.is_finite() || inf == 0.0 {
        return None;
    }
    let sgn = inf.signum();
    let first_at = |level: f64| y.iter().position(|&v| sgn * (v - level * inf) >= 0.0);
    let rise_time = match (first_at(0.1), first_at(0.9)) {
        (Some(lo), Some(hi)) => t[hi] - t[lo],
        _ => f64::NAN,
    };
    let settled = y
        .iter()
        .rposition(|&v| (v / inf - 1.0).abs() >= 0.02)
        .map_or(0, |k| k + 1);
    let settling_time = t.get(settled).copied().unwrap_or(f64::NAN);
    let y_os = y.iter().map(|&v| sgn * v).fold(f64::NEG_INFINITY, f64::max);
    let dy = y_os.abs() - inf.abs();
    let overshoot_percent = if dy > 0.0 {
        (100.0 * dy / inf).abs()
    } else {
        0.0
    };
    let (peak_index, peak) =
        y.iter()
            .map(|v| v.abs())
            .enumerate()
            .fold((0, f64::NEG_INFINITY), |best, (k, v)| {
                if v > best.1 {
                    (k, v)
                } else {
                    best
                }
            });
    Some(StepInfo {
        rise_time,
        settling_time,
        overshoot_percent,
        peak,
        peak_time: t[peak_index],
        steady_state: inf,
    })
}

/// Unit-step response of a SISO model sampled every `dt` seconds up to `t_end` (exact at the
/// samples: the step is constant, so the zero-order-hold discretisation is exact).
pub fn step_response(
    sys: &StateSpace,
    t_end: f64,
    dt: f64,
) -> Result<(Vec<f64>, Vec<f64>), DesignError> {
    let d = c2d(sys, dt, Discretization::Zoh)?;
    let steps = (t_end / dt).round() as usize;
    let mut x = DMatrix::zeros(sys.order(), 1);
    let (mut t, mut y) = (Vec::with_capacity(steps + 1), Vec::with_capacity(steps + 1));
    for k in 0..=steps {
        t.push(k as f64 * dt);
        y.push((&d.c * &x)[(0, 0)] + d.d[(0, 0)]);
        x = &d.a * &x + &d.b;
    }
    Ok((t, y))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lti::TransferFunction;

    #[test]
    fn pbh_finds_the_uncontrollable_mode() {
        let a = DMatrix::from_row_slice(2, 2, &[-1.0, 0.0, 0.0, -2.0]);
        let b = DMatrix::from_column_slice(2, 1, &[1.0, 0.0]);
        let test = is_controllable(&a, &b);
        assert!(!test.full_rank);
        assert!((test.weakest_mode.re + 2.0).abs() < 1e-12);
        assert!(is_controllable(&a, &DMatrix::from_column_slice(2, 1, &[1.0, 1.0])).full_rank);
    }

    #[test]
    fn margins_of_a_textbook_loop() {
        // L = 4 / (s + 1)^3: phase crossover at sqrt(3) rad/s, |L| = 0.5 there: GM = 2.
        let l = TransferFunction::new(vec![4.0], vec![1.0, 3.0, 3.0, 1.0])
            .unwrap()
            .to_ss();
        let m = margin(&l);
        assert!((m.gain_margin - 2.0).abs() < 1e-9, "{m:?}");
        assert!((m.phase_crossover - 3f64.sqrt()).abs() < 1e-9);
        let wc = (4f64.powf(2.0 / 3.0) - 1.0).sqrt();
        assert!((m.gain_crossover - wc).abs() < 1e-9);
        let pm = 180.0 - 3.0 * wc.atan().to_degrees();
        assert!((m.phase_margin_deg - pm).abs() < 1e-7);
    }

    #[test]
    fn bandwidth_of_a_first_order_lag() {
        let g = TransferFunction::new(vec![5.0], vec![0.1, 1.0])
            .unwrap()
            .to_ss();
        let wb = bandwidth(&g, -3.0);
        let exact = 10.0 * (10f64.powf(0.3) - 1.0).sqrt();
        assert!((wb - exact).abs() < 1e-9 * exact);
    }

    #[test]
    fn step_response_of_a_first_order_lag_is_exact() {
        let g = TransferFunction::new(vec![2.0], vec![1.0, 1.0])
            .unwrap()
            .to_ss();
        let (t, y) = step_response(&g, 3.0, 0.01).unwrap();
        for (t, y) in t.iter().zip(&y) {
            assert!((y - 2.0 * (1.0 - (-t).exp())).abs() < 1e-12);
        }
    }

    #[test]
    fn step_info_of_a_sampled_response() {
        let t: Vec<f64> = (0..1001).map(|k| k as f64 * 0.01).collect();
        let y: Vec<f64> = t.iter().map(|t| 2.0 * (1.0 - (-t).exp())).collect();
        let info = step_info(&t, &y, Some(2.0)).unwrap();
        assert!((info.rise_time - (9f64.ln())).abs() < 0.011);
        assert!((info.settling_time - 50f64.ln()).abs() < 0.011);
        assert_eq!(info.overshoot_percent, 0.0);
    }
}
