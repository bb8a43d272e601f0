//! Diagnosis of a measured frequency response against the plant model: what the simulation
//! gets wrong, the named causes, the extended model (the plant FMU's own parameters where they
//! can hold an effect) and the gain, optionally measured on the FMU itself by stepped sines.

use std::collections::BTreeMap;
use std::f64::consts::TAU;
use std::path::Path;

use control_design::Complex;
use gimbal_physics::{DriveParams, PlantParam};
use identify::diagnose::{
    central_jacobian, positive_least_squares, search, Errors, Finding, Noise, Residual,
};
use identify::effects::Effect as FrfEffect;
use identify::frf::Frf;
use serde::Serialize;

use crate::effects::{Combination, Effect, TwoMass};
use crate::records::uncertainty::{self, Uncertainty};
use gimbal_sim::cosim::Fmus;
use gimbal_sim::error::Result;
use gimbal_sim::frf::{analytic, output_index, stepped_sine};
use gimbal_sim::parameters::{named, plant_params, PlantValues};
use nalgebra::DVector;

/// RMS errors of a response against a measurement.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ErrorReport {
    /// RMS of the gain error (dB).
    pub mag_rms_db: f64,
    /// RMS of the phase error (deg).
    pub phase_rms_deg: f64,
    /// Frequency of the largest gain error (Hz).
    pub worst_hz: f64,
    /// Band holding the central 80 % of the squared error (Hz).
    pub band_hz: [f64; 2],
}

impl From<Errors> for ErrorReport {
    fn from(e: Errors) -> Self {
        Self {
            mag_rms_db: e.mag_rms_db,
            phase_rms_deg: e.phase_rms_deg,
            worst_hz: e.worst_hz,
            band_hz: [e.band_hz.0, e.band_hz.1],
        }
    }
}

/// The measurement noise of a response, as estimated from the data.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct NoiseReport {
    /// Standard deviation of the gain (dB).
    pub mag_db: f64,
    /// Standard deviation of the phase (deg).
    pub phase_deg: f64,
}

impl From<Noise> for NoiseReport {
    fn from(n: Noise) -> Self {
        Self {
            mag_db: n.mag_db(),
            phase_deg: n.phase_deg(),
        }
    }
}

/// A fault of a measured response the diagnosis can see.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum FrfDataFinding {
    /// A band where the analyser's coherence is low: the response there is mostly noise or a
    /// disturbance (the fit already weights those points down).
    LowCoherence {
        /// Always "coherence".
        signal: &'static str,
        /// The band (Hz).
        band_hz: [f64; 2],
        /// The lowest coherence in it.
        min_coherence: f64,
        /// Points in it.
        points: usize,
    },
}

/// Coherence below this marks a point as unreliable.
const LOW_COHERENCE: f64 = 0.8;

/// The bands of `frf` with low coherence.
fn low_coherence(frf: &Frf) -> Vec<FrfDataFinding> {
    let Some(coherence) = &frf.coherence else {
        return Vec::new();
    };
    let mut out = Vec::new();
    let mut k = 0;
    while k < coherence.len() {
        if coherence[k] >= LOW_COHERENCE {
            k += 1;
            continue;
        }
        let start = k;
        while k < coherence.len() && coherence[k] < LOW_COHERENCE {
            k += 1;
        }
        out.push(FrfDataFinding::LowCoherence {
            signal: "coherence",
            band_hz: [frf.freq_hz[start], frf.freq_hz[k - 1]],
            min_coherence: coherence[start..k].iter().copied().fold(1.0, f64::min),
            points: k - start,
        });
    }
    out
}

