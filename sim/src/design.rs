//! State-feedback design on a design model: gains by pole placement or LQR, an observer, the
//! reference scaling and the checks (controllability, observability, Riccati residual), and the
//! controller FMU parameters that run the design.

use std::f64::consts::TAU;

use control_design::{
    is_controllable, is_observable, lqr, observer_gain, place, poles, reference_gain, Complex,
    DMatrix, DVector,
};
use gimbal_controller::{ControllerParam, Law, DESIGN_PLANT_PREFIX};
use gimbal_physics::{PlantParam, PARAMETERS};
use serde::Serialize;

use crate::design_model::{self as models, DesignModel};
use crate::error::{Error, Result, Setting};
use crate::parameters::{plant_params, Assignments};
use crate::ssp;

/// How the state-feedback gain is chosen.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum Method {
    /// Pole placement at the given poles.
    Place,
    /// Linear-quadratic regulator with weights Q, R.
    Lqr,
}

/// A design request; every refusal names the field as the command line spells it.
#[derive(Clone, Debug)]
pub struct DesignRequest {
    /// Design model: `thesis-linear`, `plant`, or a JSON file with A, B, C, D.
    pub model: String,
    /// Design method.
    pub method: Method,
    /// Closed-loop poles (Hz, real, negative), one per state.
    pub poles_hz: Vec<f64>,
    /// Diagonal of the LQR state weight Q, one per state.
    pub q: Vec<f64>,
    /// LQR input weight: a number, or `frobenius` for R = ||Q||_F (the thesis's choice).
    pub r: String,
    /// Observer poles (Hz, real, negative), one per state.
    pub observer_hz: Vec<f64>,
    /// Plant parameter overrides for the `plant` model.
    pub set: Assignments,
}

/// The controller parameters `params` (one per design state) at `values`, by name; more values
/// than the largest design model has states are refused.
fn indexed(params: &[ControllerParam], values: &[f64]) -> Result<Vec<(String, ssp::Value)>> {
    if values.len() > params.len() {
        return Err(Error::setting(
            Setting::WriteParams,
            format!(
                ": the controller FMU has {} of these, {} to {}, not {}",
                params.len(),
                params[0],
                params[params.len() - 1],
                values.len()
            ),
        ));
    }
    let named = params.iter().zip(values);
    Ok(named
        .map(|(p, v)| (p.name().to_string(), ssp::Value::Real(*v)))
        .collect())
}

/// The controller FMU parameters (names as in its modelDescription) that run `args`.
pub fn controller_parameters(args: &DesignRequest) -> Result<Vec<(String, ssp::Value)>> {
    use ssp::Value::{Integer, Real};
    let design_model = match args.model.as_str() {
        "plant" => 1,
        "thesis-linear" => 2,
        other => {
            return Err(Error::setting(
                Setting::WriteParams,
                format!(": the controller FMU designs on plant or thesis-linear, not {other:?}"),
            ))
        }
    };
    let law = match args.method {
        Method::Place => Law::PolePlacement,
        Method::Lqr => Law::Lqr,
    };
    let mut out = vec![
        (ControllerParam::Law.name().to_string(), Integer(law.into())),
        (
            ControllerParam::DesignModel.name().to_string(),
            Integer(design_model),
        ),
    ];
    out.extend(indexed(
        &ControllerParam::POLE_PLACEMENT_POLES,
        &args.poles_hz,
    )?);
    out.extend(indexed(
        &ControllerParam::OBSERVER_POLES,
        &args.observer_hz,
    )?);
    out.extend(indexed(&ControllerParam::LQR_STATE_WEIGHTS, &args.q)?);
    // 0: the controller FMU's code for "the Frobenius norm of Q".
    let r = Real(lqr_r(&args.r)?.unwrap_or(0.0));
    out.push((ControllerParam::LqrR.name().to_string(), r));
    let params = plant_params(&args.set)?;
    let extension = args
        .set
        .iter()
        .find(|(n, _)| PlantParam::named(n).is_some_and(PlantParam::is_measurement_extension));
    if let Some((name, _)) = extension {
        return Err(Error::setting(
            Setting::WriteParams,
            format!(": the controller FMU's design model has no measurement-side extension, and {name} is set"),
        ));
    }
    for spec in PARAMETERS.iter().filter(|spec| spec.id.in_design_model()) {
        let value = ssp::Value::of(spec.id, params.get(spec.id));
        out.push((format!("{DESIGN_PLANT_PREFIX}{}", spec.name), value));
    }
    Ok(out)
}

