//! The master against the project's two packaged FMUs, FMI 2.0 (build/fmus) and FMI 3.0
//! (build/fmus/fmi3). Needs build/fmus (scripts/build); scripts/test runs these after
//! packaging: `cargo test -p fmi-master -- --ignored`.

use std::path::{Path, PathBuf};

use fmi_master::{Causality, Error, Fmu, Kind, Value};

/// Where in build/fmus each FMI version's FMUs are.
const VERSIONS: [&str; 2] = ["", "fmi3/"];

/// The FMU `name` (`fmi3/` first for the FMI 3.0 one).
fn fmu(name: &str) -> Fmu {
    let path: PathBuf = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../build/fmus")
        .join(name);
    Fmu::load(&path).unwrap_or_else(|e| panic!("{e} (run scripts/build first)"))
}

#[test]
#[ignore = "needs build/fmus: run scripts/build first"]
fn every_variable_of_both_fmus_reads_as_its_own_type() {
    for name in both_fmus_of_both_versions() {
        let fmu = fmu(&name);
        let mut inst = fmu.instantiate("all variables").unwrap();
        inst.setup_experiment(0.0, None).unwrap();
        inst.enter_initialization_mode().unwrap();
        let read = |inst: &fmi_master::Instance| {
            for v in &fmu.description().variables {
                let value = inst.get_value(v).unwrap_or_else(|e| panic!("{name}: {e}"));
                let expected = match v.kind {
                    Kind::Real => matches!(value, Value::Real(_)),
                    Kind::Boolean => matches!(value, Value::Boolean(_)),
                    _ => matches!(value, Value::Integer(_)),
                };
                assert!(expected, "{name}: {} read as {value:?}", v.name);
            }
        };
        read(&inst);
        inst.exit_initialization_mode().unwrap();
        inst.do_step(0.0, 1e-3).unwrap();
        read(&inst);
    }
}

#[test]
#[ignore = "needs build/fmus: run scripts/build first"]
fn the_control_law_is_an_integer_and_a_bad_parameter_comes_with_the_fmus_reason() {
    let fmu = fmu("GimbalRateController.fmu");
    let md = fmu.description();
    let law = md.integer("law").unwrap();
    let mut inst = fmu.instantiate("controller").unwrap();
    inst.setup_experiment(0.0, None).unwrap();
    inst.enter_initialization_mode().unwrap();
    inst.set_integer(law, 3).unwrap();
    assert_eq!(inst.get_integer(law).unwrap(), 3);
    let e = inst.set_number("law", 7.0).unwrap_err().to_string();
    assert!(e.contains("law = 7") && e.contains("outside [1, 3]"), "{e}");
    let mut bad = fmu.instantiate("bad").unwrap();
    bad.setup_experiment(0.0, None).unwrap();
    bad.enter_initialization_mode().unwrap();
    bad.set_number("sample_time", 0.0).unwrap();
    let e = bad.exit_initialization_mode().unwrap_err();
    assert!(
        matches!(&e, Error::Call { message: Some(m), .. } if m.contains("sample_time")),
        "{e}"
    );
    assert_eq!(
        md.variable("gain.k1").unwrap().causality,
        Causality::CalculatedParameter
    );
}

#[test]
#[ignore = "needs build/fmus: run scripts/build first"]
fn plant_states_saved_serialized_and_restored_rerun_bit_identically() {
    for version in VERSIONS {
        plant_states_rerun(&fmu(&format!("{version}GimbalAzimuthPlant.fmu")));
    }
}

/// The plant's states saved, serialized and restored repeat its run.
fn plant_states_rerun(fmu: &Fmu) {
    let md = fmu.description();
    let (u, omega, current) = (
        md.real("u_cmd").unwrap(),
        md.real("omega").unwrap(),
        md.real("current").unwrap(),
    );
    let run = |inst: &mut fmi_master::Instance, from: usize| -> Vec<f64> {
        let mut out = Vec::new();
        for k in from..from + 800 {
            inst.set_real(u, 0.6 * (k as f64 * 4e-3).sin() + 0.1)
                .unwrap();
            inst.do_step(k as f64 * 1e-3, 1e-3).unwrap();
            let mut y = [0.0; 2];
            inst.get_reals(&[omega, current], &mut y).unwrap();
            out.extend(y);
        }
        out
    };
    let start = |name| {
        let mut inst = fmu.instantiate(name).unwrap();
        inst.setup_experiment(0.0, None).unwrap();
        inst.enter_initialization_mode().unwrap();
        inst.set_number("compliance.enabled", 1.0).unwrap();
        inst.exit_initialization_mode().unwrap();
        inst
    };
    let mut inst = start("plant");
    run(&mut inst, 0);
    let saved = inst.save_state().unwrap();
    let bytes = inst.serialize_state(&saved).unwrap();
    let first = run(&mut inst, 800);
    inst.restore_state(&saved).unwrap();
    assert_eq!(first, run(&mut inst, 800));
    let mut other = start("other");
    let restored = other.deserialize_state(&bytes).unwrap();
    other.restore_state(&restored).unwrap();
    assert_eq!(first, run(&mut other, 800));
}