/// One named effect.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FrfFinding {
    /// Its name in the vocabulary.
    pub effect: &'static str,
    /// Its parameters.
    pub params: BTreeMap<&'static str, f64>,
    /// What it means physically (for an effect outside the band: what the data bound).
    pub cause: String,
    /// Whether its frequencies lie inside the measured band: identified, not only bounded.
    pub within_band: bool,
    /// The two-mass reading of a compliance pair, when it has a physical one.
    pub physical: Option<TwoMass>,
    /// Whether the data determine the effect's own parameters; false when they determine only
    /// combinations of plant parameters (a gain, the rigid drive's dynamics, a winding's pole).
    pub identifiable: bool,
    /// Those combinations, measured and modelled.
    pub combinations: Vec<Combination>,
    /// The plant parameters that could carry them (`plant_parameters` says which were changed).
    pub carried_by: Vec<PlantParam>,
    /// The plant FMU parameters that model it (empty when it stays outside the FMU).
    pub plant_parameters: BTreeMap<PlantParam, f64>,
    /// RMS gain error left once it is applied (dB).
    pub mag_rms_db_after: f64,
    /// RMS phase error left (deg).
    pub phase_rms_deg_after: f64,
    /// The BIC change when it was kept.
    pub delta_bic: f64,
}

/// The diagnosis of a frequency response, as `gimbal diagnose --json` prints it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FrfDiagnosis {
    /// The measurement file.
    pub file: String,
    /// The measured output.
    pub output: String,
    /// Frequency points.
    pub points: usize,
    /// The measurement noise.
    pub noise: NoiseReport,
    /// The baseline model's errors.
    pub baseline: ErrorReport,
    /// The effects named.
    pub findings: Vec<FrfFinding>,
    /// The extended model's errors.
    pub extended: ErrorReport,
    /// What the extended model leaves above the noise (`None` when the rest is noise).
    pub unexplained: Option<ErrorReport>,
    /// The calibrated plant FMU's errors, measured by stepped sines (when asked for).
    pub extended_fmu: Option<ErrorReport>,
    /// The plant FMU parameters of the extension.
    pub extended_parameters: BTreeMap<PlantParam, f64>,
    /// Effects applied as factors on the response because the plant has no place for them.
    pub extension_effects: Vec<&'static str>,
    /// Faults of the measurement itself (empty when clean).
    pub data_findings: Vec<FrfDataFinding>,
    /// What the response says of the calibrated values (std, 95 % interval, correlations), from
    /// the Jacobian of the extended plant's weighted errors; `None` with nothing calibrated.
    pub uncertainty: Option<Uncertainty>,
}

/// The diagnosis with what its plot shows and the calibrated parameters.
pub struct FrfOutcome {
    /// The report.
    pub diagnosis: FrfDiagnosis,
    /// The measurement.
    pub measured: Frf,
    /// The baseline model's response at the measured frequencies.
    pub model: Vec<Complex<f64>>,
    /// The extended model's response.
    pub extended_model: Vec<Complex<f64>>,
    /// The plant FMU parameters of the extension (to write as `.ssv`).
    pub calibrated: PlantValues,
}

/// Whether plant `parameters` act on `output`: the `extension.*` parameters shape the measured
/// rate `omega_meas` alone, so a response of `omega` or `current` keeps such an effect as an
/// extension of the response instead (the extended model then still explains what it found).
fn carried_by(parameters: &[(PlantParam, f64)], output: &str) -> bool {
    output == "omega_meas" || !parameters.iter().any(|(p, _)| p.is_measurement_extension())
}

