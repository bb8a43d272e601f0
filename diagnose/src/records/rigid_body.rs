//! The rigid body from the records by inverse dynamics ([`identify::inverse_dynamics`]), as
//! plant parameters with their uncertainty: before any simulation, and whatever the baseline.
//! When a well-determined value lies beyond the range the output-error fit searches around the
//! baseline (a drive nowhere near the thesis's gimbal), the fit starts from this estimate
//! instead, and the report says so.

use gimbal_physics::{DriveParams, PlantParam, PlantParam as P};
use identify::inverse_dynamics::{self, Data, Options};
use serde::Serialize;

use super::experiment::{Experiment, Loop};
use super::uncertainty::Uncertainty;
use super::vocabulary::FACTOR_RANGE;

/// A coefficient counts as determined when its standard deviation is under this fraction of it.
const DETERMINED: f64 = 0.1;

/// The inverse-dynamics estimate of the rigid body.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RigidBody {
    /// The parameters with their uncertainty.
    #[serde(flatten)]
    pub estimate: Uncertainty,
    /// The plant parameter of each of the estimate's values, in its order.
    #[serde(skip)]
    pub params: Vec<PlantParam>,
    /// Sliding samples the regression used.
    pub samples: usize,
    /// How much of the commanded torque's variance the equation explains (%): an error that
    /// does not accumulate drift, beside the replays' free-run fit.
    pub equation_fit_percent: f64,
    /// Whether the output-error fit started from this estimate instead of the baseline.
    pub fit_starts_here: bool,
    /// Values no drive can have (a negative inertia or friction, beyond their intervals): the
    /// equation lacks what moves this drive, and they are neither used nor believed.
    pub not_physical: Vec<String>,
}

/// The torque on the load (N·m) and the rate (rad/s) of a record, when it shows both: the
/// command `u_cmd` (the input of an open-loop record, a logged signal of a closed-loop one)
/// through the baseline's amplifier and motor constants, plus the known external torque
/// `tau_ext` where the record has it, and the measured rate.
fn torque_and_rate(e: &Experiment, p: &DriveParams) -> Option<(Vec<f64>, Vec<f64>)> {
    let u = match e.kind {
        Loop::Open => e.command(),
        Loop::Closed => e.record.column("u_cmd")?,
    };
    let rate = ["omega", "omega_meas"]
        .into_iter()
        .find_map(|s| e.record.column(s))?;
    let per_amp = p.drive_ratio * p.kt;
    let tau_ext = e.record.column("tau_ext");
    let torque = u
        .iter()
        .enumerate()
        .map(|(k, v)| per_amp * p.commanded_current(*v) + tau_ext.map_or(0.0, |tau| tau[k]))
        .collect();
    Some((torque, rate.to_vec()))
}

/// The back-EMF's share of the viscous term (N·m·s/rad): N²·Kt·Kb/R for a voltage amplifier.
fn back_emf_damping(p: &DriveParams) -> f64 {
    if p.current_amplifier() {
        0.0
    } else {
        p.drive_ratio * p.drive_ratio * p.kt * p.kb / p.resistance
    }
}

/// The plant parameter a coefficient is, and the coefficient as that parameter's value.
fn as_parameter(name: &str, value: f64, p: &DriveParams) -> (PlantParam, f64, f64) {
    // (parameter, value, factor from the coefficient's deviation to the parameter's)
    match name {
        "inertia" => (P::LoadInertia, value, 1.0),
        "viscous" => (P::FrictionViscous, value - back_emf_damping(p), 1.0),
        "viscous_neg" => (P::FrictionViscousNeg, value - back_emf_damping(p), 1.0),
        "coulomb" => (P::FrictionCoulomb, value, 1.0),
        "coulomb_neg" => (P::FrictionCoulombNeg, value, 1.0),
        // A torque offset d on the load is a current bias of −d / (N·Kt).
        _ => {
            let per_amp = p.drive_ratio * p.kt;
            (P::CurrentBias, -value / per_amp, 1.0 / per_amp)
        }
    }
}

