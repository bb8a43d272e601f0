//! A record diagnosis on the packaged FMUs: a record of the model replays exactly, and a heavier
//! Coulomb friction hidden in it is named. Needs build/fmus (scripts/build); scripts/test runs
//! these: `cargo test -p gimbal-diagnose -- --ignored`.

use std::io::Write;
use std::path::{Path, PathBuf};

use gimbal_diagnose::records::experiment::Experiment;
use gimbal_diagnose::records::{diagnose_records, RecordFinding, RecordJob};
use gimbal_sim::cosim::{record, Coupling, Exchange, Fmus, Order, Probe, Rig};
use gimbal_sim::simulate::{controller_settings, Filterset, Law};

fn fmu_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../build/fmus")
}

fn fmus() -> Fmus {
    Fmus::load(&fmu_dir(), true).unwrap_or_else(|e| panic!("{e}"))
}

/// A closed-loop record of the plant with `truth`, written as CSV by a plain loop.
fn write_record(dir: &Path, truth: &[(String, f64)]) -> PathBuf {
    let fmus = fmus();
    let coupling = Coupling {
        order: Order::GaussSeidel,
        exchange: Exchange::AtSamples,
    };
    let settings = controller_settings(Law::Classical, Filterset::Gimbal, &[]);
    let mut rig = Rig::closed_loop(&fmus, truth, &settings, coupling, 0.0).unwrap();
    let probes = [
        Probe::Real(rig.plant_real("omega_meas").unwrap()),
        Probe::Real(rig.plant_real("current").unwrap()),
    ];
    let times: Vec<f64> = (0..=2500).map(|k| k as f64 * 1e-3).collect();
    let rate = |k: usize| {
        if k < 100 {
            0.0
        } else if k < 1500 {
            1.0
        } else {
            0.4
        }
    };
    let rec = record(&mut rig, &times, rate, &probes).unwrap();
    let path = dir.join("record.csv");
    let mut f = std::fs::File::create(&path).unwrap();
    writeln!(f, "time,rate_cmd,omega_meas,current,u_cmd").unwrap();
    for (k, t) in times.iter().enumerate() {
        let (omega, current, u) = (rec.columns[0][k], rec.columns[1][k], rec.u_cmd[k]);
        writeln!(f, "{t:?},{:?},{omega:?},{current:?},{u:?}", rate(k)).unwrap();
    }
    path
}

#[test]
#[ignore = "needs build/fmus: run scripts/build first"]
fn a_record_of_the_model_replays_exactly_and_a_heavier_coulomb_friction_is_named() {
    let dir = tempfile::tempdir().unwrap();
    let path = write_record(dir.path(), &[]);
    let fmus = fmus();
    let e = Experiment::read(&path).unwrap();
    assert_eq!(e.signals, ["omega_meas", "current", "u_cmd"]);
    let settings = controller_settings(Law::Classical, Filterset::Gimbal, &[]);
    let replay = e.replay(&fmus, &settings, &[]).unwrap();
    for (name, sim) in e.signals.iter().zip(&replay) {
        assert_eq!(
            sim.as_slice(),
            e.measured(name),
            "{name} replays to the last digit"
        );
    }

    let truth = [("friction.coulomb".to_string(), 0.4025)];
    let heavier = write_record(dir.path(), &truth);
    let records = [heavier];
    let outcome = diagnose_records(&RecordJob {
        records: &records,
        validate: None,
        plant: &[],
        controller: &settings,
        fmu_dir: &fmu_dir(),
        layout: Default::default(),
        progress: &|_, _, _| {},
        segments: None,
    })
    .unwrap();
    let named: Vec<(&str, f64)> = outcome
        .diagnosis
        .findings
        .iter()
        .map(|f| match f {
            RecordFinding::Parameter(p) => (p.name.name(), p.value),
            RecordFinding::Structural(s) => (s.effect, f64::NAN),
        })
        .collect();
    assert_eq!(named.len(), 1, "{named:?}");
    assert_eq!(named[0].0, "friction.coulomb");
    assert!((named[0].1 / 0.4025 - 1.0).abs() < 0.01, "{named:?}");
    assert!(outcome.diagnosis.gain.in_sample.extended_fit_percent > 99.0);
}