/// Both FMUs' names in build/fmus, of both versions.
fn both_fmus_of_both_versions() -> Vec<String> {
    VERSIONS
        .iter()
        .flat_map(|v| {
            ["GimbalAzimuthPlant.fmu", "GimbalRateController.fmu"].map(|n| format!("{v}{n}"))
        })
        .collect()
}

/// The states a synchronous co-simulation slave can be in.
#[derive(Clone, Copy, Debug, PartialEq)]
enum State {
    Instantiated,
    InitializationMode,
    StepComplete,
    Terminated,
    Error,
}

/// A fresh instance of `fmu` in `state`.
fn brought_to(fmu: &Fmu, state: State) -> fmi_master::Instance<'_> {
    let mut inst = fmu.instantiate("every call").unwrap();
    if state == State::Instantiated {
        return inst;
    }
    inst.setup_experiment(0.0, None).unwrap();
    inst.enter_initialization_mode().unwrap();
    if state == State::InitializationMode {
        return inst;
    }
    inst.exit_initialization_mode().unwrap();
    inst.do_step(0.0, 1e-3).unwrap();
    match state {
        State::Terminated => inst.terminate().unwrap(),
        State::Error => assert!(inst.do_step(1e-3, -1.0).is_err()),
        _ => {}
    }
    inst
}

/// FMI 2.0 section 4.2.4: reads from initialisation on; parameters (all fixed in these FMUs)
/// set until initialisation ends, inputs until terminated, nothing in Terminated or Error.
fn legal(state: State, set: bool, causality: Causality) -> bool {
    match (set, state) {
        (false, s) => s != State::Instantiated,
        (true, State::Instantiated | State::InitializationMode) => {
            matches!(causality, Causality::Parameter | Causality::Input)
        }
        (true, State::StepComplete) => causality == Causality::Input,
        (true, _) => false,
    }
}

#[test]
#[ignore = "needs build/fmus: run scripts/build first"]
fn every_get_and_set_of_both_fmus_in_every_state_is_ok_or_refused_never_fatal() {
    use State::*;
    for name in both_fmus_of_both_versions() {
        let fmu = fmu(&name);
        let start = brought_to(&fmu, InitializationMode);
        let values: Vec<Value> = fmu
            .description()
            .variables
            .iter()
            .map(|v| start.get_value(v).unwrap())
            .collect();
        drop(start);
        for state in [
            Instantiated,
            InitializationMode,
            StepComplete,
            Terminated,
            Error,
        ] {
            for set in [false, true] {
                let mut inst = brought_to(&fmu, state);
                for (v, value) in fmu.description().variables.iter().zip(&values) {
                    let result = if set {
                        inst.set_value(v, value.clone())
                    } else {
                        inst.get_value(v).map(|_| ())
                    };
                    let what = format!(
                        "{name}: {} {} in {state:?}",
                        ["get", "set"][set as usize],
                        v.name
                    );
                    match result {
                        Ok(()) => assert!(legal(state, set, v.causality), "{what} was accepted"),
                        Err(fmi_master::Error::Call {
                            status, message, ..
                        }) => {
                            assert!(
                                !legal(state, set, v.causality),
                                "{what} refused: {message:?}"
                            );
                            assert_eq!(status, fmi_master::Status::Error, "{what}");
                            let message = message.unwrap_or_default();
                            assert!(
                                message.contains(&v.name) || message.contains("illegal call"),
                                "{what}: refused without naming it: {message}"
                            );
                            inst = brought_to(&fmu, state);
                        }
                        Err(e) => panic!("{what}: {e}"),
                    }
                }
            }
        }
    }
}