/// The estimate for `experiments` around the baseline `p`, or `None` when no record shows a
/// command with a rate, or the records cannot carry a regression.
pub fn estimate(experiments: &[Experiment], p: &DriveParams) -> Option<RigidBody> {
    let signals: Vec<(Vec<f64>, Vec<f64>, &[f64])> = experiments
        .iter()
        .filter_map(|e| torque_and_rate(e, p).map(|(t, w)| (t, w, e.record.time.as_slice())))
        .collect();
    let data: Vec<Data> = signals
        .iter()
        .map(|(torque, rate, time)| Data { time, torque, rate })
        .collect();
    if data.is_empty() {
        return None;
    }
    let options = Options {
        asymmetric: p.friction_asymmetric,
        corner_hz: None,
    };
    let est = inverse_dynamics::estimate(&data, &options).ok()?;
    let n = est.coefficients.len();
    let mut params = Vec::new();
    let mut values = Vec::new();
    let mut factors = Vec::new();
    for c in &est.coefficients {
        let (param, value, factor) = as_parameter(c.name, c.value, p);
        params.push(param);
        values.push(value);
        factors.push(factor);
    }
    let covariance = nalgebra::DMatrix::from_fn(n, n, |i, j| {
        est.correlation[(i, j)]
            * est.coefficients[i].std
            * est.coefficients[j].std
            * factors[i]
            * factors[j]
    });
    let estimate = Uncertainty::new(
        params.iter().map(|q| q.name().to_string()).collect(),
        &values,
        &covariance,
        est.condition,
        est.residual_correlation_samples,
    );
    let of = || params.iter().copied().zip(&estimate.parameters);
    let fit_starts_here = of()
        .filter(|(param, q)| {
            q.identifiable && q.std < DETERMINED * q.value.abs() && *param != P::CurrentBias
        })
        .any(|(param, q)| {
            let baseline = p.get(param);
            q.value > 0.0
                && (baseline <= 0.0 || (q.value / baseline).ln().abs() > FACTOR_RANGE.ln())
        });
    let not_physical = of()
        .filter(|(param, q)| *param != P::CurrentBias && q.ci95[1] < 0.0)
        .map(|(_, q)| q.name.clone())
        .collect();
    Some(RigidBody {
        not_physical,
        estimate,
        params,
        samples: est.samples,
        equation_fit_percent: est.fit_percent,
        fit_starts_here,
    })
}

/// What a parameter the estimate sets means.
pub fn cause(param: PlantParam) -> &'static str {
    match param {
        P::LoadInertia => "the load inertia, from the torque the acceleration takes",
        P::FrictionViscous | P::FrictionViscousNeg => {
            "viscous friction: torque growing with the rate"
        }
        P::FrictionCoulomb | P::FrictionCoulombNeg => "Coulomb friction: the sliding torque",
        P::CurrentBias => "a constant torque offset on the load, as a current-loop bias",
        _ => "static friction set to the inverse dynamics' Coulomb friction: sliding records do not show it",
    }
}

impl RigidBody {
    /// The plant parameters the fit starts from: every determined value, and static friction
    /// no higher than the Coulomb friction (sliding data cannot see it; the fit's static-friction
    /// candidate looks for it).
    pub fn start(&self, p: &DriveParams) -> Vec<(PlantParam, f64)> {
        let of = || self.params.iter().copied().zip(&self.estimate.parameters);
        let mut out: Vec<(PlantParam, f64)> = of()
            .filter(|(param, q)| q.identifiable && (*param == P::CurrentBias || q.value > 0.0))
            .map(|(param, q)| (param, q.value))
            .collect();
        if let Some(&(_, coulomb)) = out.iter().find(|(param, _)| *param == P::FrictionCoulomb) {
            let lowest = of()
                .find(|(param, _)| *param == P::FrictionCoulombNeg)
                .map_or(coulomb, |(_, q)| q.value.min(coulomb));
            out.push((P::FrictionStatic, p.static_friction.min(lowest)));
        }
        out
    }
}
