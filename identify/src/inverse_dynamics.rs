//! The rigid body by inverse-dynamics least squares, the robotics standard: the drive torque a
//! record's command asks for equals `J α + b ω + c sign ω + d`, linear in the inertia, the
//! viscous and Coulomb friction (each direction's, when asked) and a constant torque offset.
//! The rate and its derivative come from the record through one zero-phase low-pass, and the
//! torque goes through the same filter, so filtering biases none of the terms. It needs no
//! simulation: a drive inside a position loop, whose open-loop replay drifts away, gets its
//! parameters from the same equation, and the equation's error does not accumulate.
//!
//! Uncertainty: the covariance σ² (XᵀX)⁻¹ of the least squares, inflated for the residual's
//! colour by its integrated autocorrelation time ([`measured::spectral::integrated_autocorrelation`]):
//! filtered residuals are strongly correlated, and counting them as independent would claim
//! intervals many times too narrow. 95 % intervals are ±1.96 standard deviations.

use nalgebra::{DMatrix, DVector};

/// What the record gives.
#[derive(Clone, Copy, Debug)]
pub struct Data<'a> {
    /// Sample times (s), uniform.
    pub time: &'a [f64],
    /// The drive torque the command asks for at each sample (N·m), as the model's amplifier and
    /// motor constants turn the command into torque (with a voltage amplifier, before the
    /// back-EMF, which is then part of the viscous term).
    pub torque: &'a [f64],
    /// The measured rate (rad/s).
    pub rate: &'a [f64],
}

/// How to set the regression up.
#[derive(Clone, Copy, Debug)]
pub struct Options {
    /// Separate Coulomb and viscous friction for the negative direction.
    pub asymmetric: bool,
    /// Corner of the zero-phase low-pass (Hz); `None` for a twentieth of the sample rate.
    pub corner_hz: Option<f64>,
}

/// One estimated coefficient.
#[derive(Clone, Debug, PartialEq)]
pub struct Coefficient {
    /// `inertia`, `viscous`, `coulomb`, `viscous_neg`, `coulomb_neg`, `offset`.
    pub name: &'static str,
    /// The estimate (SI).
    pub value: f64,
    /// Its standard deviation.
    pub std: f64,
}

/// The estimate with what the data say of it.
#[derive(Clone, Debug, PartialEq)]
pub struct Estimate {
    /// The coefficients.
    pub coefficients: Vec<Coefficient>,
    /// Their correlation matrix, in the same order.
    pub correlation: DMatrix<f64>,
    /// Condition number of the regressors scaled to unit norm.
    pub condition: f64,
    /// Samples used (sliding, away from the ends).
    pub samples: usize,
    /// Integrated autocorrelation time of the residual (samples).
    pub residual_correlation_samples: f64,
    /// How much of the torque's variance the equation explains (%), the equation-error fit.
    pub fit_percent: f64,
}

impl Estimate {
    /// The coefficient called `name`.
    pub fn get(&self, name: &str) -> Option<&Coefficient> {
        self.coefficients.iter().find(|c| c.name == name)
    }
}

/// A second-order Butterworth low-pass run forwards and backwards (zero phase, like MATLAB's
/// `filtfilt`), with the ends started at their first values.
pub fn zero_phase_lowpass(x: &[f64], corner_hz: f64, fs: f64) -> Vec<f64> {
    let k = (std::f64::consts::PI * corner_hz / fs).tan();
    let q = std::f64::consts::SQRT_2;
    let norm = 1.0 / (1.0 + q * k + k * k);
    let b = [k * k * norm, 2.0 * k * k * norm, k * k * norm];
    let a = [2.0 * (k * k - 1.0) * norm, (1.0 - q * k + k * k) * norm];
    let pass = |input: &[f64]| -> Vec<f64> {
        let mut out = vec![0.0; input.len()];
        let first = input.first().copied().unwrap_or(0.0);
        let (mut x1, mut x2, mut y1, mut y2) = (first, first, first, first);
        for (o, &x) in out.iter_mut().zip(input) {
            let y = b[0] * x + b[1] * x1 + b[2] * x2 - a[0] * y1 - a[1] * y2;
            x2 = x1;
            x1 = x;
            y2 = y1;
            y1 = y;
            *o = y;
        }
        out
    };
    let forward = pass(x);
    let mut backward = pass(&forward.iter().rev().copied().collect::<Vec<_>>());
    backward.reverse();
    backward
}

/// The derivative of `x` sampled at `time` by central differences (one-sided at the ends): a
/// rate from an angle, an acceleration from a rate.
pub fn central_difference(time: &[f64], x: &[f64]) -> Vec<f64> {
    let n = x.len();
    (0..n)
        .map(|k| {
            let (a, b) = (k.saturating_sub(1), (k + 1).min(n - 1));
            (x[b] - x[a]) / (time[b] - time[a])
        })
        .collect()
}

/// One record's filtered signals, ready for the regression.
struct Filtered {
    rate: Vec<f64>,
    accel: Vec<f64>,
    torque: Vec<f64>,
    forward_rate: Vec<f64>,
    backward_rate: Vec<f64>,
    forward_sign: Vec<f64>,
    backward_sign: Vec<f64>,
    /// The sliding samples away from the filter's start-up at either end.
    used: Vec<usize>,
}

