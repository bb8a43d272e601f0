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
        (host.library_path("Accumulator"), library),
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
