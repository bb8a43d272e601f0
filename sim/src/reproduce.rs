//! The thesis's Tables 3.2 and 3.3 next to this project's numbers, on the published linear
//! model and on the nonlinear plant FMU, with the curves of their Bode and step plots, and the
//! thesis's pole-placement search rerun in parallel.

use std::f64::consts::TAU;

use control_design::{
    bandwidth, margin, place, reference_gain, step_info, step_response, Complex, DMatrix,
    StateSpace, StepInfo,
};
use gimbal_controller::{ClassicalParams, ClassicalPreset, ControllerParam};
use gimbal_physics::PlantParam;
use rayon::prelude::*;
use serde::Serialize;

use crate::cosim::Fmus;
use crate::design_model as models;
use crate::error::Result;
use crate::parameters::{last_value, named};
use crate::simulate::{self, Filterset, Law, StepTest, Trace};

const RATE_TO_VOLTS: f64 = 1.5 / 2.5;

/// Points of one plotted curve.
pub type Curve = Vec<(f64, f64)>;
const LINEAR_DT: f64 = 1e-4;
const LINEAR_T_END: f64 = 2.0;

/// One row: the thesis's numbers and ours.
#[derive(Serialize, Debug, Clone)]
pub struct Row {
    /// Table and design.
    pub case: String,
    /// Thesis: bandwidth (Hz), phase margin (deg), rise time (s), overshoot (%); None where
    /// the thesis gives none.
    pub thesis: [Option<f64>; 4],
    /// This project on the published linear model.
    pub linear: [Option<f64>; 4],
    /// This project on the nonlinear plant FMU (friction, saturation).
    pub plant: [Option<f64>; 4],
    /// Rate at the end of the plant FMU run (rad/s): whether the design tracks at all.
    pub plant_final: f64,
    /// On the plant FMU calibrated to the published model (the project's diagnosis of that
    /// model's response, read as data).
    pub calibrated: StepOutcome,
    /// The same with the encoder's rate filter moved out of the way (5 kHz): the rate measured
    /// without lag, as the published model, which has no such filter, assumes.
    pub calibrated_unfiltered: StepOutcome,
    /// Why the numbers differ.
    pub note: String,
}

/// A 1 rad/s step on the plant FMU.
#[derive(Serialize, Debug, Clone, Copy)]
pub struct StepOutcome {
    /// 10–90 % rise time (s).
    pub rise_s: Option<f64>,
    /// Overshoot (%).
    pub overshoot_percent: Option<f64>,
    /// Rate at the end of the run (rad/s): whether the design tracks at all.
    pub final_rate: f64,
}

/// The encoder filter's corner (Hz) that puts its lag out of the rate loop's way.
const UNFILTERED_HZ: f64 = 5000.0;

/// Outcome of the pole-placement search.
#[derive(Serialize, Debug, Clone)]
pub struct SearchResult {
    /// Poles (Hz).
    pub poles_hz: [f64; 3],
    /// Rise time (s) on the published linear model.
    pub rise_time_s: f64,
    /// Overshoot (%).
    pub overshoot_percent: f64,
}

fn finite(v: f64) -> Option<f64> {
    v.is_finite().then_some(v)
}

/// The thesis's published rate-loop model from u_cmd (V) to rate (rad/s).
pub fn thesis_model() -> StateSpace {
    models::thesis_linear().ss
}

/// Loop transfer `C(s) G(s)` of the classical law on `plant`.
fn classical_loop(c: &ClassicalParams, plant: &StateSpace) -> Result<StateSpace> {
    Ok(c.controller(RATE_TO_VOLTS)?.to_ss().series(plant))
}

fn linear_step(closed: &StateSpace) -> Result<(Vec<f64>, Vec<f64>, StepInfo)> {
    let (t, y) = step_response(closed, LINEAR_T_END, LINEAR_DT).map_err(|e| e.to_string())?;
    let info = step_info(&t, &y, Some(1.0)).ok_or("closed loop has zero DC gain")?;
    Ok((t, y, info))
}

/// Ideal state feedback `u = −K x + N r` on `model`, with poles at `poles_hz`.
fn state_feedback_loop(model: &StateSpace, k: &DMatrix<f64>) -> Result<StateSpace> {
    let n = reference_gain(&model.a, &model.b, &model.c, &model.d, k).map_err(|e| e.to_string())?;
    StateSpace::new(
        &model.a - &model.b * k,
        &model.b * n,
        model.c.clone(),
        DMatrix::zeros(1, 1),
    )
    .map_err(|e| e.to_string().into())
}

