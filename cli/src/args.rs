//! Argument parsing shared by the commands.

use std::path::{Path, PathBuf};

use gimbal_diagnose::records::{ColumnMap, Layout, RECORD_SIGNALS};
use gimbal_sim::analysis::read_columns;
use gimbal_sim::design::Method;
use gimbal_sim::parameters::last_value;
use gimbal_sim::simulate::{choice_value, ControllerParam, Filterset, Law, RateCommand};

/// Parse `NAME=VALUE` (for `--set`); `true` and `false` are 1 and 0, and a controller choice
/// (`law`, `feedback`, `classical.filterset`, `design.model`) takes its names as well as its
/// values (`law=lqr`, `law=pole-placement`, `law=3`).
pub fn parse_assignment(text: &str) -> Result<(String, f64), String> {
    let (name, value) = text.split_once('=').ok_or_else(|| {
        let set = crate::said_flag("--set");
        format!("{set} {text:?}: expected NAME=VALUE")
    })?;
    assignment(name.trim(), value)
}

/// The parameter `name` set to the value spelled `value`: a number, `true` or `false`, or one
/// of a controller choice's names (see [`parse_assignment`]).
pub fn assignment(name: &str, value: &str) -> Result<(String, f64), String> {
    let set = crate::said_flag("--set");
    let value = match (value.trim(), choice_value(name, value)) {
        ("true", _) => 1.0,
        ("false", _) => 0.0,
        (_, Some(choice)) => choice.map_err(|e| format!("{set} {e}"))? as f64,
        (v, None) => v
            .parse::<f64>()
            .map_err(|_| format!("{set} {name}: {v:?} is not a number"))?,
    };
    Ok((name.to_string(), value))
}

/// One of the named values of an option (`gauss-seidel`, `stepped-sine`, `hann`), as the
/// command line's parser reads it, for callers that do not go through it.
pub fn choice<E: clap::ValueEnum>(text: &str) -> Result<E, String> {
    E::from_str(text, true).map_err(|_| {
        let names: Vec<String> = E::value_variants()
            .iter()
            .filter_map(|v| v.to_possible_value())
            .map(|v| v.get_name().to_string())
            .collect();
        format!("{text:?} is none of {}", names.join(", "))
    })
}

/// Where a record's signals are in its file: the columns named after signals, or a map.
#[derive(clap::Args, Debug, Default)]
pub struct RecordLayoutArgs {
    /// Which column is which signal: SIGNAL=COLUMN[*SCALE],... with SIGNAL time, u_cmd,
    /// rate_cmd, tau_ext, omega_base, theta, theta_meas, omega, omega_meas or current; COLUMN a
    /// CSV header (or its number from 1 without a header), a MATLAB variable, or VAR[:,K] for
    /// column K of a matrix; SCALE the factor into the SI unit.
    #[arg(long)]
    pub columns: Option<String>,
    /// The sample interval (s), for a file without a time column.
    #[arg(long, allow_negative_numbers = true)]
    pub sample_time: Option<f64>,
}

impl RecordLayoutArgs {
    /// The parsed `--columns`, if given.
    pub fn column_map(&self) -> Result<Option<ColumnMap>, String> {
        self.columns
            .as_deref()
            .map(|c| {
                ColumnMap::parse(c, RECORD_SIGNALS)
                    .map_err(|e| format!("{}: {e}", crate::said_flag("--columns")))
            })
            .transpose()
    }

    /// The layout, with the map parsed by [`Self::column_map`].
    pub fn layout<'a>(&self, columns: Option<&'a ColumnMap>) -> Layout<'a> {
        Layout {
            columns,
            sample_time: self.sample_time,
        }
    }

    /// Whether either was given.
    pub fn given(&self) -> bool {
        self.columns.is_some() || self.sample_time.is_some()
    }
}

/// A control law as a user types it (`classical`, `pole-placement`, `pole_placement`, `place`,
/// `lqr`, or the FMU's values 1, 2, 3).
pub fn parse_law(text: &str) -> Result<Law, String> {
    Law::parse(text).ok_or_else(|| format!("{text:?} is none of {}", Law::spellings()))
}

/// A rate command as a user types it: `step:RATE`, `sine:AMPLITUDE:FREQ_HZ`, `ramp:SLOPE`
/// (rad/s, Hz, rad/s²), or a CSV file with `time` and `rate_cmd` columns (interpolated
/// linearly, held beyond its ends), such as `gimbal simulate -o` writes.
pub fn parse_rate_command(text: &str) -> Result<RateCommand, String> {
    let flag = crate::said_flag("--rate-cmd");
    let number = |field: &str, what: &str| {
        field
            .trim()
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| format!("{flag} {text}: the {what} {field:?} is not a number"))
    };
    let fields: Vec<&str> = text.split(':').collect();
    match fields.as_slice() {
        ["step", rate] => Ok(RateCommand::Step(number(rate, "rate")?)),
        ["sine", amplitude, freq] => Ok(RateCommand::Sine {
            amplitude: number(amplitude, "amplitude")?,
            freq_hz: number(freq, "frequency")?,
        }),
        ["ramp", slope] => Ok(RateCommand::Ramp {
            slope: number(slope, "slope")?,
        }),
        [kind @ ("step" | "sine" | "ramp"), ..] => Err(format!(
            "{flag} {text}: {kind} takes {}",
            match *kind {
                "sine" => "sine:AMPLITUDE:FREQ_HZ",
                "ramp" => "ramp:SLOPE",
                _ => "step:RATE",
            }
        )),
        _ => {
            let (time, rate) = read_columns(Path::new(text), "time", "rate_cmd")
                .map_err(|e| format!("{flag} {e}"))?;
            if time.is_empty() {
                return Err(format!("{flag} {text}: no rows"));
            }
            Ok(RateCommand::Series { time, rate })
        }
    }
}

