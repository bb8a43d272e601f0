//! `gimbal design`: the arguments and the report of a state-feedback design.

use std::f64::consts::TAU;

use gimbal_sim::design::{Design, DesignRequest, Method};

use crate::args::{parse_assignment, parse_method};

/// The design model when none is given.
const MODEL: &str = "plant";
/// The closed-loop poles designed for when none are given (Hz): the controller FMU's.
const POLES_HZ: [f64; 3] = [-10.0, -15.0, -20.0];
/// The diagonal of the LQR state weight when none is given.
const Q: [f64; 3] = [1.0, 0.1, 0.1];
/// The LQR input weight when none is given: R = ||Q||_F, the thesis's choice.
const R: &str = "frobenius";
/// The observer poles designed for when none are given (Hz).
const OBSERVER_HZ: [f64; 3] = [-500.0, -520.0, -530.0];

/// Arguments of `gimbal design`.
#[derive(clap::Args, Debug)]
pub struct DesignArgs {
    /// Design model: thesis-linear, plant, or a JSON file with A, B, C, D.
    #[arg(long, default_value = MODEL)]
    pub model: String,
    /// Design method: place (or pole_placement, pole-placement, 2) or lqr (3), the controller
    /// FMU's law names and values.
    #[arg(long, value_parser = parse_method, default_value = "place")]
    pub method: Method,
    /// Closed-loop poles (Hz, real, negative), one per state: `-10,-15,-20` or `-10 -15 -20`.
    /// The default is the controller FMU's (`pole_placement.pole1..3_freq`).
    #[arg(long, value_delimiter = ',', num_args = 1.., allow_negative_numbers = true, default_values_t = POLES_HZ)]
    pub poles_hz: Vec<f64>,
    /// Diagonal of the LQR state weight Q, one per state.
    #[arg(long, value_delimiter = ',', num_args = 1.., default_values_t = Q)]
    pub q: Vec<f64>,
    /// LQR input weight: a number, or `frobenius` for R = ||Q||_F (the thesis's choice).
    #[arg(long, default_value = R)]
    pub r: String,
    /// Observer poles (Hz, real, negative), one per state.
    #[arg(long, value_delimiter = ',', num_args = 1.., allow_negative_numbers = true, default_values_t = OBSERVER_HZ)]
    pub observer_hz: Vec<f64>,
    /// Plant parameter overrides for `--model plant` (NAME=VALUE, repeatable).
    #[arg(long = "set", value_parser = parse_assignment)]
    pub set: Vec<(String, f64)>,
    /// Print one JSON object instead of a report.
    #[arg(long)]
    pub json: bool,
    /// Write the controller FMU parameters that run this design (SSP parameter values, .ssv).
    #[arg(long)]
    pub write_params: Option<std::path::PathBuf>,
}

/// The command's defaults: what `gimbal design` alone designs.
impl Default for DesignArgs {
    fn default() -> Self {
        Self {
            model: MODEL.into(),
            method: Method::Place,
            poles_hz: POLES_HZ.to_vec(),
            q: Q.to_vec(),
            r: R.into(),
            observer_hz: OBSERVER_HZ.to_vec(),
            set: Vec::new(),
            json: false,
            write_params: None,
        }
    }
}

impl DesignArgs {
    /// The request the arguments make.
    pub fn request(&self) -> DesignRequest {
        DesignRequest {
            model: self.model.clone(),
            method: self.method,
            poles_hz: self.poles_hz.clone(),
            q: self.q.clone(),
            r: self.r.clone(),
            observer_hz: self.observer_hz.clone(),
            set: self.set.clone(),
        }
    }
}

/// Run `gimbal design`; returns the text to print.
pub fn run(args: &DesignArgs) -> Result<String, String> {
    let design = design(args)?;
    Ok(if args.json {
        serde_json::to_string_pretty(&design).expect("designs serialise")
    } else {
        report(&design)
    })
}

/// The design `args` ask for, its controller parameters written where asked for.
pub fn design(args: &DesignArgs) -> Result<Design, String> {
    let request = args.request();
    let design = gimbal_sim::design::design(&request).map_err(crate::said)?;
    if let Some(path) = &args.write_params {
        let params = gimbal_sim::design::controller_parameters(&request).map_err(crate::said)?;
        gimbal_sim::ssp::write_ssv(path, "GimbalRateController", &params)?;
    }
    Ok(design)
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