/// The effects multiply the response, but the plant's parameters do not always do what the
/// effect they were read from does (a compliance pair inside the back-EMF loop; a mechanical pole
/// and a pair read off one product). When the extended plant explains the data clearly worse
/// than its effects (`explained`, their weighted sum of squares), its calibrated values are
/// refitted on the plant's own response (`model_of`), starting from the mapped ones; returns the
/// plant and the values that changed.
fn refit_on_the_plant(
    measured: &Frf,
    extended: DriveParams,
    calibrated: &BTreeMap<PlantParam, f64>,
    explained: f64,
    model_of: &(dyn Fn(&DriveParams) -> Result<Vec<Complex<f64>>> + Sync),
) -> (DriveParams, PlantValues) {
    let weighted = |plant: &DriveParams| -> Option<Vec<f64>> {
        plant.validate().ok()?;
        Some(Residual::new(measured, &model_of(plant).ok()?).weighted())
    };
    let sse = |plant: &DriveParams| {
        weighted(plant).map_or(f64::INFINITY, |r| r.iter().map(|v| v * v).sum())
    };
    let refittable: PlantValues = calibrated
        .iter()
        .filter(|(p, v)| **v > 0.0 && p.is_real())
        .map(|(p, v)| (*p, *v))
        .collect();
    if refittable.is_empty() || sse(&extended) <= REFIT_MARGIN * explained.max(f64::MIN_POSITIVE) {
        return (extended, Vec::new());
    }
    let with = |values: &[f64]| {
        let mut plant = extended;
        for ((param, _), v) in refittable.iter().zip(values) {
            plant.set(*param, *v);
        }
        Some(plant)
    };
    let x0: Vec<f64> = refittable.iter().map(|(_, v)| *v).collect();
    let x = positive_least_squares(&|values: &[f64]| weighted(&with(values)?), &x0);
    match with(&x) {
        Some(plant) if sse(&plant) < sse(&extended) => (
            plant,
            refittable
                .iter()
                .zip(&x)
                .map(|((p, _), v)| (*p, *v))
                .collect(),
        ),
        _ => (extended, Vec::new()),
    }
}

/// The uncertainty of the calibrated values of `extended` (its positive real parameters among
/// `calibrated`) on the response `measured`: the Jacobian of the weighted errors of the plant's
/// own response (`model_of`), in the values' logarithms and mapped back.
fn calibrated_uncertainty(
    measured: &Frf,
    extended: &DriveParams,
    calibrated: &BTreeMap<PlantParam, f64>,
    model_of: &(dyn Fn(&DriveParams) -> Result<Vec<Complex<f64>>> + Sync),
) -> Option<Uncertainty> {
    let fitted: PlantValues = calibrated
        .iter()
        .filter(|(p, v)| **v > 0.0 && p.is_real())
        .map(|(p, _)| (*p, extended.get(*p)))
        .collect();
    if fitted.is_empty() {
        return None;
    }
    let weighted = |theta: &DVector<f64>| -> Option<DVector<f64>> {
        let mut plant = *extended;
        for ((param, _), t) in fitted.iter().zip(theta.iter()) {
            plant.set(*param, t.exp());
        }
        plant.validate().ok()?;
        let r = Residual::new(measured, &model_of(&plant).ok()?).weighted();
        Some(DVector::from_vec(r))
    };
    let theta = DVector::from_iterator(fitted.len(), fitted.iter().map(|(_, v)| v.ln()));
    let residual = weighted(&theta)?;
    let mut jacobian = central_jacobian(&theta, &weighted)?;
    // d/dx = d/dθ / x.
    for (c, (_, value)) in fitted.iter().enumerate() {
        jacobian.column_mut(c).unscale_mut(*value);
    }
    uncertainty::from_jacobian(&named(&fitted), &jacobian, &residual)
}

/// The extended plant is refitted when it leaves more than this times what its effects leave.
const REFIT_MARGIN: f64 = 1.2;

/// Diagnose the response in `path` against the plant with parameters `plant`; with `rerun`,
/// also measure the calibrated plant FMU in that folder by stepped sines (`progress` hears of
/// each point).
pub fn diagnose_frf(
    path: &Path,
    plant: &[(String, f64)],
    rerun: Option<&Path>,
    progress: &dyn Fn(usize, usize, f64),
) -> Result<FrfOutcome> {
    let measured = Frf::read(path).map_err(|e| e.to_string())?;
    diagnose_response(measured, path, plant, rerun, progress)
}

/// The findings of a search read into the plant, each on top of the ones before it (a second
/// lag is a filter, not a second winding).
struct Extension {
    /// The plant with every finding the plant has a place for.
    plant: DriveParams,
    /// The plant parameters those findings set.
    calibrated: BTreeMap<PlantParam, f64>,
    /// The effects the plant has no place for, kept as factors on its response.
    unmapped: Vec<FrfEffect>,
    /// The findings as reported.
    findings: Vec<FrfFinding>,
}