/// The design result, as `--json` prints it.
#[derive(Serialize, Debug)]
pub struct Design {
    /// Design model description.
    pub model: String,
    /// State names.
    pub states: Vec<String>,
    /// `"place"` or `"lqr"`.
    pub method: &'static str,
    /// State-feedback gain, `u = −K x + N r`.
    #[serde(rename = "K")]
    pub k: Vec<f64>,
    /// Observer gain, `x̂' = A x̂ + B u + L (y − C x̂)`.
    #[serde(rename = "L")]
    pub l: Vec<f64>,
    /// Reference scaling `H_k(0)⁻¹`.
    #[serde(rename = "N")]
    pub n: f64,
    /// Eigenvalues of `A − B K`, as `[re, im]` (rad/s).
    pub closed_loop_poles: Vec<[f64; 2]>,
    /// Eigenvalues of `A − L C`, as `[re, im]` (rad/s).
    pub observer_poles: Vec<[f64; 2]>,
    /// PBH controllability of `(A, B)`.
    pub controllable: bool,
    /// Smallest relative singular value of the PBH test for `(A, B)`.
    pub controllability_margin: f64,
    /// PBH observability of `(A, C)`.
    pub observable: bool,
    /// Smallest relative singular value of the PBH test for `(A, C)`.
    pub observability_margin: f64,
    /// Relative residual of the Riccati equation (LQR only).
    pub riccati_residual: Option<f64>,
    /// The LQR weights used.
    pub q: Option<Vec<f64>>,
    /// The LQR input weight used.
    pub r: Option<f64>,
}

/// The LQR input weight: a number, or `None` for the Frobenius norm of Q.
fn lqr_r(r: &str) -> Result<Option<f64>> {
    match r {
        "frobenius" => Ok(None),
        v => v.parse::<f64>().map(Some).map_err(|_| {
            Error::setting(Setting::R, format!("{v:?}: neither a number nor frobenius"))
        }),
    }
}

fn hz_to_rad(poles_hz: &[f64], what: Setting) -> Result<Vec<Complex<f64>>> {
    if let Some(p) = poles_hz.iter().find(|p| !(p.is_finite() && **p < 0.0)) {
        return Err(Error::setting(
            what,
            format!(": {p} Hz is not a stable pole (poles must be negative)"),
        ));
    }
    Ok(poles_hz.iter().map(|f| Complex::from(TAU * f)).collect())
}

fn pairs(p: &[Complex<f64>]) -> Vec<[f64; 2]> {
    p.iter().map(|z| [z.re, z.im]).collect()
}

fn sized(values: &[f64], n: usize, what: Setting) -> Result<()> {
    if values.len() != n {
        return Err(Error::setting(
            what,
            format!(
                ": {} values given, the design model has {n} states",
                values.len()
            ),
        ));
    }
    Ok(())
}

