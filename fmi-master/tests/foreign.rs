//! The master against an FMU the project's export layer did not make: a small co-simulation FMU
//! written by hand in C (tests/foreign/Accumulator.c), compiled and zipped here.

use std::io::Write;
use std::path::{Path, PathBuf};

use fmi_master::{Error, Fmu, Kind, Status, Value};
use fmu_src::platform::Platform;

/// Compile the C FMU and zip it with its modelDescription into `dir`.
fn build_foreign_fmu(dir: &Path) -> PathBuf {
    let sources = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/foreign");
    let library = dir.join("Accumulator.so");
    let compiled = std::process::Command::new("cc")
        .args(["-shared", "-fPIC", "-O1", "-o"])
        .arg(&library)
        .arg(sources.join("Accumulator.c"))
        .status()
        .expect("a C compiler (cc) is needed to build the test FMU");
    assert!(
        compiled.success(),
        "tests/foreign/Accumulator.c does not compile"
    );
    let host = Platform::host().expect("an FMI platform");
    let fmu = dir.join("Accumulator.fmu");
    let mut zip = zip::ZipWriter::new(std::fs::File::create(&fmu).unwrap());
    let options = zip::write::SimpleFileOptions::default();
    for (name, path) in [
        (
            "modelDescription.xml".to_string(),
            sources.join("modelDescription.xml"),
        ),
        (
            host.library_path(fmu_src::FmiVersion::V2, "Accumulator"),
            library,
        ),
    ] {
        zip.start_file(name, options).unwrap();
        zip.write_all(&std::fs::read(path).unwrap()).unwrap();
    }
    zip.finish().unwrap();
    fmu
}

fn foreign() -> (tempfile::TempDir, Fmu) {
    let dir = tempfile::tempdir().unwrap();
    let path = build_foreign_fmu(dir.path());
    let fmu = Fmu::load(&path).unwrap_or_else(|e| panic!("{e}"));
    (dir, fmu)
}

#[test]
fn a_foreign_fmu_runs_with_every_variable_type() {
    let (_dir, fmu) = foreign();
    let md = fmu.description();
    assert_eq!(md.model_identifier, "Accumulator");
    assert_eq!(md.variable("mode").unwrap().kind, Kind::Enumeration);
    let (u, y) = (md.real("u").unwrap(), md.real("y").unwrap());
    let (steps, positive) = (
        md.integer("steps").unwrap(),
        md.boolean("positive").unwrap(),
    );
    let mut inst = fmu.instantiate("accumulator").unwrap();
    inst.setup_experiment(0.0, None).unwrap();
    inst.enter_initialization_mode().unwrap();
    inst.set_number("k", 3.0).unwrap();
    inst.set_number("mode", 1.0).unwrap();
    inst.exit_initialization_mode().unwrap();
    assert_eq!(
        inst.get_value(md.variable("mode").unwrap()).unwrap(),
        Value::Integer(1)
    );
    for k in 0..10 {
        inst.set_real(u, 1.0).unwrap();
        inst.do_step(k as f64 * 0.1, 0.1).unwrap();
    }
    assert!((inst.get_real(y).unwrap() - 3.0).abs() < 1e-12);
    assert_eq!(inst.get_integer(steps).unwrap(), 10);
    assert!(inst.get_boolean(positive).unwrap());
    let mut both = [0.0; 2];
    inst.get_reals(&[y, u], &mut both).unwrap();
    assert_eq!(both[1], 1.0);
}

#[test]
fn saved_and_serialized_states_of_a_foreign_fmu_continue_identically() {
    let (_dir, fmu) = foreign();
    let md = fmu.description();
    let (u, y) = (md.real("u").unwrap(), md.real("y").unwrap());
    let run = |inst: &mut fmi_master::Instance, from: usize, n: usize| -> Vec<f64> {
        (from..from + n)
            .map(|k| {
                inst.set_real(u, (k as f64 * 0.7).sin()).unwrap();
                inst.do_step(k as f64 * 0.01, 0.01).unwrap();
                inst.get_real(y).unwrap()
            })
            .collect()
    };
    let mut inst = fmu.instantiate("first").unwrap();
    inst.setup_experiment(0.0, None).unwrap();
    inst.enter_initialization_mode().unwrap();
    inst.exit_initialization_mode().unwrap();
    run(&mut inst, 0, 50);
    let saved = inst.save_state().unwrap();
    let bytes = inst.serialize_state(&saved).unwrap();
    let first = run(&mut inst, 50, 50);
    inst.restore_state(&saved).unwrap();
    assert_eq!(first, run(&mut inst, 50, 50));
    let mut other = fmu.instantiate("second").unwrap();
    other.setup_experiment(0.0, None).unwrap();
    other.enter_initialization_mode().unwrap();
    other.exit_initialization_mode().unwrap();
    let restored = other.deserialize_state(&bytes).unwrap();
    other.restore_state(&restored).unwrap();
    assert_eq!(first, run(&mut other, 50, 50));
    assert!(matches!(
        inst.restore_state(&restored),
        Err(Error::ForeignState { .. })
    ));
}