fn place_hz(model: &StateSpace, poles_hz: &[f64]) -> Result<DMatrix<f64>> {
    let p: Vec<Complex<f64>> = poles_hz.iter().map(|f| Complex::from(TAU * f)).collect();
    Ok(place(&model.a, &model.b, &p).map_err(|e| e.to_string())?)
}

/// A 1 rad/s step of `law` on the plant FMU with the controller settings `set`.
fn plant_run(
    fmus: &Fmus,
    law: Law,
    filterset: Filterset,
    set: Vec<(String, f64)>,
) -> Result<(Trace, StepInfo)> {
    let test = StepTest {
        set,
        ..StepTest::new(law, filterset, LINEAR_T_END)
    };
    let trace = simulate::run(fmus, &test)?;
    let info = step_info(&trace.time, &trace.omega, Some(1.0)).ok_or("zero step")?;
    Ok((trace, info))
}

/// A step of `law` with the controller settings `set` on the plant calibrated to the published
/// model (`published`), with its encoder filter and without.
fn on_published_plant(
    fmus: &Fmus,
    law: Law,
    filterset: Filterset,
    set: &[(String, f64)],
    published: &[(PlantParam, f64)],
) -> Result<[StepOutcome; 2]> {
    let run = |extra: &[(String, f64)]| -> Result<StepOutcome> {
        let mut all = set.to_vec();
        all.extend(named(published));
        all.extend_from_slice(extra);
        let (trace, info) = plant_run(fmus, law, filterset, all)?;
        let [rise_s, overshoot_percent] = metrics(&info);
        Ok(StepOutcome {
            rise_s,
            overshoot_percent,
            final_rate: *trace.omega.last().unwrap_or(&f64::NAN),
        })
    };
    Ok([
        run(&[])?,
        run(&named(&[(PlantParam::EncoderFilterFreq, UNFILTERED_HZ)]))?,
    ])
}

/// The rate of a trace against time.
fn rate_curve(trace: &Trace) -> Curve {
    trace
        .time
        .iter()
        .copied()
        .zip(trace.omega.iter().copied())
        .collect()
}

fn metrics(info: &StepInfo) -> [Option<f64>; 2] {
    [finite(info.rise_time), finite(info.overshoot_percent)]
}

/// The thesis's search: each of three distinct poles over −5 … −50 Hz in 5 Hz steps, scored by
/// rise time and overshoot on the published linear model with ideal state feedback.
pub fn pole_search() -> Vec<SearchResult> {
    let model = thesis_model();
    let grid: Vec<f64> = (1..=10).map(|k| -5.0 * k as f64).collect();
    let mut combos = Vec::new();
    for i in 0..grid.len() {
        for j in i + 1..grid.len() {
            for k in j + 1..grid.len() {
                combos.push([grid[i], grid[j], grid[k]]);
            }
        }
    }
    combos
        .par_iter()
        .filter_map(|poles| {
            let k = place_hz(&model, poles).ok()?;
            let closed = state_feedback_loop(&model, &k).ok()?;
            let (_, _, info) = linear_step(&closed).ok()?;
            Some(SearchResult {
                poles_hz: *poles,
                rise_time_s: info.rise_time,
                overshoot_percent: info.overshoot_percent,
            })
        })
        .collect()
}

fn best(results: &[SearchResult], allow_overshoot: bool) -> Option<SearchResult> {
    results
        .iter()
        .filter(|r| r.rise_time_s.is_finite() && (allow_overshoot || r.overshoot_percent < 0.5))
        .min_by(|a, b| a.rise_time_s.total_cmp(&b.rise_time_s))
        .cloned()
}

/// The outcome of the pole-placement search.
#[derive(Serialize, Debug, Clone)]
pub struct Search {
    /// Designs tried.
    pub designs: usize,
    /// The fastest.
    pub fastest: Option<SearchResult>,
    /// The fastest with less than 0.5 % overshoot.
    pub fastest_without_overshoot: Option<SearchResult>,
}

/// What `tables.json` holds.
#[derive(Serialize, Debug, Clone)]
pub struct Tables {
    /// The rows of Tables 3.2 and 3.3.
    pub rows: Vec<Row>,
    /// The pole search.
    pub search: Search,
}

/// A Bode curve: label, gain (dB) and phase (deg) against frequency (Hz).
pub type BodeCurve = (String, Curve, Curve);

