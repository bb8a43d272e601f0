//! `fmi-run`: run any FMI 2.0 FMU through this master on given communication points, as
//! co-simulation or (`--model-exchange`) integrated by the master, and print every output at
//! each, as JSON (Reals to the last bit). For comparing the
//! master with other masters (fmpy's `simulate_fmu`) on other exporters' FMUs, and for checking
//! that saved and serialized states repeat a run.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Parser;
use fmi_master::{Causality, Error, Fmu, Instance, Kind, Status, Value};
use serde_json::{json, Value as Json};

/// Run an FMU on communication points and print its outputs.
#[derive(Parser)]
#[command(name = "fmi-run", version)]
struct Args {
    /// The .fmu file.
    fmu: PathBuf,
    /// The communication points (s), comma-separated, the first the start time.
    #[arg(long, value_delimiter = ',', required = true, num_args = 1..)]
    points: Vec<f64>,
    /// A start value (NAME=VALUE, repeatable), typed by the variable: a number, 0/1 for a
    /// Boolean, any text for a String. Set before initialisation, as fmpy sets start values.
    #[arg(long = "set", value_parser = assignment)]
    set: Vec<(String, String)>,
    /// Unpack the FMU inside this folder (default: the system's temporary folder).
    #[arg(long)]
    unpack_in: Option<PathBuf>,
    /// Save and serialize the state at this point's index, then repeat the rest of the run from
    /// the restored state and from the state deserialized into a fresh instance.
    #[arg(long)]
    repeat_from: Option<usize>,
    /// Run the FMU's Model Exchange interface, integrated by the master (Dormand–Prince 5(4)
    /// with event location) between the points.
    #[arg(long)]
    model_exchange: bool,
    /// The integrator's relative tolerance (with --model-exchange); the absolute tolerance of
    /// each state is this times its nominal.
    #[arg(long, default_value_t = 1e-6)]
    tolerance: f64,
}

fn assignment(text: &str) -> Result<(String, String), String> {
    text.split_once('=')
        .map(|(n, v)| (n.to_string(), v.to_string()))
        .ok_or_else(|| format!("{text:?}: expected NAME=VALUE"))
}

/// The outputs of a run: one row per point reached, and where the FMU ended it early.
struct Run {
    rows: Vec<Json>,
    ended_at: Option<f64>,
}

fn as_json(value: Value) -> Json {
    match value {
        Value::Real(v) => json!(v),
        Value::Integer(v) => json!(v),
        Value::Boolean(v) => json!(v),
        Value::String(v) => json!(v),
    }
}

/// Time and every output, in file order, each followed by its aliases.
fn sample(inst: &Instance, time: f64) -> Result<Json, Error> {
    let mut row = vec![json!(time)];
    for v in outputs(inst.fmu()) {
        let value = as_json(inst.get_value(v)?);
        row.extend(std::iter::repeat_n(value, 1 + v.aliases.len()));
    }
    Ok(Json::Array(row))
}

fn outputs(fmu: &Fmu) -> impl Iterator<Item = &fmi_master::ScalarVariable> {
    fmu.description()
        .variables
        .iter()
        .filter(|v| v.causality == Causality::Output)
}

/// The names of the columns after time: each output's, then its aliases'.
fn output_names(fmu: &Fmu) -> Vec<String> {
    outputs(fmu)
        .flat_map(|v| std::iter::once(&v.name).chain(&v.aliases).cloned())
        .collect()
}

/// A started instance: start values set, initialised.
fn started<'a>(fmu: &'a Fmu, name: &str, args: &Args) -> Result<Instance<'a>, Error> {
    let stop = *args.points.last().expect("points are required");
    let mut inst = if args.model_exchange {
        fmu.instantiate_model_exchange(name, args.tolerance)?
    } else {
        fmu.instantiate(name)?
    };
    inst.setup_experiment(args.points[0], Some(stop))?;
    for (name, text) in &args.set {
        let variable = fmu.description().variable(name)?;
        let value = match variable.kind {
            Kind::String => Value::String(text.clone()),
            _ => variable.value_of(text.parse().map_err(|_| Error::BadText {
                name: name.clone(),
                value: text.clone(),
            })?)?,
        };
        inst.set_value(variable, value)?;
    }
    inst.enter_initialization_mode()?;
    inst.exit_initialization_mode()?;
    Ok(inst)
}

/// Step from point `from` to the last, sampling after each step; an FMU that ends the run
/// (fmi2Discard with fmi2Terminated) is sampled at its last successful time, as fmpy does.
fn steps(inst: &mut Instance, points: &[f64], from: usize) -> Result<Run, Error> {
    let mut rows = Vec::new();
    for k in from + 1..points.len() {
        match inst.do_step(points[k - 1], points[k] - points[k - 1]) {
            Ok(()) => rows.push(sample(inst, points[k])?),
            Err(Error::Call {
                status: Status::Discard,
                ..
            }) if inst.terminated()? => {
                let at = inst.last_successful_time()?;
                rows.push(sample(inst, at)?);
                return Ok(Run {
                    rows,
                    ended_at: Some(at),
                });
            }
            Err(e) => return Err(e),
        }
    }
    Ok(Run {
        rows,
        ended_at: None,
    })
}

fn run(args: &Args) -> Result<Json, Error> {
    let fmu = match &args.unpack_in {
        Some(parent) => Fmu::load_in(&args.fmu, parent)?,
        None => Fmu::load(&args.fmu)?,
    };
    let model = fmu.description().model_name.clone();
    let mut inst = started(&fmu, &model, args)?;
    let mut rows = vec![sample(&inst, args.points[0])?];
    let from = args.repeat_from.unwrap_or(args.points.len());
    let first = steps(
        &mut inst,
        &args.points[..=from.min(args.points.len() - 1)],
        0,
    )?;
    rows.extend(first.rows);
    let mut out = json!({
        "model": model,
        "outputs": output_names(&fmu),
    });
    if first.ended_at.is_some() || from >= args.points.len() - 1 {
        out["rows"] = Json::Array(rows);
        out["ended_at"] = json!(first.ended_at);
        return Ok(out);
    }
    let saved = inst.save_state()?;
    let bytes = inst.serialize_state(&saved)?;
    let rest = steps(&mut inst, &args.points, from)?;
    inst.restore_state(&saved)?;
    let restored = steps(&mut inst, &args.points, from)?;
    let mut fresh = started(&fmu, &format!("{model} (fresh)"), args)?;
    let state = fresh.deserialize_state(&bytes)?;
    fresh.restore_state(&state)?;
    let deserialized = steps(&mut fresh, &args.points, from)?;
    rows.extend(rest.rows);
    out["rows"] = Json::Array(rows);
    out["ended_at"] = json!(rest.ended_at);
    out["repeat"] = json!({
        "from": from,
        "restored": restored.rows,
        "fresh": deserialized.rows,
        "serialized_bytes": bytes.len(),
    });
    Ok(out)
}

fn main() -> ExitCode {
    let args = Args::parse();
    match run(&args) {
        Ok(out) => {
            println!("{out}");
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}