#[test]
fn a_refusal_carries_the_fmus_own_formatted_message() {
    let (_dir, fmu) = foreign();
    let mut inst = fmu.instantiate("refused").unwrap();
    inst.setup_experiment(0.0, None).unwrap();
    inst.enter_initialization_mode().unwrap();
    inst.set_number("k", -1.5).unwrap();
    let e = inst.exit_initialization_mode().unwrap_err();
    match &e {
        Error::Call {
            function,
            status,
            message,
            ..
        } => {
            assert_eq!(*function, "fmi2ExitInitializationMode");
            assert_eq!(*status, Status::Error);
            assert_eq!(message.as_deref(), Some("k = -1.5 must not be negative"));
        }
        other => panic!("{other}"),
    }
    assert!(e
        .to_string()
        .starts_with("refused: fmi2ExitInitializationMode returned fmi2Error"));
}

#[test]
fn wrong_types_and_values_are_refused_by_name_before_any_call() {
    let (_dir, fmu) = foreign();
    let md = fmu.description();
    let e = md.real("steps").unwrap_err().to_string();
    assert!(e.contains("steps") && e.contains("Integer"), "{e}");
    let mut inst = fmu.instantiate("typed").unwrap();
    let e = inst.set_number("mode", 1.5).unwrap_err().to_string();
    assert!(e.contains("mode") && e.contains("1.5"), "{e}");
    assert!(matches!(
        inst.set_number("nothing", 1.0),
        Err(Error::UnknownVariable { .. })
    ));
}

#[test]
fn a_missing_platform_binary_and_a_non_fmu_are_named() {
    let dir = tempfile::tempdir().unwrap();
    let bare = dir.path().join("bare.fmu");
    let mut zip = zip::ZipWriter::new(std::fs::File::create(&bare).unwrap());
    zip.start_file(
        "modelDescription.xml",
        zip::write::SimpleFileOptions::default(),
    )
    .unwrap();
    zip.write_all(
        &std::fs::read(
            Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/foreign/modelDescription.xml"),
        )
        .unwrap(),
    )
    .unwrap();
    zip.finish().unwrap();
    let e = Fmu::load(&bare).err().expect("no binary").to_string();
    assert!(e.contains("bare.fmu") && e.contains("binaries/"), "{e}");
    let text = dir.path().join("text.fmu");
    std::fs::write(&text, "not a zip").unwrap();
    let e = Fmu::load(&text).err().expect("not a zip").to_string();
    assert!(e.contains("text.fmu") && e.contains("not an FMU"), "{e}");
}

#[test]
fn strings_cross_the_boundary_as_utf8_both_ways() {
    let (_dir, fmu) = foreign();
    let md = fmu.description();
    let (label, echo) = (md.string("label").unwrap(), md.string("echo").unwrap());
    let mut inst = fmu.instantiate("strings").unwrap();
    inst.setup_experiment(0.0, None).unwrap();
    inst.enter_initialization_mode().unwrap();
    inst.exit_initialization_mode().unwrap();
    let text = "Grüße, 角度 ✓ \"quoted\"";
    inst.set_string(label, text).unwrap();
    inst.do_step(0.0, 0.1).unwrap();
    assert_eq!(inst.get_string(echo).unwrap(), text);
    assert_eq!(
        inst.get_value(md.variable("echo").unwrap()).unwrap(),
        Value::String(text.into())
    );
    inst.set_value(md.variable("label").unwrap(), Value::String("ß".into()))
        .unwrap();
    assert_eq!(inst.get_string(echo).unwrap(), "ß");
    let e = inst.set_string(label, "a\0b").unwrap_err();
    assert!(matches!(e, Error::BadText { .. }), "{e}");
    assert_eq!(inst.get_string(echo).unwrap(), "ß", "nothing was set");
    let e = md.integer("echo").unwrap_err().to_string();
    assert!(e.contains("echo is a String"), "{e}");
}

