//! Loads the packaged `GimbalAzimuthPlant.fmu` through the `fmi` crate's importer (its strict
//! modelDescription parser and its own FFI bindings) and runs the thesis's max-rate test.
//!
//! Needs the packaged FMU: `scripts/build`, then `cargo test -p plant-fmu --test
//! fmi_crate_import -- --ignored` (scripts/test does both).

use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation, Common};
use fmi::traits::FmiImport;

fn fmu_path() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../build/fmus/GimbalAzimuthPlant.fmu")
}

fn vr(import: &Fmi2Import, name: &str) -> u32 {
    import
        .model_description()
        .model_variable_by_name(name)
        .unwrap_or_else(|e| panic!("{name}: {e:?}"))
        .value_reference
}

#[test]
#[ignore = "needs build/fmus/GimbalAzimuthPlant.fmu: run scripts/build first"]
fn packaged_fmu_runs_in_the_fmi_crate_importer() {
    let path = fmu_path();
    let import: Fmi2Import = fmi::import::from_path(&path)
        .unwrap_or_else(|e| panic!("{} does not import: {e}", path.display()));
    let md = import.model_description();
    assert_eq!(md.fmi_version, "2.0");
    assert_eq!(md.model_name, "GimbalAzimuthPlant");

    let (u, omega, max_rate) = (
        vr(&import, "u_cmd"),
        vr(&import, "omega"),
        vr(&import, "load.max_rate"),
    );
    let mut inst = import
        .instantiate_cs("plant", false, true)
        .expect("instantiate");
    assert_eq!(inst.get_version(), "2.0");
    inst.setup_experiment(None, 0.0, None).unwrap();
    inst.enter_initialization_mode().unwrap();
    inst.set_real(&[u], &[1.5]).unwrap();
    inst.exit_initialization_mode().unwrap();
    let h = 0.01;
    for k in 0..4000 {
        inst.do_step(k as f64 * h, h, true).unwrap();
    }
    let mut values = [0.0; 2];
    inst.get_real(&[omega, max_rate], &mut values).unwrap();
    assert!(
        (values[0] - values[1]).abs() < 1e-6,
        "rate {} vs limit {}",
        values[0],
        values[1]
    );
    assert!((values[0] - 3.2).abs() < 0.05);
    inst.terminate().unwrap();
}
