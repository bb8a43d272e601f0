//! The engine and the master allocate nothing per step of a closed loop (the FMUs' own
//! allocations are their tests'). Needs build/fmus (scripts/build); scripts/test runs it:
//! `cargo test -p gimbal-sim -- --ignored`.

use std::path::Path;

use gimbal_sim::cosim::{Coupling, Exchange, Fmus, Order, Rig};
use gimbal_sim::simulate::{controller_settings, Filterset, Law};

#[test]
#[ignore = "needs build/fmus: run scripts/build first"]
fn a_closed_loop_step_allocates_nothing_in_either_coupling() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../build/fmus");
    let fmus = Fmus::load(&dir, true).unwrap();
    let settings = controller_settings(Law::Classical, Filterset::Gimbal, &[]);
    for order in [Order::GaussSeidel, Order::Jacobi] {
        for exchange in [Exchange::AtCommunicationPoints, Exchange::AtSamples] {
            let coupling = Coupling { order, exchange };
            let mut rig = Rig::closed_loop(&fmus, &[], &settings, coupling, 0.0).unwrap();
            let probes = [
                rig.plant_real("omega").unwrap(),
                rig.plant_real("current").unwrap(),
            ];
            let mut values = [0.0; 2];
            rig.set_command(1.0).unwrap();
            rig.advance_to(4e-3).unwrap();
            // Counted on this thread only.
            let counted = allocation_counter::measure(|| {
                for k in 1..2000 {
                    rig.set_command(if k < 1000 { 1.0 } else { -0.5 }).unwrap();
                    rig.read(&probes, &mut values).unwrap();
                    rig.advance_to((k + 1) as f64 * 4e-3).unwrap();
                }
            });
            assert_eq!(counted.count_total, 0, "{coupling:?}");
        }
    }
}