#[test]
fn an_fmu_that_ends_the_simulation_is_told_from_one_that_refuses_a_step() {
    let (_dir, fmu) = foreign();
    let mut inst = fmu.instantiate("end:0.25").unwrap();
    inst.setup_experiment(0.0, None).unwrap();
    inst.enter_initialization_mode().unwrap();
    inst.exit_initialization_mode().unwrap();
    inst.do_step(0.0, 0.1).unwrap();
    inst.do_step(0.1, 0.1).unwrap();
    let e = inst.do_step(0.2, 0.1).unwrap_err();
    assert!(
        matches!(
            e,
            Error::Call {
                status: Status::Discard,
                ..
            }
        ),
        "{e}"
    );
    assert!(inst.terminated().unwrap());
    assert_eq!(inst.last_successful_time().unwrap(), 0.25);
    assert_eq!(inst.do_step_status().unwrap(), None);
    let mut refusing = fmu.instantiate("fail:fmi2DoStep:2").unwrap();
    refusing.setup_experiment(0.0, None).unwrap();
    refusing.enter_initialization_mode().unwrap();
    refusing.exit_initialization_mode().unwrap();
    assert!(refusing.do_step(0.0, 0.1).is_err());
    assert!(
        !refusing.terminated().unwrap(),
        "a refused step does not end the run"
    );
    assert_eq!(refusing.last_successful_time().unwrap(), 0.0);
}

