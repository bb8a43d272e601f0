//! Where a design model comes from: the thesis's published linear model, the plant's own
//! linearisation (with parameter overrides), or a JSON file with `A`, `B`, `C`, `D`.

use std::path::Path;

use control_design::{DMatrix, StateSpace};
use gimbal_physics::{LinearDrive, RateSensor};
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result, Setting};
use crate::parameters::plant_params;

/// A design model with names for its states.
pub struct DesignModel {
    /// What it is, for reports.
    pub name: String,
    /// The model from `u_cmd` to the measured rate.
    pub ss: StateSpace,
    /// A name per state.
    pub states: Vec<String>,
}

/// The thesis's published linearisation (§3.4), rate loop: the 3-state model A[2..4, 2..4],
/// B[2..4] whose output is the rate (docs/MODEL.md §3).
pub fn thesis_linear() -> DesignModel {
    DesignModel {
        name: "thesis-linear (published 3-state rate-loop model, thesis §3.4)".into(),
        ss: gimbal_controller::thesis_linear(),
        states: vec!["rate".into(), "pseudo.1".into(), "pseudo.2".into()],
    }
}

/// The plant FMU's own linearisation at rest (friction reduced to its viscous part): the
/// rate loop from `u_cmd` to `omega_meas`.
pub fn plant(overrides: &[(String, f64)]) -> Result<DesignModel> {
    let params = plant_params(overrides)?;
    if params.extension.delay > 0.0 {
        return Err(Error::setting(
            Setting::Set,
            "extension.delay: a pure delay has no finite state-space design model",
        ));
    }
    let rate = LinearDrive::new(&params)
        .map_err(|e| e.to_string())?
        .rate_loop(&params, RateSensor::Encoder);
    let n = rate.a.nrows();
    Ok(DesignModel {
        name: "plant (GimbalAzimuthPlant linearised at rest, u_cmd -> omega_meas)".into(),
        ss: StateSpace::new(rate.a, rate.b, rate.c, DMatrix::zeros(1, 1))
            .map_err(|e| e.to_string())?,
        states: rate.states.iter().take(n).map(|s| s.to_string()).collect(),
    })
}

/// A model file: `{"A": [[..]], "B": [[..]], "C": [[..]], "D": [[..]]}` (rows of numbers).
#[derive(Deserialize, Serialize)]
pub struct ModelFile {
    /// State matrix rows.
    #[serde(rename = "A")]
    pub a: Vec<Vec<f64>>,
    /// Input matrix rows.
    #[serde(rename = "B")]
    pub b: Vec<Vec<f64>>,
    /// Output matrix rows.
    #[serde(rename = "C")]
    pub c: Vec<Vec<f64>>,
    /// Feedthrough rows (zeros when absent).
    #[serde(rename = "D", default)]
    pub d: Option<Vec<Vec<f64>>>,
}

/// Rows of numbers into a matrix; every row must have the same length.
pub fn matrix(rows: &[Vec<f64>], what: &str) -> Result<DMatrix<f64>> {
    let cols = rows.first().map_or(0, Vec::len);
    if let Some((i, row)) = rows.iter().enumerate().find(|(_, r)| r.len() != cols) {
        return Err(format!(
            "{what}: row {} has {} entries, row 1 has {cols}",
            i + 1,
            row.len()
        )
        .into());
    }
    Ok(DMatrix::from_fn(rows.len(), cols, |i, j| rows[i][j]))
}

/// Rows of a matrix, for JSON output.
pub fn rows(m: &DMatrix<f64>) -> Vec<Vec<f64>> {
    (0..m.nrows())
        .map(|i| m.row(i).iter().copied().collect())
        .collect()
}

/// Read a model file; errors name the file.
pub fn from_file(path: &Path) -> Result<DesignModel> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let file: ModelFile =
        serde_json::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))?;
    let at = |what: &str| format!("{}: {what}", path.display());
    let a = matrix(&file.a, &at("A"))?;
    let b = matrix(&file.b, &at("B"))?;
    let c = matrix(&file.c, &at("C"))?;
    let d = match &file.d {
        Some(d) => matrix(d, &at("D"))?,
        None => DMatrix::zeros(c.nrows(), b.ncols()),
    };
    let ss = StateSpace::new(a, b, c, d).map_err(|e| format!("{}: {e}", path.display()))?;
    let states = (1..=ss.order()).map(|k| format!("x{k}")).collect();
    Ok(DesignModel {
        name: path.display().to_string(),
        ss,
        states,
    })
}

/// Resolve `--model`: `thesis-linear`, `plant`, or a path to a model file.
pub fn load(model: &str, overrides: &[(String, f64)]) -> Result<DesignModel> {
    match model {
        "thesis-linear" => {
            if !overrides.is_empty() {
                return Err(Error::setting(
                    Setting::Set,
                    "applies to the plant model only (thesis-linear has its published numbers)",
                ));
            }
            Ok(thesis_linear())
        }
        "plant" => plant(overrides),
        path => from_file(Path::new(path)),
    }
}
