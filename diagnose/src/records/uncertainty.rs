//! What the data say of calibrated values: standard deviations, 95 % intervals, correlations,
//! the condition number, and which values the data cannot separate. For the output-error fit,
//! from the Jacobian of the replays' weighted residuals (central differences through the FMUs)
//! and the residual's variance, inflated for its colour by the residual's integrated
//! autocorrelation time τ (1 + 2 Σ ρ_k over the initial positive sequence of its
//! autocorrelations): σ² τ (JᵀJ)⁻¹. A residual that model error makes slow (a steady rate a
//! little off for seconds) carries few independent samples, and the intervals say so.

use gimbal_physics::PlantParam;
use nalgebra::{DMatrix, DVector};
use serde::Serialize;

use super::experiment::Experiment;
use gimbal_sim::cosim::Fmus;
use gimbal_sim::error::Result;
use gimbal_sim::parameters::named;

/// Correlation above which two values are reported as determined only together.
const COLLINEAR: f64 = 0.99;

/// One calibrated value with its uncertainty, as the JSON reports every calibrated parameter.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Uncertain {
    /// The plant parameter.
    pub name: String,
    /// Its value (SI).
    pub value: f64,
    /// Standard deviation.
    pub std: f64,
    /// 95 % interval.
    pub ci95: [f64; 2],
    /// Whether the data determine it: its interval excludes zero and no other value correlates
    /// with it beyond 0.99.
    pub identifiable: bool,
}

/// Calibrated values and what the data say of them.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Uncertainty {
    /// The values.
    pub parameters: Vec<Uncertain>,
    /// Their correlation matrix, in the same order.
    pub correlation: Vec<Vec<f64>>,
    /// Condition number of the (column-scaled) problem.
    pub condition_number: f64,
    /// Integrated autocorrelation time of the residual (samples): the colour the intervals
    /// allow for, the factor on the variance independent residuals would give.
    pub residual_correlation_samples: f64,
    /// What cannot be told apart, in words.
    pub not_identifiable: Vec<String>,
}

impl Uncertainty {
    /// From values, their covariance, the condition number and the residual's colour.
    pub fn new(
        names: Vec<String>,
        values: &[f64],
        covariance: &DMatrix<f64>,
        condition_number: f64,
        residual_correlation_samples: f64,
    ) -> Self {
        let n = names.len();
        let correlation = DMatrix::from_fn(n, n, |i, j| {
            let scale = (covariance[(i, i)] * covariance[(j, j)]).sqrt();
            match (i == j, scale.is_finite()) {
                (true, _) => 1.0,
                (false, true) => covariance[(i, j)] / scale.max(f64::MIN_POSITIVE),
                // A value without a finite deviation correlates with nothing.
                (false, false) => 0.0,
            }
        });
        let mut not_identifiable = Vec::new();
        for i in 0..n {
            for j in i + 1..n {
                let r = correlation[(i, j)];
                if r.abs() > COLLINEAR {
                    not_identifiable.push(format!(
                        "{} and {} are determined only together (correlation {r:.3}): the data give a combination of them",
                        names[i], names[j]
                    ));
                }
            }
        }
        let parameters: Vec<Uncertain> = names
            .into_iter()
            .enumerate()
            .map(|(i, name)| {
                let (value, std) = (values[i], covariance[(i, i)].max(0.0).sqrt());
                let ci95 = [value - 1.96 * std, value + 1.96 * std];
                let collinear = (0..n).any(|j| j != i && correlation[(i, j)].abs() > COLLINEAR);
                let spans_zero = ci95[0] * ci95[1] <= 0.0 || !std.is_finite();
                if !std.is_finite() {
                    not_identifiable.push(format!("{name}: the records do not depend on it"));
                } else if spans_zero {
                    not_identifiable.push(format!(
                        "{name}: its 95 % interval [{:.4e}, {:.4e}] spans zero",
                        ci95[0], ci95[1]
                    ));
                }
                Uncertain {
                    name,
                    value,
                    std,
                    ci95,
                    identifiable: !collinear && !spans_zero,
                }
            })
            .collect();
        Self {
            parameters,
            correlation: (0..n)
                .map(|i| (0..n).map(|j| correlation[(i, j)]).collect())
                .collect(),
            condition_number,
            residual_correlation_samples,
            not_identifiable,
        }
    }
}