impl Filtered {
    fn new(data: &Data, corner_hz: Option<f64>) -> Result<Self, String> {
        let n = data.time.len();
        if n < 50 || data.torque.len() != n || data.rate.len() != n {
            return Err("too few samples for inverse dynamics".into());
        }
        let dt = (data.time[n - 1] - data.time[0]) / (n - 1) as f64;
        let fs = 1.0 / dt;
        let corner = corner_hz.unwrap_or(fs / 20.0);
        let filter = |x: &[f64]| zero_phase_lowpass(x, corner, fs);
        let mapped =
            |f: fn(f64) -> f64| filter(&data.rate.iter().map(|w| f(*w)).collect::<Vec<_>>());
        let rate = filter(data.rate);
        let accel = central_difference(data.time, &rate);
        let fastest = rate.iter().fold(0.0f64, |m, w| m.max(w.abs()));
        // Near standstill the load may be stuck, where the equation does not hold.
        let edge = ((fs / corner) as usize * 2).min(n / 10);
        let used = (edge..n.saturating_sub(edge))
            .filter(|&k| rate[k].abs() > 0.02 * fastest)
            .collect();
        Ok(Self {
            torque: filter(data.torque),
            forward_rate: mapped(|w| w.max(0.0)),
            backward_rate: mapped(|w| w.min(0.0)),
            forward_sign: mapped(|w| if w > 0.0 { 1.0 } else { 0.0 }),
            backward_sign: mapped(|w| if w < 0.0 { -1.0 } else { 0.0 }),
            rate,
            accel,
            used,
        })
    }

    /// The regressor called `name` at sample `k`.
    fn column(&self, name: &str, asymmetric: bool, k: usize) -> f64 {
        match name {
            "inertia" => self.accel[k],
            "viscous" if asymmetric => self.forward_rate[k],
            "viscous" => self.rate[k],
            "coulomb" if asymmetric => self.forward_sign[k],
            "coulomb" => self.forward_sign[k] + self.backward_sign[k],
            "viscous_neg" => self.backward_rate[k],
            "coulomb_neg" => self.backward_sign[k],
            _ => 1.0,
        }
    }
}

/// The coefficients the `records` determine: inertia, viscous and Coulomb friction, each
/// direction's with `asymmetric` options and motion both ways, a torque offset where it can be
/// told from Coulomb friction.
fn coefficient_names(records: &[Filtered], options: &Options) -> Vec<&'static str> {
    let moves = |forward: bool| {
        records
            .iter()
            .any(|r| r.used.iter().any(|&k| (r.rate[k] > 0.0) == forward))
    };
    let both_ways = moves(true) && moves(false);
    let mut names: Vec<&'static str> = vec!["inertia", "viscous", "coulomb"];
    if options.asymmetric && both_ways {
        names.extend(["viscous_neg", "coulomb_neg"]);
    }
    let asymmetric = names.contains(&"coulomb_neg");
    // A constant torque offset is told from Coulomb friction only by motion both ways, and only
    // when friction is the same both ways: otherwise each direction's Coulomb friction absorbs
    // it (forward c + d, backward c⁻ − d), which is all such data determine.
    if both_ways && !asymmetric {
        names.push("offset");
    }
    names
}