/// A function's name and what calling it gave.
type Outcome = (&'static str, Result<(), Error>);

/// Every function the master calls, in the order a run calls them, each with its outcome.
fn every_call(fmu: &Fmu, name: &str) -> Result<Vec<Outcome>, Error> {
    let md = fmu.description();
    let mut inst = fmu.instantiate(name)?;
    let (u, steps, positive) = (
        md.real("u").unwrap(),
        md.integer("mode").unwrap(),
        md.boolean("positive").unwrap(),
    );
    let label = md.string("label").unwrap();
    let mut out = Vec::new();
    out.push(("fmi2SetupExperiment", inst.setup_experiment(0.0, Some(1.0))));
    out.push((
        "fmi2EnterInitializationMode",
        inst.enter_initialization_mode(),
    ));
    out.push(("fmi2SetInteger", inst.set_integer(steps, 1)));
    out.push((
        "fmi2ExitInitializationMode",
        inst.exit_initialization_mode(),
    ));
    out.push(("fmi2SetReal", inst.set_real(u, 1.0)));
    out.push(("fmi2SetString", inst.set_string(label, "é")));
    out.push((
        "fmi2SetBoolean",
        inst.set_value(md.variable("positive").unwrap(), Value::Boolean(true))
            .or_else(|e| match e {
                // The FMU has no settable Boolean: its own refusal is not the injected one.
                Error::Call {
                    status: Status::Error,
                    ref message,
                    ..
                } if message
                    .as_deref()
                    .is_some_and(|m| m.contains("none settable")) =>
                {
                    Ok(())
                }
                e => Err(e),
            }),
    ));
    out.push(("fmi2DoStep", inst.do_step(0.0, 0.1)));
    out.push(("fmi2GetReal", inst.get_real(u).map(|_| ())));
    out.push(("fmi2GetInteger", inst.get_integer(steps).map(|_| ())));
    out.push(("fmi2GetBoolean", inst.get_boolean(positive).map(|_| ())));
    out.push(("fmi2GetString", inst.get_string(label).map(|_| ())));
    out.push(("fmi2GetStatus", inst.do_step_status().map(|_| ())));
    out.push(("fmi2GetRealStatus", inst.last_successful_time().map(|_| ())));
    out.push(("fmi2GetBooleanStatus", inst.terminated().map(|_| ())));
    out.push(("fmi2GetStringStatus", inst.pending_status().map(|_| ())));
    match inst.save_state() {
        Ok(saved) => {
            out.push(("fmi2GetFMUstate", Ok(())));
            out.push(("fmi2SetFMUstate", inst.restore_state(&saved)));
            match inst.serialize_state(&saved) {
                Ok(bytes) => {
                    out.push(("fmi2SerializeFMUstate", Ok(())));
                    let restored = inst.deserialize_state(&bytes).map(|_| ());
                    out.push(("fmi2DeSerializeFMUstate", restored));
                }
                Err(e) => out.push(("fmi2SerializeFMUstate", Err(e))),
            }
        }
        Err(e) => out.push(("fmi2GetFMUstate", Err(e))),
    }
    out.push(("fmi2Reset", inst.reset()));
    out.push(("fmi2Terminate", inst.terminate()));
    Ok(out)
}

#[test]
fn every_function_returning_discard_error_fatal_or_pending_is_reported_by_name() {
    let (_dir, fmu) = foreign();
    let clean = every_call(&fmu, "clean").unwrap();
    for (function, outcome) in &clean {
        assert!(outcome.is_ok(), "{function}: {:?}", outcome);
    }
    let functions: Vec<&str> = clean.iter().map(|(f, _)| *f).collect();
    for status in [
        Status::Discard,
        Status::Error,
        Status::Fatal,
        Status::Pending,
    ] {
        let code = match status {
            Status::Discard => 2,
            Status::Error => 3,
            Status::Fatal => 4,
            _ => 5,
        };
        let extra = ["fmi2SetDebugLogging", "fmi2SerializedFMUstateSize"];
        for function in functions.iter().copied().chain(extra) {
            let name = format!("fail:{function}:{code}");
            let calls = match every_call(&fmu, &name) {
                Err(e) => {
                    assert_eq!(function, "fmi2SetDebugLogging", "{name}: {e}");
                    assert!(
                        matches!(e, Error::Call { function: "fmi2SetDebugLogging", status: s, .. } if s == status),
                        "{e}"
                    );
                    continue;
                }
                Ok(calls) => calls,
            };
            // fmi2SerializedFMUstateSize is called inside serialize_state.
            let label = match function {
                "fmi2SerializedFMUstateSize" => "fmi2SerializeFMUstate",
                f => f,
            };
            let at = calls
                .iter()
                .position(|(f, _)| *f == label)
                .unwrap_or_else(|| panic!("{name}: not called"));
            for (f, outcome) in &calls[..at] {
                assert!(outcome.is_ok(), "{name}: {f} before it failed: {outcome:?}");
            }
            match &calls[at].1 {
                Err(Error::Call {
                    function: f,
                    status: s,
                    message,
                    context,
                    ..
                }) => {
                    assert_eq!((*f, *s), (function, status), "{name}");
                    if function == "fmi2DoStep" && status == Status::Pending {
                        assert!(context.contains("cancelled"), "{name}: {context}");
                    }
                    assert!(
                        message.as_deref().is_some_and(|m| m.contains("injected")),
                        "{name}: {message:?}"
                    );
                }
                other => panic!("{name}: {other:?}"),
            }
            if status == Status::Fatal {
                for (f, outcome) in &calls[at + 1..] {
                    assert!(
                        matches!(outcome, Err(Error::AfterFatal { .. })),
                        "{name}: {f} after fmi2Fatal: {outcome:?}"
                    );
                }
            }
        }
    }
}

#[test]
fn an_invalid_model_description_is_refused_at_load_with_the_rule_and_the_variable() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = build_foreign_fmu(dir.path());
    let broken = dir.path().join("broken.fmu");
    let mut archive = zip::ZipArchive::new(std::fs::File::open(&fmu).unwrap()).unwrap();
    let mut zip = zip::ZipWriter::new(std::fs::File::create(&broken).unwrap());
    for k in 0..archive.len() {
        let mut file = archive.by_index(k).unwrap();
        let name = file.name().unwrap().to_string();
        let mut bytes = Vec::new();
        std::io::Read::read_to_end(&mut file, &mut bytes).unwrap();
        if name == "modelDescription.xml" {
            bytes = String::from_utf8(bytes)
                .unwrap()
                .replace("      <Unknown index=\"8\"/>\n", "")
                .into_bytes();
        }
        zip.start_file(name, zip::write::SimpleFileOptions::default())
            .unwrap();
        zip.write_all(&bytes).unwrap();
    }
    zip.finish().unwrap();
    let e = Fmu::load(&broken).err().expect("refused").to_string();
    assert!(
        e.contains("broken.fmu") && e.contains("ModelStructure/Outputs") && e.contains("\"echo\""),
        "{e}"
    );
}

#[test]
fn the_resource_location_is_a_percent_encoded_file_uri() {
    let parent = tempfile::Builder::new()
        .prefix("a folder é ")
        .tempdir()
        .unwrap();
    assert_eq!(
        fmi_master::file_uri(Path::new("/tmp/a b/é%")),
        "file:///tmp/a%20b/%C3%A9%25"
    );
    let dir = tempfile::tempdir().unwrap();
    let path = build_foreign_fmu(dir.path());
    let fmu = Fmu::load_in(&path, parent.path()).unwrap();
    let mut inst = fmu.instantiate("in a folder with a space").unwrap();
    inst.setup_experiment(0.0, None).unwrap();
    inst.enter_initialization_mode().unwrap();
    inst.exit_initialization_mode().unwrap();
    inst.do_step(0.0, 0.1).unwrap();
}