/// The reproduction: the tables and the curves of its plots.
pub struct Reproduction {
    /// The tables.
    pub tables: Tables,
    /// Open-loop Bode curves of the classical law on the thesis's model.
    pub bode: Vec<BodeCurve>,
    /// Rate steps on the published linear model (label, points).
    pub linear_steps: Vec<(String, Curve)>,
    /// Rate steps on the nonlinear plant FMU.
    pub plant_steps: Vec<(String, Curve)>,
}

/// Steps of a reproduction with its plots: [`reproduce`] reports the first seven, the caller
/// the eighth, the plots.
pub const STEPS: usize = 8;

/// A case of Table 3.2 or the classical row of Table 3.3: its name, the filterset's values and
/// its choice, and the thesis's bandwidth (Hz), phase margin (°), rise time (s) and overshoot (%).
type ClassicalCase = (&'static str, ClassicalParams, Filterset, [Option<f64>; 4]);

/// The classical cases.
const CLASSICAL_CASES: [ClassicalCase; 3] = [
    (
        "3.2 gimbal filterset, K = 5",
        ClassicalPreset::GIMBAL,
        Filterset::Gimbal,
        [Some(6.5), Some(30.0), Some(0.3), Some(0.0)],
    ),
    (
        "3.2 model filterset, K = 9",
        ClassicalPreset::MODEL,
        Filterset::Model,
        [Some(8.1), Some(60.0), Some(0.15), Some(8.0)],
    ),
    (
        "3.3 model filterset, K = 9",
        ClassicalPreset::MODEL,
        Filterset::Model,
        [None, None, Some(0.03), Some(2.0)],
    ),
];

/// A state-feedback case of Table 3.3: its name, the law, the poles (Hz; none for LQR) and the
/// thesis's rise time (s) and overshoot (%).
type StateFeedbackCase = (&'static str, Law, Option<[f64; 3]>, [Option<f64>; 2]);

/// The state-feedback cases, designed on the published model as the thesis did.
const STATE_FEEDBACK_CASES: [StateFeedbackCase; 3] = [
    (
        "3.3 PP −30, −35, −40 Hz",
        Law::PolePlacement,
        Some([-30.0, -35.0, -40.0]),
        [Some(0.029), Some(370.0)],
    ),
    (
        "3.3 PP −10, −15, −20 Hz",
        Law::PolePlacement,
        Some([-10.0, -15.0, -20.0]),
        [Some(0.067), Some(0.0)],
    ),
    (
        "3.3 LQR Q = diag(1, 0.1, 0.1), R = ‖Q‖",
        Law::Lqr,
        None,
        [Some(0.12), Some(0.0)],
    ),
];

/// What a case adds to the plots: its step on the linear model and on the plant FMU, and its
/// loop's Bode plot on the thesis model (gain in dB, phase in degrees) where it has one.
struct Plotted {
    linear: (String, Curve),
    plant: (String, Curve),
    bode: Option<(String, Curve, Curve)>,
}

/// The loop's frequency response from 0.1 Hz to 316 Hz: gain (dB) and phase (°) against Hz.
fn bode_of(l: &StateSpace) -> (Curve, Curve) {
    let w: Vec<f64> = (0..400)
        .map(|k| 10f64.powf(-1.0 + 3.5 * k as f64 / 399.0))
        .collect();
    let resp: Vec<(f64, Complex<f64>)> = w.iter().map(|&f| (f, l.freqresp(TAU * f))).collect();
    (
        resp.iter()
            .map(|(f, h)| (*f, 20.0 * h.norm().log10()))
            .collect(),
        resp.iter()
            .map(|(f, h)| (*f, h.arg().to_degrees()))
            .collect(),
    )
}

/// A classical case on the thesis model `thesis`, on the plant's design model `plant_design`,
/// on the plant FMU and on the plant calibrated to the published model (`published`).
fn classical_row(
    fmus: &Fmus,
    (thesis, plant_design): (&StateSpace, &StateSpace),
    published: &[(PlantParam, f64)],
    (case, params, set, thesis_values): &ClassicalCase,
) -> Result<(Row, Plotted)> {
    let l = classical_loop(params, thesis)?;
    let closed = l.unity_feedback().map_err(|e| e.to_string())?;
    let m = margin(&l);
    let (t, y, info) = linear_step(&closed)?;
    let lp = classical_loop(params, plant_design)?;
    let mp = margin(&lp);
    let bwp = bandwidth(&lp.unity_feedback().map_err(|e| e.to_string())?, -3.0) / TAU;
    let (trace, pinfo) = plant_run(fmus, Law::Classical, *set, vec![])?;
    let [calibrated, calibrated_unfiltered] =
        on_published_plant(fmus, Law::Classical, *set, &[], published)?;
    let [rise, os] = metrics(&info);
    let [prise, pos] = metrics(&pinfo);
    let row = Row {
        case: case.to_string(),
        thesis: *thesis_values,
        linear: [
            finite(bandwidth(&closed, -3.0) / TAU),
            finite(m.phase_margin_deg),
            rise,
            os,
        ],
        plant: [finite(bwp), finite(mp.phase_margin_deg), prise, pos],
        plant_final: *trace.omega.last().unwrap_or(&f64::NAN),
        calibrated,
        calibrated_unfiltered,
        note: String::new(),
    };
    let (gain, phase) = bode_of(&l);
    let plotted = Plotted {
        linear: (case.to_string(), t.iter().copied().zip(y).collect()),
        plant: (case.to_string(), rate_curve(&trace)),
        bode: Some((format!("{case} on the thesis model"), gain, phase)),
    };
    Ok((row, plotted))
}

/// The thesis's state feedback for a case: by its poles, or by LQR with Q = diag(1, 0.1, 0.1)
/// and R = ‖Q‖, on the thesis model.
fn thesis_gains(thesis: &StateSpace, poles: &Option<[f64; 3]>) -> Result<DMatrix<f64>> {
    match poles {
        Some(p) => place_hz(thesis, p),
        None => {
            let q = DMatrix::from_diagonal(&control_design::DVector::from_column_slice(&[
                1.0, 0.1, 0.1,
            ]));
            let r = DMatrix::from_element(1, 1, q.norm());
            Ok(control_design::lqr(&thesis.a, &thesis.b, &q, &r)
                .map_err(|e| e.to_string())?
                .k)
        }
    }
}

/// A state-feedback case on the thesis model, on the plant FMU (the controller FMU designing on
/// the thesis's model) and on the plant calibrated to the published model.
fn state_feedback_row(
    fmus: &Fmus,
    thesis: &StateSpace,
    published: &[(PlantParam, f64)],
    (case, law, poles, thesis_values): &StateFeedbackCase,
) -> Result<(Row, Plotted)> {
    let k = thesis_gains(thesis, poles)?;
    let (t, y, info) = linear_step(&state_feedback_loop(thesis, &k)?)?;
    let thesis_model = ControllerParam::DesignModel.name().to_string();
    let mut set = vec![(
        thesis_model,
        gimbal_controller::DesignModel::ThesisLinear as i32 as f64,
    )];
    let placed = ControllerParam::POLE_PLACEMENT_POLES
        .iter()
        .zip(poles.iter().flatten());
    set.extend(placed.map(|(param, f)| (param.name().to_string(), *f)));
    let [calibrated, calibrated_unfiltered] =
        on_published_plant(fmus, *law, Filterset::Gimbal, &set, published)?;
    let (trace, pinfo) = plant_run(fmus, *law, Filterset::Gimbal, set)?;
    let [rise, os] = metrics(&info);
    let [prise, pos] = metrics(&pinfo);
    let row = Row {
        case: case.to_string(),
        thesis: [None, None, thesis_values[0], thesis_values[1]],
        linear: [None, None, rise, os],
        plant: [None, None, prise, pos],
        plant_final: *trace.omega.last().unwrap_or(&f64::NAN),
        calibrated,
        calibrated_unfiltered,
        note: String::new(),
    };
    let plotted = Plotted {
        linear: (case.to_string(), t.iter().copied().zip(y).collect()),
        plant: (case.to_string(), rate_curve(&trace)),
        bode: None,
    };
    Ok((row, plotted))
}

/// Run the reproduction on `fmus`, with `published` the plant parameters calibrated to the
/// published model (the diagnosis's `published_plant`); `progress` hears of each step (number,
/// of [`STEPS`], what).
pub fn reproduce(
    fmus: &Fmus,
    published: &[(PlantParam, f64)],
    progress: &dyn Fn(usize, usize, &str),
) -> Result<Reproduction> {
    let thesis = thesis_model();
    let plant_design = models::plant(&[])?.ss;
    let mut rows = Vec::new();
    let mut plotted = Vec::new();
    for (step, case) in CLASSICAL_CASES.iter().enumerate() {
        progress(step + 1, STEPS, &format!("classical: {}", case.0));
        let (row, plots) = classical_row(fmus, (&thesis, &plant_design), published, case)?;
        rows.push(row);
        // The plots show Table 3.2; Table 3.3's classical row repeats its second case.
        if step < 2 {
            plotted.push(plots);
        }
    }
    for (step, case) in STATE_FEEDBACK_CASES.iter().enumerate() {
        progress(4 + step, STEPS, &format!("state feedback: {}", case.0));
        let (row, plots) = state_feedback_row(fmus, &thesis, published, case)?;
        rows.push(row);
        plotted.push(plots);
    }
    annotate(&mut rows, published);

    progress(7, STEPS, "pole-placement search (120 designs, all cores)");
    let results = pole_search();
    let mut bode = Vec::new();
    let (mut linear_steps, mut plant_steps) = (Vec::new(), Vec::new());
    for p in plotted {
        bode.extend(p.bode);
        linear_steps.push(p.linear);
        plant_steps.push(p.plant);
    }
    Ok(Reproduction {
        tables: Tables {
            search: Search {
                designs: results.len(),
                fastest: best(&results, true),
                fastest_without_overshoot: best(&results, false),
            },
            rows,
        },
        bode,
        linear_steps,
        plant_steps,
    })
}

/// What a step outcome says, in words.
fn tracking(o: &StepOutcome) -> String {
    let cell = |v: Option<f64>| v.map_or("–".into(), |v| format!("{v:.3}"));
    if (o.final_rate - 1.0).abs() < 0.02 {
        format!(
            "tracks (rise {} s, overshoot {} %)",
            cell(o.rise_s),
            cell(o.overshoot_percent)
        )
    } else {
        format!("does not track (final rate {:.3} rad/s)", o.final_rate)
    }
}

/// A sentence per row on why a number differs from the thesis; `published` is the plant
/// calibrated to the published model.
fn annotate(rows: &mut [Row], published: &[(PlantParam, f64)]) {
    let value = |param| last_value(published, &param);
    let p = gimbal_physics::DriveParams::default();
    let reading = format!(
        "read as data by the project's diagnosis, the published model is the thesis's drive with J = {:.4} kg·m² (component value {}), b = {:.3} N·m·s/rad ({:.3}) and the pseudo-dynamics pair {:.2} / {:.2} Hz",
        value(PlantParam::LoadInertia).unwrap_or(p.inertia),
        p.inertia,
        value(PlantParam::FrictionViscous).unwrap_or(p.viscous_friction),
        p.viscous_friction,
        value(PlantParam::ComplianceZeroFreq).unwrap_or(f64::NAN),
        value(PlantParam::CompliancePoleFreq).unwrap_or(f64::NAN),
    );
    for r in rows.iter_mut() {
        let calibrated = format!(
            "On the plant FMU calibrated to it it {}; with the rate measured without the encoder's {} Hz filter, which the published model lacks, it {}.",
            tracking(&r.calibrated),
            p.encoder_filter_freq,
            tracking(&r.calibrated_unfiltered)
        );
        let why = if r.case.starts_with("3.2 gimbal") {
            "The thesis's 6.5 Hz / 30° / 0.3 s are the real gimbal's (its 4 Hz ring and 90 Hz mode, Fig. 3.4, are in no model); on the plant FMU (component values) the 1.5 V output limit and the bus saturate the step, which sets the 0.43 s rise.".to_string()
        } else if r.case.starts_with("3.2 model") {
            "On the published model K = 9 with the model filterset leaves 9° of phase margin (68 % overshoot), far from the thesis's 60°: the thesis's loop cannot have had this gain at this input point; on the plant FMU (component values) the same filterset gives 57° and 1.9 % overshoot, close to the thesis's 60° / 8 %.".into()
        } else if r.case.starts_with("3.3 model") {
            "Table 3.3 repeats the design with 0.03 s / 2 %; neither reading matches the published model (0.010 s / 69 %); the plant FMU's 1.9 % overshoot supports Table 3.3's overshoot, not its rise time, which saturation limits to 0.45 s.".into()
        } else if r.case.contains("PP −30") {
            "The overshoot matches the thesis (371 vs 370 %) though our K is python-control's (thesis K3 = −493.87 vs −558.47); on the plant FMU with the component values it saturates and settles near 0.".into()
        } else if r.case.contains("PP −10") {
            "No overshoot, as in the thesis, but 10× faster on the ideal linear loop; on the plant FMU with the component values it does not track; the same poles designed on the plant's own model do (gimbal simulate --law pole-placement).".into()
        } else {
            "Rise time and zero overshoot agree with the thesis (0.137 vs 0.12 s) although the thesis prints two LQR gains (§3.4, Table 3.3) that are not python-control's; on the plant FMU with the component values it does not track.".into()
        };
        r.note = format!(
            "{why} The component values are not the published model's: {reading}. {calibrated}"
        );
    }
}