/// A design method as a user types it: the state-feedback laws' names and values
/// (`place`, `pole_placement`, `pole-placement`, 2; `lqr`, 3).
pub fn parse_method(text: &str) -> Result<Method, String> {
    match Law::parse(text) {
        Some(Law::PolePlacement) => Ok(Method::Place),
        Some(Law::Lqr) => Ok(Method::Lqr),
        _ => Err(format!(
            "{text:?} is none of place (pole_placement, 2), lqr (3)"
        )),
    }
}

/// A filterset as a user types it (`gimbal`, `model`, `custom`, or 1, 2, 3).
pub fn parse_filterset(text: &str) -> Result<Filterset, String> {
    Filterset::parse(text).ok_or_else(|| format!("{text:?} is none of {}", Filterset::spellings()))
}

/// The controller's law and filterset, given by `--law` and `--filterset` or by `--set law=` and
/// `--set classical.filterset=`: one setting, however it is given.
#[derive(clap::Args, Debug, Clone)]
pub struct LawArgs {
    /// Control law: classical, pole_placement (or pole-placement, place) or lqr, or the FMU's
    /// values 1, 2, 3 [default: classical].
    #[arg(long, value_parser = parse_law)]
    pub law: Option<Law>,
    /// Filterset of the classical law: gimbal (Table 3.1, K = 5), model (K = 9) or custom (the
    /// classical.* parameters), or 1, 2, 3 [default: gimbal].
    #[arg(long, value_parser = parse_filterset)]
    pub filterset: Option<Filterset>,
}

impl LawArgs {
    /// The law and filterset in force with the assignments `set`: `--set` and the option say
    /// the same or the command is refused.
    pub fn resolve(&self, set: &[(String, f64)]) -> Result<(Law, Filterset), String> {
        Ok((
            one_setting(
                "--law",
                ControllerParam::Law,
                self.law,
                set,
                Law::from_i32,
                Law::name,
            )?
            .unwrap_or(Law::Classical),
            one_setting(
                "--filterset",
                ControllerParam::Filterset,
                self.filterset,
                set,
                Filterset::from_i32,
                Filterset::name,
            )?
            .unwrap_or(Filterset::Gimbal),
        ))
    }
}