/// Run the design; every refusal names the argument.
pub fn design(args: &DesignRequest) -> Result<Design> {
    let DesignModel { name, ss, states } = models::load(&args.model, &args.set)?;
    let n = ss.order();
    if !ss.is_siso() {
        return Err(Error::setting(
            Setting::Model,
            format!(
                "{}: the design model must have one input and one output",
                args.model
            ),
        ));
    }
    let ctrb = is_controllable(&ss.a, &ss.b);
    let obsv = is_observable(&ss.a, &ss.c);
    let (k, riccati_residual, q, r) = match args.method {
        Method::Place => {
            sized(&args.poles_hz, n, Setting::PolesHz)?;
            let p = hz_to_rad(&args.poles_hz, Setting::PolesHz)?;
            let k = place(&ss.a, &ss.b, &p)
                .map_err(|e| Error::setting(Setting::PolesHz, format!(": {e}")))?;
            (k, None, None, None)
        }
        Method::Lqr => {
            sized(&args.q, n, Setting::Q)?;
            let qm = DMatrix::from_diagonal(&DVector::from_column_slice(&args.q));
            let r = lqr_r(&args.r)?.unwrap_or_else(|| qm.norm());
            let rm = DMatrix::from_element(1, 1, r);
            let d = lqr(&ss.a, &ss.b, &qm, &rm)
                .map_err(|e| Error::setting(Setting::Weights, format!(": {e}")))?;
            (d.k, Some(d.residual), Some(args.q.clone()), Some(r))
        }
    };
    sized(&args.observer_hz, n, Setting::ObserverHz)?;
    let op = hz_to_rad(&args.observer_hz, Setting::ObserverHz)?;
    let l = observer_gain(&ss.a, &ss.c, &op)
        .map_err(|e| Error::setting(Setting::ObserverHz, format!(": {e}")))?;
    let n_ref = reference_gain(&ss.a, &ss.b, &ss.c, &ss.d, &k)
        .map_err(|e| format!("reference scaling: {e}"))?;
    Ok(Design {
        model: name,
        states,
        method: match args.method {
            Method::Place => "place",
            Method::Lqr => "lqr",
        },
        k: k.iter().copied().collect(),
        l: l.iter().copied().collect(),
        n: n_ref,
        closed_loop_poles: pairs(&poles(&(&ss.a - &ss.b * &k))),
        observer_poles: pairs(&poles(&(&ss.a - &l * &ss.c))),
        controllable: ctrb.full_rank,
        controllability_margin: ctrb.margin,
        observable: obsv.full_rank,
        observability_margin: obsv.margin,
        riccati_residual,
        q,
        r,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn request(method: Method) -> DesignRequest {
        DesignRequest {
            model: "thesis-linear".into(),
            method,
            poles_hz: vec![-30.0, -35.0, -40.0],
            q: vec![1.0, 0.1, 0.1],
            r: "frobenius".into(),
            observer_hz: vec![-500.0, -520.0, -530.0],
            set: Vec::new(),
        }
    }

    #[test]
    fn the_thesis_designs_give_python_controls_gains() {
        let place = design(&request(Method::Place)).unwrap();
        for (k, expected) in place.k.iter().zip([4.8989, -13.4149, -558.47]) {
            assert!((k / expected - 1.0).abs() < 1e-4, "{k} vs {expected}");
        }
        let lqr = design(&request(Method::Lqr)).unwrap();
        for (k, expected) in lqr.k.iter().zip([0.83469, -0.09420, -88.409]) {
            assert!((k / expected - 1.0).abs() < 1e-3, "{k} vs {expected}");
        }
        assert!(lqr.riccati_residual.unwrap() < 1e-9);
    }

    #[test]
    fn refusals_name_the_argument() {
        let mut bad = request(Method::Place);
        bad.poles_hz = vec![-1.0, 2.0, -3.0];
        assert!(design(&bad).unwrap_err().to_string().contains("poles_hz"));
        bad.poles_hz = vec![-1.0];
        assert!(design(&bad).unwrap_err().to_string().contains("3 states"));
        let mut file = request(Method::Place);
        file.model = "nonexistent.json".into();
        assert!(controller_parameters(&file)
            .unwrap_err()
            .to_string()
            .contains("nonexistent.json"));
    }
}