/// The plant as co-simulation or integrated by the master at relative tolerance `tolerance`,
/// initialised with the parameters `start`.
fn started<'a>(
    fmu: &'a Fmu,
    tolerance: Option<f64>,
    start: &[(fmi_master::RealRef, f64)],
) -> fmi_master::Instance<'a> {
    let mut inst = match tolerance {
        Some(tolerance) => fmu.instantiate_model_exchange("plant (ME)", tolerance),
        None => fmu.instantiate("plant (CS)"),
    }
    .unwrap();
    inst.setup_experiment(0.0, None).unwrap();
    inst.enter_initialization_mode().unwrap();
    for (r, value) in start {
        inst.set_real(*r, *value).unwrap();
    }
    inst.exit_initialization_mode().unwrap();
    inst
}

/// The plant on a 1.5 Hz sine command about a small bias held per millisecond for 1.5 s, as
/// co-simulation or integrated by the master at relative tolerance `tolerance`; the rate and
/// the stuck flag at each millisecond.
fn sticking_run(fmu: &Fmu, tolerance: Option<f64>) -> (Vec<f64>, Vec<bool>) {
    let md = fmu.description();
    let (u, omega, stuck) = (
        md.real("u_cmd").unwrap(),
        md.real("omega").unwrap(),
        md.boolean("stuck").unwrap(),
    );
    let mut inst = started(fmu, tolerance, &[]);
    let (mut rates, mut flags) = (Vec::new(), Vec::new());
    for k in 0..1500 {
        let t = k as f64 * 1e-3;
        let command = 0.6 * (std::f64::consts::TAU * 1.5 * t).sin() + 0.05;
        inst.set_real(u, command).unwrap();
        inst.do_step(t, 1e-3).unwrap();
        rates.push(inst.get_real(omega).unwrap());
        flags.push(inst.get_boolean(stuck).unwrap());
    }
    (rates, flags)
}

#[test]
#[ignore = "needs build/fmus: run scripts/build first"]
fn the_plant_integrated_by_the_master_meets_its_co_simulation_stick_slip() {
    let fmu = fmu("GimbalAzimuthPlant.fmu");
    let (cs_rates, cs_stuck) = sticking_run(&fmu, None);
    let (me_rates, me_stuck) = sticking_run(&fmu, Some(1e-8));
    let switches = |s: &[bool]| s.windows(2).filter(|w| w[0] != w[1]).count();
    assert!(switches(&cs_stuck) >= 4, "the command sticks and slips");
    assert_eq!(me_stuck, cs_stuck, "stuck at the same milliseconds");
    let worst = cs_rates
        .iter()
        .zip(&me_rates)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    // Measured: 6.4e-9 rad/s (relative tolerance 1e-8; the stick-slip events located to 1e-12 s).
    assert!(worst < 1e-7, "rates within 1e-7 rad/s: {worst}");
}

/// The plant with 4 mrad of play and three times the sticking command, past the amplifier's
/// limit at its peaks, as co-simulation or integrated by the master at relative tolerance
/// `tolerance`: the rate, the measured angle and rate, and the saturated flag at each
/// millisecond.
fn play_and_limit_run(fmu: &Fmu, tolerance: Option<f64>) -> (Vec<[f64; 3]>, Vec<bool>) {
    let md = fmu.description();
    let real = |name: &str| md.real(name).unwrap();
    let (u, outputs) = (
        real("u_cmd"),
        [real("omega"), real("theta_meas"), real("omega_meas")],
    );
    let saturated = md.boolean("saturated").unwrap();
    let mut inst = started(fmu, tolerance, &[(real("extension.backlash"), 4e-3)]);
    let (mut rows, mut flags) = (Vec::new(), Vec::new());
    for k in 0..1500 {
        let t = k as f64 * 1e-3;
        let command = 3.0 * (0.6 * (std::f64::consts::TAU * 1.5 * t).sin() + 0.05);
        inst.set_real(u, command).unwrap();
        inst.do_step(t, 1e-3).unwrap();
        rows.push(outputs.map(|vr| inst.get_real(vr).unwrap()));
        flags.push(inst.get_boolean(saturated).unwrap());
    }
    (rows, flags)
}