/// The least-squares rigid body of the records `data`, fitted together (each filtered alone).
pub fn estimate(data: &[Data], options: &Options) -> Result<Estimate, String> {
    let records: Vec<Filtered> = data
        .iter()
        .map(|d| Filtered::new(d, options.corner_hz))
        .collect::<Result<_, _>>()?;
    let names = coefficient_names(&records, options);
    let asymmetric = names.contains(&"coulomb_neg");
    let p = names.len();
    let rows: Vec<(&Filtered, usize)> = records
        .iter()
        .flat_map(|r| r.used.iter().map(move |&k| (r, k)))
        .collect();
    if rows.len() < 10 * p {
        return Err(format!(
            "{} sliding samples: too few for {p} coefficients",
            rows.len()
        ));
    }
    let x = DMatrix::from_fn(rows.len(), p, |i, c| {
        rows[i].0.column(names[c], asymmetric, rows[i].1)
    });
    let y = DVector::from_iterator(rows.len(), rows.iter().map(|(r, k)| r.torque[*k]));
    // Solve on unit-norm columns: the scales (kg·m² against N·m) differ by orders of magnitude.
    let scale: Vec<f64> = (0..p)
        .map(|c| x.column(c).norm().max(f64::MIN_POSITIVE))
        .collect();
    let xs = DMatrix::from_fn(rows.len(), p, |r, c| x[(r, c)] / scale[c]);
    let svd = xs.clone().svd(true, true);
    let singular = &svd.singular_values;
    let condition = singular.max() / singular.min().max(f64::MIN_POSITIVE);
    let theta_s = svd
        .solve(&y, 1e-12 * singular.max())
        .map_err(|e| format!("inverse dynamics: {e}"))?;
    let residual = &y - &xs * &theta_s;
    let m = rows.len() as f64;
    let sigma2 = residual.norm_squared() / (m - p as f64).max(1.0);
    let inflation = measured::spectral::integrated_autocorrelation(residual.as_slice());
    let information = xs.transpose() * &xs;
    let inverse = information
        .try_inverse()
        .ok_or("inverse dynamics: the regressors are collinear")?;
    let covariance = inverse * (sigma2 * inflation.max(1.0));
    let coefficients = names
        .iter()
        .enumerate()
        .map(|(c, &name)| Coefficient {
            name,
            value: theta_s[c] / scale[c],
            std: covariance[(c, c)].sqrt() / scale[c],
        })
        .collect();
    let correlation = DMatrix::from_fn(p, p, |i, j| {
        covariance[(i, j)] / (covariance[(i, i)] * covariance[(j, j)]).sqrt()
    });
    let mean = y.mean();
    let spread: f64 = y.iter().map(|v| (v - mean).powi(2)).sum();
    Ok(Estimate {
        coefficients,
        correlation,
        condition,
        samples: rows.len(),
        residual_correlation_samples: inflation,
        fit_percent: 100.0
            * (1.0 - (residual.norm_squared() / spread.max(f64::MIN_POSITIVE)).sqrt()),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A drive J ω' = τ − b ω − c sign ω − d simulated finely, with rate noise: the estimate
    /// recovers each coefficient inside its interval, and the interval is honest in size.
    fn simulate(asymmetric: bool, noise: f64) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let (j, b, c, bn, cn, d) = (2e-3, 0.01, 0.05, 0.02, 0.08, 0.01);
        let dt = 1e-3;
        let mut w: f64 = 0.0;
        let mut seed = 99u64;
        let (mut t, mut tau, mut rate) = (Vec::new(), Vec::new(), Vec::new());
        for k in 0..20_000 {
            let time = k as f64 * dt;
            let u = 0.4 * (time * 0.7).sin() + 0.2 * (time * 2.3).sin();
            for _ in 0..10 {
                let (bb, cc) = if asymmetric && w < 0.0 {
                    (bn, cn)
                } else {
                    (b, c)
                };
                let friction = bb * w + cc * w.signum() + d;
                w += (u - friction) / j * dt / 10.0;
            }
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1);
            let e = ((seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * noise * 3.46;
            t.push(time);
            tau.push(u);
            rate.push(w + e);
        }
        (t, tau, rate)
    }

    fn fitted(t: &[f64], tau: &[f64], rate: &[f64], asymmetric: bool) -> Estimate {
        let data = Data {
            time: t,
            torque: tau,
            rate,
        };
        let options = Options {
            asymmetric,
            corner_hz: None,
        };
        estimate(&[data], &options).unwrap()
    }

    #[test]
    fn recovers_inertia_friction_and_offset_with_intervals() {
        for asymmetric in [false, true] {
            let (t, tau, rate) = simulate(asymmetric, 0.05);
            let est = fitted(&t, &tau, &rate, asymmetric);
            // Asymmetric: each direction's Coulomb friction carries the offset.
            let truth: &[(&str, f64)] = if asymmetric {
                &[("inertia", 2e-3), ("viscous", 0.01), ("coulomb", 0.06)]
            } else {
                &[
                    ("inertia", 2e-3),
                    ("viscous", 0.01),
                    ("coulomb", 0.05),
                    ("offset", 0.01),
                ]
            };
            for &(name, value) in truth {
                let c = est.get(name).unwrap();
                assert!(
                    (c.value / value - 1.0).abs() < 0.05,
                    "{asymmetric} {name}: {c:?}"
                );
                assert!(c.std < 0.05 * value, "{name}: {c:?}");
            }
            if asymmetric {
                let c = est.get("coulomb_neg").unwrap();
                assert!((c.value / 0.07 - 1.0).abs() < 0.05, "{c:?}");
                assert!(est.get("offset").is_none());
                assert!((est.get("viscous_neg").unwrap().value / 0.02 - 1.0).abs() < 0.05);
            }
            assert!(est.fit_percent > 90.0, "{}", est.fit_percent);
        }
    }

    #[test]
    fn one_way_motion_cannot_tell_an_offset_from_coulomb_friction() {
        let (t, tau, rate) = simulate(false, 0.01);
        let tau: Vec<f64> = tau.iter().map(|u| u.abs() + 0.1).collect();
        let rate: Vec<f64> = rate.iter().map(|w| w.abs() + 1.0).collect();
        let est = fitted(&t, &tau, &rate, true);
        let names: Vec<&str> = est.coefficients.iter().map(|c| c.name).collect();
        assert_eq!(names, ["inertia", "viscous", "coulomb"]);
    }

    #[test]
    fn the_zero_phase_filter_keeps_a_slow_sine_in_phase() {
        let x: Vec<f64> = (0..4000).map(|k| (k as f64 * 1e-3 * 6.0).sin()).collect();
        let y = zero_phase_lowpass(&x, 50.0, 1000.0);
        for k in 500..3500 {
            assert!((x[k] - y[k]).abs() < 1e-3, "{k}");
        }
    }
}