/// Every record's weighted residuals, (y − ŷ)/σ per signal, one after the other.
fn weighted_residuals(
    experiments: &[Experiment],
    fmus: &Fmus,
    controller: &[(String, f64)],
    plant: &[(String, f64)],
) -> Result<Vec<f64>> {
    let mut out = Vec::new();
    for e in experiments {
        out.extend(e.weighted_residuals(&e.replay(fmus, controller, plant)?));
    }
    Ok(out)
}

/// The size a parameter's finite-difference step is a thousandth of, where its own value is
/// smaller: a bias is additive, and one of a few microamps would step across no breakaway, so
/// the derivative would come from the kink of one stick-slip event alone (SI).
fn step_scale(param: PlantParam, p: &gimbal_physics::DriveParams) -> f64 {
    match param {
        PlantParam::CurrentBias => p.breakaway_torque() / (p.drive_ratio * p.kt),
        _ => 1e-9,
    }
    .max(1e-9)
}

/// The uncertainty of the output-error fit's values `fitted` (numerical plant parameters) at
/// the calibrated plant `calibrated`; `None` when there is nothing to perturb or the problem is
/// singular.
pub fn of_the_fit(
    experiments: &[Experiment],
    fmus: &Fmus,
    controller: &[(String, f64)],
    calibrated: &[(String, f64)],
    fitted: &[(PlantParam, f64)],
) -> Result<Option<Uncertainty>> {
    let p = fitted.len();
    if p == 0 {
        return Ok(None);
    }
    let at = |shifted: &[(String, f64)]| {
        let mut plant = calibrated.to_vec();
        plant.extend_from_slice(shifted);
        weighted_residuals(experiments, fmus, controller, &plant)
    };
    let r0 = at(&[])?;
    let m = r0.len();
    let params = gimbal_sim::parameters::plant_params(calibrated)?;
    let mut jacobian = DMatrix::zeros(m, p);
    for (c, &(param, value)) in fitted.iter().enumerate() {
        let h = 1e-3 * value.abs().max(step_scale(param, &params));
        let up = at(&named(&[(param, value + h)]))?;
        let down = at(&named(&[(param, value - h)]))?;
        for k in 0..m {
            jacobian[(k, c)] = (up[k] - down[k]) / (2.0 * h);
        }
    }
    Ok(from_jacobian(
        &named(fitted),
        &jacobian,
        &DVector::from_vec(r0),
    ))
}

/// The uncertainty of least-squares values `fitted` whose weighted residual is `residual` and
/// its Jacobian in the values `jacobian`: σ² τ (JᵀJ)⁻¹ with σ² the residual's variance and τ its
/// integrated autocorrelation time; `None` when the problem is singular.
pub fn from_jacobian(
    fitted: &[(String, f64)],
    jacobian: &DMatrix<f64>,
    residual: &DVector<f64>,
) -> Option<Uncertainty> {
    let (m, p) = jacobian.shape();
    if m <= p {
        return None;
    }
    // A value the records do not depend on at all (static friction in records that never
    // stick) is not determined: infinite deviation, left out of the inversion.
    let norms: Vec<f64> = (0..p).map(|c| jacobian.column(c).norm()).collect();
    let largest = norms.iter().fold(0.0f64, |a, b| a.max(*b));
    let seen: Vec<usize> = (0..p).filter(|&c| norms[c] > 1e-9 * largest).collect();
    let q = seen.len();
    let scaled = DMatrix::from_fn(m, q, |k, c| jacobian[(k, seen[c])] / norms[seen[c]]);
    let singular = scaled.clone().svd(false, false).singular_values;
    let condition = singular.max() / singular.min().max(f64::MIN_POSITIVE);
    let inverse = (scaled.transpose() * &scaled).try_inverse()?;
    let sigma2 = residual.norm_squared() / (m - p) as f64;
    let inflation = measured::spectral::integrated_autocorrelation(residual.as_slice());
    let mut covariance = DMatrix::from_element(p, p, 0.0);
    for c in 0..p {
        covariance[(c, c)] = f64::INFINITY;
    }
    for (i, &a) in seen.iter().enumerate() {
        for (j, &b) in seen.iter().enumerate() {
            covariance[(a, b)] = inverse[(i, j)] * sigma2 * inflation / (norms[a] * norms[b]);
        }
    }
    let values: Vec<f64> = fitted.iter().map(|(_, v)| *v).collect();
    Some(Uncertainty::new(
        fitted.iter().map(|(n, _)| n.clone()).collect(),
        &values,
        &covariance,
        condition,
        inflation,
    ))
}
