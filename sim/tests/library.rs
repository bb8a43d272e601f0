//! The library's commands on the packaged FMUs: a rate step, frequency responses, a record
//! replay and a record diagnosis. Needs build/fmus (scripts/build); scripts/test runs these:
//! `cargo test -p gimbal-sim -- --ignored`.

use std::io::Write;
use std::path::{Path, PathBuf};

use gimbal_sim::cosim::{record, Coupling, Exchange, Fmus, Order, Probe, Rig};
use gimbal_sim::frf::{analytic, output_index, sine_point};
use gimbal_sim::parameters::plant_params;
use gimbal_sim::records::experiment::Experiment;
use gimbal_sim::records::{diagnose_records, RecordFinding, RecordJob};
use gimbal_sim::simulate::{controller_settings, metrics, run, Filterset, Law, StepTest};

fn fmu_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../build/fmus")
}

fn fmus() -> Fmus {
    Fmus::load(&fmu_dir(), true).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
#[ignore = "needs build/fmus: run scripts/build first"]
fn every_law_tracks_a_rate_step_and_jacobi_lags_by_about_one_step() {
    let fmus = fmus();
    for law in [Law::Classical, Law::PolePlacement, Law::Lqr] {
        let test = StepTest::new(law, Filterset::Gimbal, 2.0);
        let trace = run(&fmus, &test).unwrap();
        assert_eq!(trace.time.len(), 2001);
        let m = metrics(&test, &trace).unwrap();
        assert!((m.final_rate_rad_s - 1.0).abs() < 0.02, "{law:?}: {m:?}");
        let jacobi = StepTest {
            order: Order::Jacobi,
            ..test.clone()
        };
        let j = metrics(&jacobi, &run(&fmus, &jacobi).unwrap()).unwrap();
        // One communication step (1 ms) of latency on a loop crossing over at a few Hz: the
        // rise time moves by at most a sample, the overshoot by a fraction of a point.
        let (rise, overshoot) = (
            (j.rise_time_s - m.rise_time_s).abs(),
            (j.overshoot_percent - m.overshoot_percent).abs(),
        );
        assert!(rise <= 2e-3 && overshoot < 0.5, "{law:?}: {j:?} vs {m:?}");
    }
}

#[test]
#[ignore = "needs build/fmus: run scripts/build first"]
fn a_parameter_neither_fmu_has_is_named() {
    let fmus = fmus();
    let test = StepTest {
        set: vec![("no.such".into(), 1.0)],
        ..StepTest::new(Law::Lqr, Filterset::Gimbal, 0.1)
    };
    let e = run(&fmus, &test).unwrap_err().to_string();
    assert!(e.contains("no.such"), "{e}");
    let test = StepTest {
        set: vec![("sample_time".into(), 0.0)],
        ..StepTest::new(Law::Lqr, Filterset::Gimbal, 0.1)
    };
    let e = run(&fmus, &test).unwrap_err().to_string();
    assert!(e.contains("sample_time = 0"), "the FMU's own reason: {e}");
}

#[test]
#[ignore = "needs build/fmus: run scripts/build first"]
fn stepped_sines_through_the_fmu_agree_with_the_linearisation() {
    let fmus = fmus();
    let params = plant_params(&[]).unwrap();
    let output = output_index("omega_meas").unwrap();
    for f in [0.7, 8.0, 60.0] {
        let fmu = sine_point(
            &fmus,
            &[
                ("friction.static".into(), 0.0),
                ("friction.coulomb".into(), 0.0),
            ],
            "omega_meas",
            f,
        )
        .unwrap();
        let linear = analytic(&params, output, &[f]).unwrap()[0];
        let db = 20.0 * (fmu.norm() / linear.norm()).log10();
        let deg = (fmu / linear).arg().to_degrees();
        assert!(
            db.abs() < 0.1 && deg.abs() < 1.0,
            "{f} Hz: {db} dB, {deg} deg"
        );
    }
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

#[test]
#[ignore = "needs build/fmus: run scripts/build first"]
fn loop_metrics_on_the_coarse_grid_are_those_of_the_fine_grid() {
    let fmus = fmus();
    for law in [Law::Classical, Law::PolePlacement, Law::Lqr] {
        let test = StepTest::new(law, Filterset::Gimbal, 2.0);
        let m = gimbal_sim::simulate::loop_metrics(&fmus, &test).unwrap();
        let settings = controller_settings(law, Filterset::Gimbal, &[]);
        let controller = gimbal_rate_controller::rate_controller(&settings).unwrap();
        let plant = plant_params(&test.set).unwrap();
        let sampled = controller.sampled_loop(&plant).unwrap();
        let fine = control_design::margin(&sampled.loop_transfer);
        let bw = control_design::bandwidth(&sampled.closed_loop, -3.0) / std::f64::consts::TAU;
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * b.abs().max(1.0);
        assert!(
            close(m.phase_margin_deg, fine.phase_margin_deg),
            "{law:?}: {m:?} vs {fine:?}"
        );
        assert!(close(m.bandwidth_hz, bw), "{law:?}: {m:?} vs {bw}");
        assert!(m.phase_margin_deg > 30.0, "{law:?}: {m:?}");
        assert!(
            m.bandwidth_hz > 0.1 && m.bandwidth_hz < 100.0,
            "{law:?}: {m:?}"
        );
    }
}
