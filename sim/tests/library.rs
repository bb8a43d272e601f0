//! The library's commands on the packaged FMUs: a rate step, frequency responses and the loop's
//! margins. Needs build/fmus (scripts/build); scripts/test runs these:
//! `cargo test -p gimbal-sim -- --ignored`.

use std::path::{Path, PathBuf};

use gimbal_sim::cosim::{Fmus, Order};
use gimbal_sim::frf::{analytic, output_index, sine_point};
use gimbal_sim::parameters::plant_params;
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

#[test]
#[ignore = "needs build/fmus: run scripts/build first"]
fn loop_metrics_on_the_coarse_grid_are_those_of_the_fine_grid() {
    let fmus = fmus();
    for law in [Law::Classical, Law::PolePlacement, Law::Lqr] {
        let test = StepTest::new(law, Filterset::Gimbal, 2.0);
        let m = gimbal_sim::simulate::loop_metrics(&fmus, &test).unwrap();
        let settings = controller_settings(law, Filterset::Gimbal, &[]);
        let controller = gimbal_controller::RateController::with_settings(&settings).unwrap();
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