impl Extension {
    /// The search's `found` effects on `base`, for a response of `output` over `band` (Hz).
    fn read(found: &[Finding], base: &DriveParams, output: &str, band: (f64, f64)) -> Self {
        let mut ext = Extension {
            plant: *base,
            calibrated: BTreeMap::new(),
            unmapped: Vec::new(),
            findings: Vec::new(),
        };
        for f in found {
            let effect = Effect::from_frf(&f.effect);
            let cause = effect.cause_within(&ext.plant, band);
            let physical = effect.two_mass(&ext.plant);
            let reading = effect.reading(&ext.plant, band);
            let parameters = effect
                .plant_parameters(&ext.plant)
                .filter(|p| carried_by(p, output))
                .unwrap_or_default();
            if parameters.is_empty() {
                ext.unmapped.push(f.effect.clone());
            }
            for (param, value) in &parameters {
                ext.plant.set(*param, *value);
                ext.calibrated.insert(*param, *value);
            }
            ext.findings.push(FrfFinding {
                effect: effect.name(),
                params: effect.params(),
                cause,
                within_band: effect.within_band(band),
                physical,
                identifiable: reading.identifiable,
                combinations: reading.combinations,
                carried_by: reading.carried_by,
                plant_parameters: parameters.into_iter().collect(),
                mag_rms_db_after: f.after.mag_rms_db,
                phase_rms_deg_after: f.after.phase_rms_deg,
                delta_bic: f.delta_bic,
            });
        }
        ext
    }

    /// A response of the plant at `freq_hz` with the unmapped effects multiplied in.
    fn with_unmapped(&self, h: &[Complex<f64>], freq_hz: &[f64]) -> Vec<Complex<f64>> {
        h.iter()
            .zip(freq_hz)
            .map(|(h, &f)| self.unmapped.iter().fold(*h, |acc, e| acc * e.response(f)))
            .collect()
    }
}

/// The index of the modelled output `measured` is a response of, from `u_cmd`; the error names
/// `path`.
fn modelled_output(measured: &Frf, path: &Path) -> Result<usize> {
    if measured.input != "u_cmd" {
        return Err(format!(
            "{}: input {:?}: only u_cmd is modelled",
            path.display(),
            measured.input
        )
        .into());
    }
    Ok(output_index(&measured.output).map_err(|e| format!("{}: {e}", path.display()))?)
}

/// The errors of the plant FMU in `dir` with `plant` and the extension's calibrated values,
/// measured by stepped sines at the measured frequencies (`progress` hears of each point).
fn rerun_fmu(
    dir: &Path,
    plant: &[(String, f64)],
    ext: &Extension,
    measured: &Frf,
    progress: &dyn Fn(usize, usize, f64),
) -> Result<ErrorReport> {
    let mut assignments = plant.to_vec();
    // A linear test: friction's nonlinear part off, as the measured response is small-signal.
    let linear = [
        (PlantParam::FrictionStatic, 0.0),
        (PlantParam::FrictionCoulomb, 0.0),
    ];
    let calibrated = ext.calibrated.iter().map(|(p, v)| (*p, *v));
    assignments.extend(named(&calibrated.chain(linear).collect::<Vec<_>>()));
    let fmus = Fmus::load(dir, false)?;
    let h = stepped_sine(
        &fmus,
        &assignments,
        &measured.output,
        &measured.freq_hz,
        progress,
    )?;
    let h = ext.with_unmapped(&h, &measured.freq_hz);
    Ok(Residual::new(measured, &h).errors().into())
}