/// The choice `name` from the option `flag` and the last `--set name=` of `set`, which must agree.
fn one_setting<T: Copy + PartialEq>(
    flag: &str,
    param: ControllerParam,
    option: Option<T>,
    set: &[(String, f64)],
    from: fn(i32) -> Option<T>,
    label: fn(T) -> &'static str,
) -> Result<Option<T>, String> {
    let name = param.name();
    let Some(value) = last_value(set, name) else {
        return Ok(option);
    };
    let assigned = (value.fract() == 0.0)
        .then(|| from(value as i32))
        .flatten()
        .ok_or_else(|| {
            let set = crate::said_flag("--set");
            format!("{set} {name}={value}: not one of its values")
        })?;
    match option {
        Some(x) if x != assigned => Err(format!(
            "{} {} and {name}={value} ({}) of {} or {} disagree: give one",
            crate::said_flag(flag),
            label(x),
            label(assigned),
            crate::said_flag("--set"),
            crate::said_flag("--params"),
        )),
        _ => Ok(Some(assigned)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn assignments_parse_numbers_and_booleans_and_name_what_is_wrong() {
        assert_eq!(parse_assignment("a.b = 2.5"), Ok(("a.b".into(), 2.5)));
        assert_eq!(parse_assignment("x=true"), Ok(("x".into(), 1.0)));
        assert!(parse_assignment("x").unwrap_err().contains("NAME=VALUE"));
        assert!(parse_assignment("x=y").unwrap_err().contains("x"));
    }

    #[test]
    fn every_spelling_of_a_law_is_the_same_law() {
        for text in [
            "pole-placement",
            "pole_placement",
            "Pole Placement",
            "place",
            "2",
        ] {
            assert_eq!(parse_law(text), Ok(Law::PolePlacement), "{text}");
        }
        assert_eq!(parse_assignment("law=lqr"), Ok(("law".into(), 3.0)));
        assert_eq!(
            parse_assignment("law = pole-placement"),
            Ok(("law".into(), 2.0))
        );
        assert_eq!(
            parse_assignment("feedback=gyro"),
            Ok(("feedback".into(), 2.0))
        );
        let wrong = parse_law("pid").unwrap_err();
        assert!(
            wrong.contains("classical (1)") && wrong.contains("lqr (3)"),
            "{wrong}"
        );
        assert!(parse_assignment("law=pid").unwrap_err().contains("law"));
        for text in ["place", "pole-placement", "pole_placement", "2"] {
            assert_eq!(parse_method(text), Ok(Method::Place), "{text}");
        }
        assert_eq!(parse_method("LQR"), Ok(Method::Lqr));
        assert!(parse_method("classical").is_err());
    }

    #[test]
    fn rate_commands_read_from_their_spelling_or_a_file() {
        assert_eq!(parse_rate_command("step:-0.5"), Ok(RateCommand::Step(-0.5)));
        assert_eq!(
            parse_rate_command("sine:0.3:2"),
            Ok(RateCommand::Sine {
                amplitude: 0.3,
                freq_hz: 2.0
            })
        );
        assert_eq!(
            parse_rate_command("ramp:0.2"),
            Ok(RateCommand::Ramp { slope: 0.2 })
        );
        assert!(parse_rate_command("sine:0.3")
            .unwrap_err()
            .contains("sine:AMPLITUDE:FREQ_HZ"));
        assert!(parse_rate_command("ramp:x")
            .unwrap_err()
            .contains("slope \"x\""));
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("cmd.csv");
        std::fs::write(&path, "time,rate_cmd\n0,0\n1,1\n").unwrap();
        let series = parse_rate_command(path.to_str().unwrap()).unwrap();
        assert_eq!(series.at(0.25), 0.25);
        assert_eq!(series.at(3.0), 1.0);
        std::fs::write(&path, "time,rate\n0,0\n").unwrap();
        let wrong = parse_rate_command(path.to_str().unwrap()).unwrap_err();
        assert!(
            wrong.contains("cmd.csv") && wrong.contains("rate_cmd"),
            "{wrong}"
        );
    }

    #[test]
    fn the_option_and_the_assignment_are_one_setting() {
        let given = |law| LawArgs {
            law,
            filterset: None,
        };
        let set = vec![("law".to_string(), 3.0)];
        assert_eq!(given(None).resolve(&set).unwrap().0, Law::Lqr);
        assert_eq!(given(Some(Law::Lqr)).resolve(&set).unwrap().0, Law::Lqr);
        let clash = given(Some(Law::Classical)).resolve(&set).unwrap_err();
        assert!(
            clash.contains("--law classical") && clash.contains("law=3 (lqr)"),
            "{clash}"
        );
        assert_eq!(
            given(None).resolve(&[]).unwrap(),
            (Law::Classical, Filterset::Gimbal)
        );
        let bad = given(None)
            .resolve(&[("law".to_string(), 7.0)])
            .unwrap_err();
        assert!(bad.contains("law=7"), "{bad}");
    }
}

/// Where the FMUs are: `--fmu-dir`, else `$GIMBAL_FMU_DIR`, else the first of the folders beside
/// the executable (`fmus/` of an installed copy, the repository's `build/fmus` for
/// `target/release/gimbal`) and the working directory's `build/fmus` that holds them, so that
/// the tool runs from any working directory.
#[derive(clap::Args, Debug, Clone, Default)]
pub struct FmuDirArg {
    /// Folder with GimbalAzimuthPlant.fmu and GimbalRateController.fmu [default: $GIMBAL_FMU_DIR,
    /// else beside the executable, else build/fmus].
    #[arg(long = "fmu-dir", env = "GIMBAL_FMU_DIR", value_name = "DIR")]
    pub given: Option<PathBuf>,
}

impl FmuDirArg {
    /// The folder, given or found; an error lists where it was looked for.
    pub fn resolve(&self) -> Result<PathBuf, String> {
        if let Some(dir) = &self.given {
            return Ok(dir.clone());
        }
        let candidates = fmu_dir_candidates();
        candidates
            .iter()
            .find(|dir| dir.join(gimbal_sim::cosim::PLANT_FMU).is_file())
            .cloned()
            .ok_or_else(|| {
                let places: Vec<String> = candidates.iter().map(|d| d.display().to_string()).collect();
                format!(
                    "no {} found (looked in {}): build them with bash scripts/build, or give --fmu-dir or GIMBAL_FMU_DIR",
                    gimbal_sim::cosim::PLANT_FMU,
                    places.join(", ")
                )
            })
    }
}

/// Beside the executable (an installed copy's `fmus/`, the repository's `build/fmus` two
/// levels above `target/release/`), then the working directory's `build/fmus`.
fn fmu_dir_candidates() -> Vec<PathBuf> {
    let mut out = Vec::new();
    if let Some(exe_dir) = std::env::current_exe()
        .ok()
        .and_then(|e| e.canonicalize().ok())
        .and_then(|e| e.parent().map(Path::to_path_buf))
    {
        out.push(exe_dir.join("fmus"));
        if let Some(repo) = exe_dir.parent().and_then(Path::parent) {
            out.push(repo.join("build").join("fmus"));
        }
    }
    out.push(PathBuf::from("build").join("fmus"));
    out
}