#[test]
#[ignore = "needs build/fmus: run scripts/build first"]
fn the_plant_with_play_and_limits_integrated_by_the_master_meets_its_co_simulation() {
    for name in ["GimbalAzimuthPlant.fmu", "fmi3/GimbalAzimuthPlant.fmu"] {
        let fmu = fmu(name);
        let (cs, cs_saturated) = play_and_limit_run(&fmu, None);
        let (me, me_saturated) = play_and_limit_run(&fmu, Some(1e-8));
        assert!(cs_saturated.contains(&true) && cs_saturated.contains(&false));
        assert_eq!(
            me_saturated, cs_saturated,
            "{name}: saturated at the same milliseconds"
        );
        let worst = |i: usize| {
            cs.iter()
                .zip(&me)
                .map(|(a, b)| (a[i] - b[i]).abs())
                .fold(0.0, f64::max)
        };
        let (rate, angle, measured_rate) = (worst(0), worst(1), worst(2));
        eprintln!("{name}: rate {rate:.2e} rad/s, measured angle {angle:.2e} rad, measured rate {measured_rate:.2e} rad/s");
        // The measured rate differs by the co-simulation step's hold of the encoder shaft over
        // each 0.1 ms sub-step (docs/model-exchange.md); the rest to the integrator's tolerance.
        assert!(rate < 1e-6, "{name}: rates within 1e-6 rad/s: {rate}");
        assert!(
            angle < 1e-6,
            "{name}: measured angles within 1e-6 rad: {angle}"
        );
        assert!(
            measured_rate < 2e-3,
            "{name}: measured rates within 2e-3 rad/s: {measured_rate}"
        );
    }
}

#[test]
#[ignore = "needs build/fmus: run scripts/build first"]
fn the_fmi3_plant_through_the_master_runs_as_the_fmi2_one_to_the_bit_in_both_interfaces() {
    let (two, three) = (
        fmu("GimbalAzimuthPlant.fmu"),
        fmu("fmi3/GimbalAzimuthPlant.fmu"),
    );
    assert_eq!(three.description().version, fmu_src::FmiVersion::V3);
    for tolerance in [None, Some(1e-8)] {
        assert_eq!(
            sticking_run(&two, tolerance),
            sticking_run(&three, tolerance),
            "{tolerance:?}"
        );
    }
}

#[test]
#[ignore = "needs build/fmus: run scripts/build first"]
fn the_controller_integrated_by_the_master_takes_its_samples_at_its_time_events() {
    for version in VERSIONS {
        controller_samples_at_time_events(&fmu(&format!("{version}GimbalRateController.fmu")));
    }
}

/// The controller's Model Exchange interface samples as its co-simulation one does.
fn controller_samples_at_time_events(fmu: &Fmu) {
    let md = fmu.description();
    let (cmd, meas, out) = (
        md.real("rate_cmd").unwrap(),
        md.real("omega_meas").unwrap(),
        md.real("u_cmd").unwrap(),
    );
    let run = |model_exchange: bool| {
        let mut inst = if model_exchange {
            fmu.instantiate_model_exchange("controller (ME)", 1e-6)
        } else {
            fmu.instantiate("controller (CS)")
        }
        .unwrap();
        inst.setup_experiment(0.0, None).unwrap();
        inst.enter_initialization_mode().unwrap();
        inst.set_real(cmd, 1.0).unwrap();
        inst.set_real(meas, 0.3).unwrap();
        inst.exit_initialization_mode().unwrap();
        (0..50)
            .map(|k| {
                inst.do_step(k as f64 * 1e-3, 1e-3).unwrap();
                inst.get_real(out).unwrap()
            })
            .collect::<Vec<f64>>()
    };
    let (cs, me) = (run(false), run(true));
    assert!(
        cs[..20].windows(2).all(|w| w[0] != w[1]),
        "a new sample every millisecond: {cs:?}"
    );
    // A time event at a communication point is handled in the step that ends there (as the
    // Reference FMUs and fmpy do), on the inputs held over that step; the co-simulation FMU
    // takes the sample at the start of the next step: the same samples, one step earlier.
    assert_eq!(me[..49], cs[1..]);
}

#[test]
#[ignore = "needs build/fmus: run scripts/build first"]
fn a_tolerance_that_is_not_a_positive_number_is_refused_by_name() {
    let fmu = fmu("GimbalAzimuthPlant.fmu");
    for tolerance in [0.0, -1e-6, f64::NAN] {
        let e = fmu
            .instantiate_model_exchange("plant", tolerance)
            .err()
            .expect("refused");
        assert!(e.to_string().contains("relative tolerance"), "{e}");
    }
}
