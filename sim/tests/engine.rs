//! The co-simulation engine against plain loops written here with the master alone: the same
//! calls in the same order must give the same numbers, for every coupling. Needs build/fmus
//! (scripts/build); scripts/test runs these: `cargo test -p gimbal-sim -- --ignored`.

use std::path::Path;

use fmi_master::Instance;
use gimbal_sim::cosim::{record, Coupling, Exchange, Fmus, Order, Probe, Rig};

const H: f64 = 1e-3;
const STEPS: usize = 600;

fn fmus() -> Fmus {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../build/fmus");
    Fmus::load(&dir, true).unwrap_or_else(|e| panic!("{e}"))
}

fn started<'f>(fmu: &'f fmi_master::Fmu, name: &str, set: &[(&str, f64)]) -> Instance<'f> {
    let mut i = fmu.instantiate(name).unwrap();
    i.setup_experiment(0.0, None).unwrap();
    i.enter_initialization_mode().unwrap();
    for (n, v) in set {
        i.set_number(n, *v).unwrap();
    }
    i.exit_initialization_mode().unwrap();
    i
}

/// A rate command with steps and a reversal.
fn rate(k: usize) -> f64 {
    match k {
        0..=99 => 0.5,
        100..=349 => 1.2,
        _ => -0.4,
    }
}

const CONTROLLER: &[(&str, f64)] = &[("law", 1.0), ("classical.filterset", 1.0)];

fn settings() -> Vec<(String, f64)> {
    CONTROLLER
        .iter()
        .map(|(n, v)| (n.to_string(), *v))
        .collect()
}

/// The plain loop: record omega and current at t_k, then exchange and step, in `order`.
fn plain_loop(fmus: &Fmus, order: Order) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let ctl_fmu = fmus.controller.as_ref().unwrap();
    let (pm, cm) = (fmus.plant.description(), ctl_fmu.description());
    let mut plant = started(&fmus.plant, "plant", &[]);
    let mut ctl = started(ctl_fmu, "controller", CONTROLLER);
    let r = |n: &str| pm.real(n).unwrap();
    let c = |n: &str| cm.real(n).unwrap();
    let (mut omega, mut current, mut applied) = (Vec::new(), Vec::new(), Vec::new());
    for k in 0..STEPS {
        let t = k as f64 * H;
        omega.push(plant.get_real(r("omega")).unwrap());
        current.push(plant.get_real(r("current")).unwrap());
        let measured = [
            rate(k),
            plant.get_real(r("omega_meas")).unwrap(),
            plant.get_real(r("theta")).unwrap(),
        ];
        let before = ctl.get_real(c("u_cmd")).unwrap();
        ctl.set_reals(&[c("rate_cmd"), c("omega_meas"), c("theta")], &measured)
            .unwrap();
        ctl.do_step(t, (k + 1) as f64 * H - t).unwrap();
        let u = match order {
            Order::GaussSeidel => ctl.get_real(c("u_cmd")).unwrap(),
            Order::Jacobi => before,
        };
        applied.push(u);
        plant.set_real(r("u_cmd"), u).unwrap();
        plant.do_step(t, (k + 1) as f64 * H - t).unwrap();
    }
    (omega, current, applied)
}

fn engine(
    fmus: &Fmus,
    order: Order,
    times: &[f64],
    command: impl Fn(usize) -> f64,
) -> gimbal_sim::cosim::Recording {
    let coupling = Coupling {
        order,
        exchange: Exchange::AtSamples,
    };
    let mut rig = Rig::closed_loop(fmus, &[], &settings(), coupling, 0.0).unwrap();
    let probes = [
        Probe::Real(rig.plant_real("omega").unwrap()),
        Probe::Real(rig.plant_real("current").unwrap()),
    ];
    record(&mut rig, times, command, &probes).unwrap()
}

#[test]
#[ignore = "needs build/fmus: run scripts/build first"]
fn both_couplings_make_exactly_the_calls_of_a_plain_loop() {
    let fmus = fmus();
    let times: Vec<f64> = (0..=STEPS).map(|k| k as f64 * H).collect();
    for order in [Order::GaussSeidel, Order::Jacobi] {
        let (omega, current, applied) = plain_loop(&fmus, order);
        let rec = engine(&fmus, order, &times, rate);
        assert_eq!(rec.columns[0][..STEPS], omega[..], "{order:?}: omega");
        assert_eq!(rec.columns[1][..STEPS], current[..], "{order:?}: current");
        assert_eq!(
            rec.u_cmd[..STEPS],
            applied[..],
            "{order:?}: u_cmd applied from t_k"
        );
    }
    let gs = engine(&fmus, Order::GaussSeidel, &times, rate);
    let jacobi = engine(&fmus, Order::Jacobi, &times, rate);
    assert_eq!(
        jacobi.u_cmd[0], 0.0,
        "Jacobi: nothing computed yet at t = 0"
    );
    assert_ne!(
        gs.u_cmd[0], 0.0,
        "Gauss-Seidel: the first sample's command at once"
    );
}

#[test]
#[ignore = "needs build/fmus: run scripts/build first"]
fn sparse_record_times_still_exchange_at_every_controller_sample() {
    let fmus = fmus();
    let every_ms: Vec<f64> = (0..=STEPS).map(|k| k as f64 * H).collect();
    let every_4ms: Vec<f64> = (0..=STEPS / 4).map(|k| (4 * k) as f64 * H).collect();
    let dense = engine(&fmus, Order::GaussSeidel, &every_ms, |_| 0.8);
    let sparse = engine(&fmus, Order::GaussSeidel, &every_4ms, |_| 0.8);
    for (k, omega) in sparse.columns[0].iter().enumerate() {
        assert_eq!(*omega, dense.columns[0][4 * k], "row {k}");
    }
    // The last row's command is the controller's next sample over one more interval.
    let last = sparse.u_cmd.len() - 1;
    assert_eq!(
        sparse.u_cmd[..last],
        dense
            .u_cmd
            .iter()
            .step_by(4)
            .take(last)
            .copied()
            .collect::<Vec<_>>()[..]
    );
}

#[test]
#[ignore = "needs build/fmus: run scripts/build first"]
fn open_loop_rows_read_the_command_they_apply() {
    let fmus = fmus();
    let mut rig = Rig::open_loop(&fmus, &[], 0.0).unwrap();
    let current = Probe::Real(rig.plant_real("current").unwrap());
    let times: Vec<f64> = (0..10).map(|k| k as f64 * H).collect();
    let rec = record(
        &mut rig,
        &times,
        |k| if k >= 5 { 1.0 } else { 0.0 },
        &[current],
    )
    .unwrap();
    assert_eq!(
        rec.u_cmd,
        (0..10)
            .map(|k| if k >= 5 { 1.0 } else { 0.0 })
            .collect::<Vec<_>>()
    );
    assert_eq!(rec.columns[0][4], 0.0);
    assert!(
        rec.columns[0][5] > 3.0,
        "the static motor's current jumps with the command"
    );
}
