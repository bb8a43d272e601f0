//! `gimbal design`: state-feedback gains (pole placement or LQR), an observer, the reference
//! scaling and the checks, for a design model.

use std::f64::consts::TAU;

use control_design::{
    is_controllable, is_observable, lqr, observer_gain, place, poles, reference_gain, Complex,
    DMatrix, DVector,
};
use serde::Serialize;

use crate::models::{self, DesignModel};
use crate::ssp;

/// How the state-feedback gain is chosen.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Method {
    /// Pole placement at `--poles-hz`.
    Place,
    /// Linear-quadratic regulator with weights `--q`, `--r`.
    Lqr,
}

/// Arguments of `gimbal design`.
#[derive(clap::Args, Debug)]
pub struct DesignArgs {
    /// Design model: thesis-linear, plant, or a JSON file with A, B, C, D.
    #[arg(long, default_value = "plant")]
    pub model: String,
    /// Design method.
    #[arg(long, value_enum, default_value = "place")]
    pub method: Method,
    /// Closed-loop poles (Hz, real, negative), one per state.
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true, default_values_t = [-30.0, -35.0, -40.0])]
    pub poles_hz: Vec<f64>,
    /// Diagonal of the LQR state weight Q, one per state.
    #[arg(long, value_delimiter = ',', default_values_t = [1.0, 0.1, 0.1])]
    pub q: Vec<f64>,
    /// LQR input weight: a number, or `frobenius` for R = ||Q||_F (the thesis's choice).
    #[arg(long, default_value = "frobenius")]
    pub r: String,
    /// Observer poles (Hz, real, negative), one per state.
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true, default_values_t = [-500.0, -520.0, -530.0])]
    pub observer_hz: Vec<f64>,
    /// Plant parameter overrides for `--model plant` (NAME=VALUE, repeatable).
    #[arg(long = "set", value_parser = models::parse_assignment)]
    pub set: Vec<(String, f64)>,
    /// Print one JSON object instead of a report.
    #[arg(long)]
    pub json: bool,
    /// Write the controller FMU parameters that run this design (SSP parameter values, .ssv).
    #[arg(long)]
    pub write_params: Option<std::path::PathBuf>,
}

/// Plant parameters the controller FMU's design model mirrors (`design.plant.*`): every one
/// that enters the linearisation.
const MIRRORED: &[&str] = &[
    "amp.gain",
    "motor.kt",
    "motor.kb",
    "motor.resistance",
    "motor.inductance",
    "drive.ratio",
    "load.inertia",
    "friction.viscous",
    "compliance.enabled",
    "compliance.zero_freq",
    "compliance.zero_damping",
    "compliance.pole_freq",
    "compliance.pole_damping",
    "encoder.filter_freq",
    "encoder.filter_damping",
];