/// [`diagnose_frf`] on a response `measured` already read, from `path` (a name for the report).
pub fn diagnose_response(
    measured: Frf,
    path: &Path,
    plant: &[(String, f64)],
    rerun: Option<&Path>,
    progress: &dyn Fn(usize, usize, f64),
) -> Result<FrfOutcome> {
    let output = modelled_output(&measured, path)?;
    let base = plant_params(plant)?;
    let model = analytic(&base, output, &measured.freq_hz)?;
    // The rate's response carries the static-motor drive's mechanical pole, which the data can
    // move (a drive heavier, more damped or with other motor constants than modelled).
    let rate = measured.output != "current";
    let model_pole = (rate && !base.winding_state()).then(|| base.mechanical_pole_hz());
    let residual = Residual::new(&measured, &model)
        .with_model_pole(model_pole)
        .centred_on_the_data();
    let band = (
        measured.freq_hz[0],
        *measured.freq_hz.last().expect("a response has points"),
    );
    let found = search(&residual);
    let mut ext = Extension::read(&found, &base, &measured.output, band);
    let model_of = |plant: &DriveParams| -> Result<Vec<Complex<f64>>> {
        let h = analytic(plant, output, &measured.freq_hz)?;
        Ok(ext.with_unmapped(&h, &measured.freq_hz))
    };
    let found_effects: Vec<FrfEffect> = found.iter().map(|f| f.effect.clone()).collect();
    let explained = residual.without(&found_effects).sse();
    let (extended, refit) =
        refit_on_the_plant(&measured, ext.plant, &ext.calibrated, explained, &model_of);
    let extended_model = model_of(&extended)?;
    let mut calibrated = ext.calibrated.clone();
    calibrated.extend(refit);
    let uncertainty = calibrated_uncertainty(&measured, &extended, &calibrated, &model_of);
    ext.plant = extended;
    ext.calibrated = calibrated;
    let left = Residual::new(&measured, &extended_model);
    let after = left.errors();
    // The roughness of what the extension leaves: the fitted effects take the smooth part (a
    // washout's curvature would otherwise pass for noise), and cannot take the rough one.
    let noise = left.noise();
    let unexplained = (!left.is_noise(&noise)).then(|| after.into());
    let extended_fmu = rerun
        .map(|dir| rerun_fmu(dir, plant, &ext, &measured, progress))
        .transpose()?;
    let diagnosis = FrfDiagnosis {
        file: path.display().to_string(),
        output: measured.output.clone(),
        points: measured.freq_hz.len(),
        noise: noise.into(),
        baseline: residual.errors().into(),
        extended: after.into(),
        unexplained,
        extended_fmu,
        extension_effects: ext.unmapped.iter().map(|e| e.kind.name()).collect(),
        extended_parameters: ext.calibrated.clone(),
        data_findings: low_coherence(&measured),
        uncertainty,
        findings: ext.findings,
    };
    Ok(FrfOutcome {
        diagnosis,
        measured,
        model,
        extended_model,
        calibrated: ext.calibrated.into_iter().collect(),
    })
}

/// The plant FMU's parameters calibrated to the thesis's published model: its rate response
/// through the encoder's filter (what a measured `omega_meas` would be), 200 points from 0.5 to
/// 150 Hz, diagnosed as data; what the reproduction of the thesis's tables runs on.
pub fn published_plant() -> Result<PlantValues> {
    let model = gimbal_sim::reproduce::thesis_model();
    let p = DriveParams::default();
    let wc = TAU * p.encoder_filter_freq;
    let freq_hz: Vec<f64> = (0..200)
        .map(|k| 0.5 * (150.0f64 / 0.5).powf(k as f64 / 199.0))
        .collect();
    let h: Vec<Complex<f64>> = freq_hz
        .iter()
        .map(|f| {
            let s = Complex::new(0.0, TAU * f);
            let filter = wc * wc / (s * s + 2.0 * p.encoder_filter_damping * wc * s + wc * wc);
            model.freqresp(TAU * f) * filter
        })
        .collect();
    let measured = Frf::from_complex(freq_hz, &h, "u_cmd", "omega_meas");
    let outcome = diagnose_response(
        measured,
        Path::new("the published model"),
        &[],
        None,
        &|_, _, _| {},
    )?;
    Ok(outcome.calibrated)
}
