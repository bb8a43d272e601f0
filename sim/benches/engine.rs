//! Speed of the plant FMU's doStep through the project's master and of the closed loop through
//! the engine, in a release build. Not a test: `scripts/bench.py` runs it side by side with a
//! baseline and writes the figures into the README.
//!
//!   cargo bench -p gimbal-sim --bench engine -- [--fmu-dir DIR] [--repeat N]
//!
//! Prints one JSON object: nanoseconds per 1 ms plant step (with and without friction events,
//! reading no outputs or all eleven) and the closed loop's real-time factor (both FMUs, 1 ms,
//! recording four signals), each the median of the repetitions.

use std::path::PathBuf;
use std::time::Instant;

use gimbal_sim::cosim::{record, Coupling, Exchange, Fmus, Order, Probe, Rig};
use gimbal_sim::simulate::{controller_settings, Filterset, Law};

const H: f64 = 1e-3;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Nanoseconds per 1 ms step of the plant alone driven by a 1 Hz sine of 1 V, which sticks and
/// breaks away at every reversal when friction is on; with `outputs`, all eleven outputs are
/// read after every step (nine Reals in one call, two Booleans).
fn plant_step_ns(fmus: &Fmus, friction: bool, outputs: bool, steps: usize) -> f64 {
    let off = [
        ("friction.static".to_string(), 0.0),
        ("friction.coulomb".to_string(), 0.0),
    ];
    let set: &[(String, f64)] = if friction { &[] } else { &off };
    let mut rig = Rig::open_loop(fmus, set, 0.0).expect("the plant FMU");
    let names = [
        "theta",
        "theta_meas",
        "omega",
        "omega_meas",
        "alpha",
        "current",
        "v_motor",
        "motor_torque",
        "friction_torque",
    ];
    let reals: Vec<_> = names.iter().map(|n| rig.plant_real(n).unwrap()).collect();
    let flags = [
        rig.plant_boolean("saturated").unwrap(),
        rig.plant_boolean("stuck").unwrap(),
    ];
    let mut values = [0.0; 9];
    let mut checksum = 0.0;
    let start = Instant::now();
    for k in 0..steps {
        let t = k as f64 * H;
        rig.set_command((std::f64::consts::TAU * t).sin()).unwrap();
        rig.advance_to(t + H).unwrap();
        if outputs {
            rig.read(&reals, &mut values).unwrap();
            for f in flags {
                checksum += rig.plant().get_boolean(f).unwrap() as u8 as f64;
            }
            checksum += values[0];
        }
    }
    let ns = start.elapsed().as_secs_f64() * 1e9 / steps as f64;
    std::hint::black_box(checksum);
    ns
}

/// Simulated seconds per wall-clock second of the classical closed loop, recording omega,
/// omega_meas, current and saturated at every 1 ms step, over `seconds` of rate steps.
fn closed_loop_real_time_factor(fmus: &Fmus, seconds: f64) -> f64 {
    let coupling = Coupling {
        order: Order::GaussSeidel,
        exchange: Exchange::AtCommunicationPoints,
    };
    let settings = controller_settings(Law::Classical, Filterset::Gimbal, &[]);
    let mut rig = Rig::closed_loop(fmus, &[], &settings, coupling, 0.0).unwrap();
    let probes = [
        Probe::Real(rig.plant_real("omega").unwrap()),
        Probe::Real(rig.plant_real("omega_meas").unwrap()),
        Probe::Real(rig.plant_real("current").unwrap()),
        Probe::Boolean(rig.plant_boolean("saturated").unwrap()),
    ];
    let times: Vec<f64> = (0..=(seconds / H).round() as usize)
        .map(|k| k as f64 * H)
        .collect();
    let start = Instant::now();
    let rec = record(
        &mut rig,
        &times,
        |k| if (k / 2000) % 2 == 0 { 1.0 } else { -0.5 },
        &probes,
    )
    .unwrap();
    let wall = start.elapsed().as_secs_f64();
    std::hint::black_box(rec);
    seconds / wall
}

fn main() {
    let mut fmu_dir = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../build/fmus"));
    let mut repeat = 7;
    let mut args = std::env::args().skip(1);
    while let Some(arg) = args.next() {
        match arg.as_str() {
            "--fmu-dir" => fmu_dir = args.next().expect("--fmu-dir DIR").into(),
            "--repeat" => {
                repeat = args
                    .next()
                    .and_then(|n| n.parse().ok())
                    .expect("--repeat N")
            }
            _ => {} // cargo bench passes --bench
        }
    }
    let fmus = Fmus::load(&fmu_dir, true).unwrap_or_else(|e| panic!("{e}"));
    let plant = |friction, outputs| {
        median(
            (0..repeat)
                .map(|_| plant_step_ns(&fmus, friction, outputs, 100_000))
                .collect(),
        )
    };
    let result = serde_json::json!({
        "fmu_dir": fmu_dir.display().to_string(),
        "plant_step_ns": {
            "events": {"no_outputs": plant(true, false), "eleven_outputs": plant(true, true)},
            "no_events": {"no_outputs": plant(false, false), "eleven_outputs": plant(false, true)},
        },
        "closed_loop_real_time_factor": median(
            (0..repeat).map(|_| closed_loop_real_time_factor(&fmus, 60.0)).collect()
        ),
    });
    println!("{result}");
}