/// The controller FMU parameters (names as in its modelDescription) that run `args`.
pub fn controller_parameters(args: &DesignArgs) -> Result<Vec<(String, ssp::Value)>, String> {
    use ssp::Value::{Boolean, Integer, Real};
    let design_model = match args.model.as_str() {
        "plant" => 1,
        "thesis-linear" => 2,
        other => {
            return Err(format!(
            "--write-params: the controller FMU designs on plant or thesis-linear, not {other:?}"
        ))
        }
    };
    let mut out = vec![
        (
            "law".to_string(),
            Integer(match args.method {
                Method::Place => 2,
                Method::Lqr => 3,
            }),
        ),
        ("design.model".to_string(), Integer(design_model)),
    ];
    let indexed = |prefix: &str, suffix: &str, values: &[f64]| -> Vec<(String, ssp::Value)> {
        values
            .iter()
            .enumerate()
            .map(|(k, v)| (format!("{prefix}{}{suffix}", k + 1), Real(*v)))
            .collect()
    };
    out.extend(indexed("pole_placement.pole", "_freq", &args.poles_hz));
    out.extend(indexed("observer.pole", "_freq", &args.observer_hz));
    out.extend(indexed("lqr.q", "", &args.q));
    let r = match args.r.as_str() {
        "frobenius" => 0.0,
        v => v
            .parse::<f64>()
            .map_err(|_| format!("--r: {v:?} is neither a number nor frobenius"))?,
    };
    out.push(("lqr.r".into(), Real(r)));
    let params = models::plant_params(&args.set)?;
    if let Some((name, _)) = args.set.iter().find(|(n, _)| n.starts_with("extension.")) {
        return Err(format!(
            "--write-params: --set {name}: the controller FMU's design model has no measurement-side extension"
        ));
    }
    for name in MIRRORED {
        let value = params
            .get(name)
            .expect("mirrored names are plant parameters");
        let value = if *name == "compliance.enabled" {
            Boolean(value != 0.0)
        } else {
            Real(value)
        };
        out.push((format!("design.plant.{name}"), value));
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

fn hz_to_rad(poles_hz: &[f64], what: &str) -> Result<Vec<Complex<f64>>, String> {
    if let Some(p) = poles_hz.iter().find(|p| !(p.is_finite() && **p < 0.0)) {
        return Err(format!(
            "{what}: {p} Hz is not a stable pole (poles must be negative)"
        ));
    }
    Ok(poles_hz.iter().map(|f| Complex::from(TAU * f)).collect())
}

fn pairs(p: &[Complex<f64>]) -> Vec<[f64; 2]> {
    p.iter().map(|z| [z.re, z.im]).collect()
}

fn sized(values: &[f64], n: usize, what: &str) -> Result<(), String> {
    if values.len() != n {
        return Err(format!(
            "{what}: {} values given, the design model has {n} states",
            values.len()
        ));
    }
    Ok(())
}

/// Run the design; every refusal names the argument.
pub fn design(args: &DesignArgs) -> Result<Design, String> {
    let DesignModel { name, ss, states } = models::load(&args.model, &args.set)?;
    let n = ss.order();
    if !ss.is_siso() {
        return Err(format!(
            "--model {}: the design model must have one input and one output",
            args.model
        ));
    }
    let ctrb = is_controllable(&ss.a, &ss.b);
    let obsv = is_observable(&ss.a, &ss.c);
    let (k, riccati_residual, q, r) = match args.method {
        Method::Place => {
            sized(&args.poles_hz, n, "--poles-hz")?;
            let p = hz_to_rad(&args.poles_hz, "--poles-hz")?;
            let k = place(&ss.a, &ss.b, &p).map_err(|e| format!("--poles-hz: {e}"))?;
            (k, None, None, None)
        }
        Method::Lqr => {
            sized(&args.q, n, "--q")?;
            let qm = DMatrix::from_diagonal(&DVector::from_column_slice(&args.q));
            let r = match args.r.as_str() {
                "frobenius" => qm.norm(),
                v => v
                    .parse::<f64>()
                    .map_err(|_| format!("--r: {v:?} is neither a number nor frobenius"))?,
            };
            let rm = DMatrix::from_element(1, 1, r);
            let d = lqr(&ss.a, &ss.b, &qm, &rm).map_err(|e| format!("--q/--r: {e}"))?;
            (d.k, Some(d.residual), Some(args.q.clone()), Some(r))
        }
    };
    sized(&args.observer_hz, n, "--observer-hz")?;
    let op = hz_to_rad(&args.observer_hz, "--observer-hz")?;
    let l = observer_gain(&ss.a, &ss.c, &op).map_err(|e| format!("--observer-hz: {e}"))?;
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

fn hz(p: &[f64; 2]) -> String {
    if p[1] == 0.0 {
        format!("{:.3} Hz", p[0] / TAU)
    } else {
        format!("{:.3}{:+.3}j Hz", p[0] / TAU, p[1] / TAU)
    }
}

/// The human-readable report.
pub fn report(d: &Design) -> String {
    let list = |v: &[f64]| {
        v.iter()
            .map(|x| format!("{x:.8}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let poles = |p: &[[f64; 2]]| p.iter().map(hz).collect::<Vec<_>>().join(", ");
    let mut out = format!(
        "design model   {}\nstates         {}\ncontrollable   {} (PBH margin {:.2e})\nobservable     {} (PBH margin {:.2e})\n",
        d.model,
        d.states.join(", "),
        d.controllable,
        d.controllability_margin,
        d.observable,
        d.observability_margin
    );
    out += &format!(
        "method         {}\nK              [{}]\n",
        d.method,
        list(&d.k)
    );
    if let (Some(q), Some(r), Some(res)) = (&d.q, d.r, d.riccati_residual) {
        out += &format!(
            "Q, R           diag({}), {r:.6}\nRiccati resid. {res:.2e}\n",
            list(q)
        );
    }
    out += &format!(
        "closed loop    {}\nN (ref. scale) {:.8}\nL              [{}]\nobserver poles {}\n",
        poles(&d.closed_loop_poles),
        d.n,
        list(&d.l),
        poles(&d.observer_poles)
    );
    out
}
