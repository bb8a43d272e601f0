//! Physics checks against the thesis's numbers and the solver under stiff parameters.
// Tests start from the thesis defaults and change one thing; that reads best as assignments.
#![allow(clippy::field_reassign_with_default)]

use super::*;

fn prepared(params: DriveParams) -> Drive {
    let mut d = Drive::new(params);
    d.prepare().expect("valid parameters");
    d
}

/// Command (V) that gives `current` (A) at standstill through the amplifier.
fn command_for_current(p: &DriveParams, current: f64) -> f64 {
    current * p.resistance / p.amp_gain
}

#[test]
fn full_command_gives_the_thesis_maximum_acceleration_without_friction() {
    let mut p = DriveParams::default();
    p.static_friction = 0.0;
    p.coulomb_friction = 0.0;
    p.viscous_friction = 0.0;
    let d = prepared(p);
    let out = d.outputs(1.5, 0.0);
    assert!(out.saturated);
    // Thesis §2.3.3: 15.3 lb·in / 5.7 lb·in·s² = 2.7 rad/s².
    assert!((out.alpha - 2.7).abs() < 0.05, "alpha = {}", out.alpha);
    let expected = p.kt * p.bus_voltage / p.resistance / p.inertia;
    assert!((out.alpha - expected).abs() < 1e-12);
}

#[test]
fn defaults_reach_the_back_emf_and_friction_limited_rate() {
    let p = DriveParams::default();
    let mut d = prepared(p);
    for _ in 0..4000 {
        d.step(1.5, 0.0, 0.01).unwrap();
    }
    let omega = d.outputs(1.5, 0.0).omega;
    // Steady state: V = Kb ω + R (Fc + Fv ω) / Kt.
    let analytic = (p.bus_voltage - p.resistance * p.coulomb_friction / p.kt)
        / (p.kb + p.resistance * p.viscous_friction / p.kt);
    assert!(
        (omega - analytic).abs() < 1e-6 * analytic,
        "{omega} vs {analytic}"
    );
    assert!((p.max_rate() - analytic).abs() < 1e-12);
    assert!((omega - 3.2).abs() < 0.05, "max rate {omega}");
}

#[test]
fn load_sticks_below_static_friction_and_breaks_away_above() {
    let p = DriveParams::default();
    let break_current = p.static_friction / p.kt;
    let mut below = prepared(p);
    for _ in 0..1000 {
        below
            .step(command_for_current(&p, 0.95 * break_current), 0.0, 1e-3)
            .unwrap();
        let out = below.outputs(0.0, 0.0);
        assert_eq!(out.omega, 0.0);
        assert_eq!(out.theta, 0.0);
    }
    let mut above = prepared(p);
    for _ in 0..100 {
        above
            .step(command_for_current(&p, 1.05 * break_current), 0.0, 1e-3)
            .unwrap();
    }
    assert!(above.outputs(0.0, 0.0).omega > 0.0);
}

/// Ramp the command slowly from zero in `direction` and return the current at breakaway.
fn breakaway_current(p: DriveParams, direction: f64) -> f64 {
    let mut d = prepared(p);
    let rate = 0.2; // V/s on the command: 0.73 A/s of current
    let h = 1e-3;
    for k in 0..20_000 {
        let u = direction * rate * k as f64 * h;
        d.step(u, 0.0, h).unwrap();
        let out = d.outputs(u, 0.0);
        if out.omega != 0.0 {
            return out.current;
        }
    }
    panic!("no breakaway");
}

#[test]
fn slow_current_ramp_reproduces_the_breakaway_measurement() {
    let p = DriveParams::default();
    let i_pos = breakaway_current(p, 1.0);
    let i_neg = breakaway_current(p, -1.0);
    let i_c = (i_pos - i_neg).abs() / 2.0;
    // Thesis eq. 2.2–2.4: I_c = 25 % of I_max = 28 V / 5.1 Ω.
    let fraction = i_c / p.max_current();
    assert!(
        (fraction - 0.25).abs() < 0.002,
        "I_c = {i_c} A = {fraction} of I_max"
    );
    // Eq. 2.3: 61.2 oz·in.
    let torque_oz_in = p.kt * i_c / 0.007_061_551_8;
    assert!((torque_oz_in - 61.2).abs() < 0.5, "{torque_oz_in} oz.in");
}

#[test]
fn current_bias_shifts_both_breakaway_currents() {
    let mut p = DriveParams::default();
    p.current_bias = 0.2;
    let i_pos = breakaway_current(p, 1.0);
    let i_neg = breakaway_current(p, -1.0);
    let i_c = (i_pos - i_neg).abs() / 2.0;
    assert!((i_c - p.static_friction / p.kt).abs() < 0.01, "I_c {i_c}");
    // The command needed forward is smaller than backward by the bias.
    let cmd_pos = (i_pos - p.current_bias) * p.resistance / p.amp_gain;
    let cmd_neg = (i_neg - p.current_bias) * p.resistance / p.amp_gain;
    assert!(cmd_pos.abs() < cmd_neg.abs(), "{cmd_pos} {cmd_neg}");
}

#[test]
fn stops_and_stays_stopped_without_chatter() {
    let p = DriveParams::default();
    let mut d = prepared(p);
    for _ in 0..500 {
        d.step(0.5, 0.0, 1e-3).unwrap();
    }
    assert!(d.outputs(0.5, 0.0).omega > 0.1);
    let mut sign_changes = 0;
    let mut last = d.outputs(0.0, 0.0).omega;
    for _ in 0..3000 {
        d.step(0.0, 0.0, 1e-3).unwrap();
        let w = d.outputs(0.0, 0.0).omega;
        if w * last < 0.0 {
            sign_changes += 1;
        }
        last = w;
    }
    let out = d.outputs(0.0, 0.0);
    assert_eq!(sign_changes, 0);
    assert!(out.stuck);
    assert_eq!(out.omega, 0.0);
}

#[test]
fn stiff_winding_and_one_second_steps_agree_with_fine_steps() {
    let mut p = DriveParams::default();
    p.inductance = p.resistance / (std::f64::consts::TAU * 1e4); // electrical pole at 10 kHz
    p.compliance.enabled = true;
    let mut coarse = prepared(p);
    let mut fine = prepared(p);
    let u = 0.8;
    for _ in 0..3 {
        coarse.step(u, 0.05, 1.0).unwrap();
    }
    for _ in 0..3000 {
        fine.step(u, 0.05, 1e-3).unwrap();
    }
    let (a, ..) = coarse.state();
    let (b, ..) = fine.state();
    for k in 0..N_STATES {
        let scale = a[k].abs().max(b[k].abs()).max(1e-9);
        assert!(
            (a[k] - b[k]).abs() / scale < 1e-6,
            "state {k}: {} vs {}",
            a[k],
            b[k]
        );
    }
    let out = coarse.outputs(u, 0.05);
    assert!(out.omega > 1.0 && out.omega.is_finite());
}

#[test]
fn inductance_matters_only_at_high_frequency() {
    let mut p = DriveParams::default();
    p.inductance = 6.197e-3;
    let with = LinearDrive::new(&p).unwrap();
    p.inductance = 0.0;
    let without = LinearDrive::new(&p).unwrap();
    let ratio =
        |f: f64| (with.frequency_response(f, 1, 0) / without.frequency_response(f, 1, 0)).norm();
    assert!((ratio(0.5) - 1.0).abs() < 1e-3);
    assert!(ratio(500.0) < 0.3, "pole at 131 Hz must attenuate 500 Hz");
}

/// ω/u from the block diagram, written independently of the state-space model.
fn block_diagram_rate_response(p: &DriveParams, f: f64) -> nalgebra::Complex<f64> {
    use nalgebra::Complex;
    let s = Complex::new(0.0, std::f64::consts::TAU * f);
    let n = p.drive_ratio;
    let c = &p.compliance;
    let h = if c.enabled {
        let wz = std::f64::consts::TAU * c.zero_freq;
        let wp = std::f64::consts::TAU * c.pole_freq;
        (s * s + 2.0 * c.zero_damping * wz * s + wz * wz)
            / (s * s + 2.0 * c.pole_damping * wp * s + wp * wp)
            * (wp * wp / (wz * wz))
    } else {
        Complex::from(1.0)
    };
    let winding = s * p.inductance + p.resistance;
    let load = s * p.inertia + p.viscous_friction;
    h * (n * p.kt * p.amp_gain) / (winding * load + h * (n * n * p.kt * p.kb))
}

#[test]
fn state_space_matches_the_block_diagram() {
    let mut p = DriveParams::default();
    p.inductance = 6.197e-3;
    p.compliance.enabled = true;
    p.drive_ratio = 1.7;
    let lin = LinearDrive::new(&p).unwrap();
    for f in [0.3, 2.0, 8.0, 30.0, 60.0, 150.0] {
        let expected = block_diagram_rate_response(&p, f);
        let got = lin.frequency_response(f, 1, 0);
        assert!(
            (got - expected).norm() < 1e-9 * expected.norm(),
            "f = {f}: {got} vs {expected}"
        );
        let wc = std::f64::consts::TAU * p.encoder_filter_freq;
        let s = nalgebra::Complex::new(0.0, std::f64::consts::TAU * f);
        let filter = wc * wc / (s * s + 2.0 * p.encoder_filter_damping * wc * s + wc * wc);
        let meas = lin.frequency_response(f, 2, 0);
        assert!((meas - expected * filter).norm() < 1e-9 * expected.norm());
    }
}

#[test]
fn rate_loop_model_has_the_same_response_with_fewer_states() {
    for (inductance, compliance, extension, order) in [
        (0.0, false, false, 3),
        (6.197e-3, true, false, 6),
        (6.197e-3, true, true, 9),
    ] {
        let mut p = DriveParams::default();
        p.inductance = inductance;
        p.compliance.enabled = compliance;
        p.extension.mode_enabled = extension;
        p.extension.lag_enabled = extension;
        let lin = LinearDrive::new(&p).unwrap();
        let rate = lin.rate_loop(&p, RateSensor::Encoder);
        assert_eq!(rate.a.nrows(), order);
        assert_eq!(rate.states.len(), order);
        for f in [0.2, 3.0, 40.0, 300.0] {
            let s = nalgebra::Complex::new(0.0, std::f64::consts::TAU * f);
            let m = nalgebra::DMatrix::<nalgebra::Complex<f64>>::identity(order, order) * s
                - rate.a.map(nalgebra::Complex::from);
            let x = m.lu().solve(&rate.b.map(nalgebra::Complex::from)).unwrap();
            let got = (rate.c.map(nalgebra::Complex::from) * x)[(0, 0)];
            let expected = lin.frequency_response(f, 2, 0);
            assert!(
                (got - expected).norm() < 1e-9 * expected.norm(),
                "{f} Hz: {got} vs {expected}"
            );
        }
    }
}

#[test]
fn quantised_encoder_rate_averages_to_the_true_rate() {
    let mut p = DriveParams::default();
    p.encoder_counts_per_rev = 1 << 16;
    let mut d = prepared(p);
    for _ in 0..3000 {
        d.step(0.5, 0.0, 1e-3).unwrap();
    }
    let (mut sum_meas, mut sum_true) = (0.0, 0.0);
    for _ in 0..1000 {
        d.step(0.5, 0.0, 1e-3).unwrap();
        let out = d.outputs(0.5, 0.0);
        sum_meas += out.omega_meas;
        sum_true += out.omega;
    }
    assert!(
        (sum_meas - sum_true).abs() / sum_true < 0.01,
        "{sum_meas} vs {sum_true}"
    );
}

#[test]
fn absurdly_long_steps_are_refused_not_run() {
    let mut d = prepared(DriveParams::default());
    assert_eq!(d.step(0.1, 0.0, 1e6), Err(StepError::TooLong(1e6)));
    assert!(d.step(0.1, 0.0, 1.0).is_ok());
}

#[test]
fn invalid_parameters_are_named() {
    let mut d = Drive::default();
    d.params_mut().resistance = -1.0;
    let e = d.prepare().unwrap_err();
    assert_eq!(e.param, PlantParam::MotorResistance);
    assert!(e.to_string().contains("-1"));
    assert_eq!(d.step(0.0, 0.0, 1e-3), Err(StepError::NotPrepared));
}

#[test]
fn stepping_allocates_nothing() {
    let mut sub_stepped = DriveParams::default();
    sub_stepped.inductance = 6.197e-3;
    sub_stepped.compliance.enabled = true;
    sub_stepped.encoder_counts_per_rev = 4096;
    sub_stepped.extension.delay = 2e-3;
    // The defaults (an ideal encoder) take whole steps between friction events.
    for p in [sub_stepped, DriveParams::default()] {
        let mut d = prepared(p);
        d.step(0.5, 0.0, 1e-3).unwrap();
        // Counted on this thread only: the other tests run beside it.
        let counted = allocation_counter::measure(|| {
            for k in 0..3000 {
                // Breakaway, reversal and sticking, with step sizes that change the cached
                // propagator.
                let u = 0.6 * (k as f64 * 0.004).sin();
                let h = if k % 7 == 0 { 2.5e-3 } else { 1e-3 };
                d.step(u, 0.0, h).unwrap();
                std::hint::black_box(d.outputs(u, 0.0));
            }
        });
        assert_eq!(counted.count_total, 0);
    }
}

#[test]
fn whole_steps_follow_the_sub_step_loop_through_stick_slip() {
    // A measurement delay makes the drive take every sub-step; it changes omega_meas only, so
    // the load's motion must be the whole-step drive's to rounding, events included.
    for compliance in [false, true] {
        let mut p = DriveParams::default();
        p.compliance.enabled = compliance;
        let mut whole = prepared(p);
        p.extension.delay = 1e-6;
        let mut sub_stepped = prepared(p);
        let (mut sticks, mut stuck) = (0, false);
        for k in 0..6000 {
            let u = 0.6 * (k as f64 * 2e-3).sin() + 0.05;
            whole.step(u, 0.0, 1e-3).unwrap();
            sub_stepped.step(u, 0.0, 1e-3).unwrap();
            let (a, b) = (whole.outputs(u, 0.0), sub_stepped.outputs(u, 0.0));
            for (x, y) in [
                (a.theta, b.theta),
                (a.omega, b.omega),
                (a.current, b.current),
            ] {
                assert!(
                    (x - y).abs() <= 1e-9 * (1.0 + y.abs()),
                    "step {k}: {x} vs {y}"
                );
            }
            assert_eq!(a.stuck, b.stuck, "step {k}");
            sticks += (a.stuck && !stuck) as usize;
            stuck = a.stuck;
        }
        assert!(sticks >= 3, "the command sticks and breaks away: {sticks}");
    }
}

#[test]
fn every_parameter_reads_back_what_was_set() {
    let mut p = DriveParams::default();
    for (k, param) in PlantParam::ALL.into_iter().enumerate() {
        let value = match param.kind() {
            ParamKind::Boolean | ParamKind::Flag | ParamKind::Choice(_) => 1.0,
            ParamKind::Integer => k as f64,
            ParamKind::Real => k as f64 + 0.5,
        };
        p.set(param, value);
        assert_eq!(p.get(param), value, "{param}");
        assert_eq!(param.name().parse::<PlantParam>(), Ok(param));
    }
    let unknown = "motor.nonsense".parse::<PlantParam>().unwrap_err();
    assert!(unknown
        .to_string()
        .contains("known: amp.gain, amp.bus_voltage"));
}

#[test]
fn validation_names_the_parameter_and_its_declared_bounds() {
    let refused = |param: PlantParam, value: f64| {
        let mut p = DriveParams::default();
        p.set(param, value);
        p.validate().unwrap_err().to_string()
    };
    let message = refused(PlantParam::ExtensionDelay, 2.0);
    assert_eq!(message, "parameter extension.delay = 2 must be in [0, 1] s");
    let message = refused(PlantParam::CompliancePoleDamping, 0.0);
    assert_eq!(message, "parameter compliance.pole_damping = 0 must be > 0");
    let message = refused(PlantParam::MotorInductance, -1e-3);
    assert_eq!(message, "parameter motor.inductance = -0.001 must be >= 0");
    let message = refused(PlantParam::AmpMode, 3.0);
    assert_eq!(
        message,
        "parameter amp.mode = 3 must be 1 (voltage) or 2 (current)"
    );
    let message = refused(PlantParam::CurrentBias, f64::NAN);
    assert_eq!(message, "parameter current.bias = NaN must be finite");
    let mut p = DriveParams::default();
    p.set(PlantParam::MotorInductance, 0.0);
    p.set(PlantParam::FrictionAsymmetric, 1.0);
    assert_eq!(p.validate(), Ok(()), "the bounds themselves, where allowed");
}

#[test]
fn a_choice_is_named_by_its_values_or_their_numbers() {
    let mode = PlantParam::AmpMode;
    assert_eq!(mode.choice_named("Voltage"), Some(VOLTAGE_AMPLIFIER));
    assert_eq!(mode.choice_named(" torque"), Some(CURRENT_AMPLIFIER));
    assert_eq!(mode.choice_named("2"), Some(CURRENT_AMPLIFIER));
    assert_eq!(mode.choice_named("3"), None);
    assert_eq!(PlantParam::LoadInertia.choice_named("1"), None);
}

#[test]
fn measurement_extension_multiplies_the_response_exactly() {
    let mut p = DriveParams::default();
    let plain = LinearDrive::new(&p).unwrap();
    p.extension.mode_enabled = true;
    p.extension.lag_enabled = true;
    let (fm, zm, fl) = (
        p.extension.mode_freq,
        p.extension.mode_damping,
        p.extension.lag_freq,
    );
    let extended = LinearDrive::new(&p).unwrap();
    for f in [1.0, 30.0, 90.0, 200.0] {
        let s = nalgebra::Complex::new(0.0, std::f64::consts::TAU * f);
        let (wm, wl) = (std::f64::consts::TAU * fm, std::f64::consts::TAU * fl);
        let factor = wm * wm / (s * s + s * (2.0 * zm * wm) + wm * wm) / (s / wl + 1.0);
        let expected = plain.frequency_response(f, 2, 0) * factor;
        let got = extended.frequency_response(f, 2, 0);
        assert!((got - expected).norm() < 1e-9 * expected.norm(), "{f} Hz");
        // The true rate is untouched.
        assert!(
            (extended.frequency_response(f, 1, 0) - plain.frequency_response(f, 1, 0)).norm()
                < 1e-12
        );
    }
    // And the time-domain drive reports the same measured rate at steady state.
    let mut d = prepared(p);
    for _ in 0..300 {
        d.step(0.5, 0.0, 0.1).unwrap();
    }
    let out = d.outputs(0.5, 0.0);
    assert!(
        (out.omega_meas - out.omega).abs() < 1e-6 * out.omega,
        "{out:?}"
    );
}

#[test]
fn zeros_and_high_pass_multiply_the_response_exactly_and_in_the_rate_loop() {
    let mut p = DriveParams::default();
    p.compliance.enabled = true;
    let plain = LinearDrive::new(&p).unwrap();
    let plain_loop = plain.rate_loop(&p, RateSensor::Encoder);
    for (rhp, highpass) in [(false, false), (true, false), (false, true), (true, true)] {
        let mut q = p;
        q.extension.zero_enabled = !highpass || rhp;
        q.extension.zero_rhp = rhp;
        q.extension.highpass_enabled = highpass;
        let (wz, wh) = (
            std::f64::consts::TAU * q.extension.zero_freq,
            std::f64::consts::TAU * q.extension.highpass_freq,
        );
        let extended = LinearDrive::new(&q).unwrap();
        let rate_loop = extended.rate_loop(&q, RateSensor::Encoder);
        for f in [0.3, 3.0, 30.0, 200.0] {
            let s = nalgebra::Complex::new(0.0, std::f64::consts::TAU * f);
            let mut factor = nalgebra::Complex::from(1.0);
            if q.extension.zero_enabled {
                factor *= 1.0 + if rhp { -s / wz } else { s / wz };
            }
            if highpass {
                factor *= s / (s + wh);
            }
            let expected = plain.frequency_response(f, 2, 0) * factor;
            let got = extended.frequency_response(f, 2, 0);
            assert!(
                (got - expected).norm() < 1e-9 * expected.norm(),
                "{f} Hz: {got} vs {expected}"
            );
            // The minimal rate-loop model (e = z1 − θ) carries the same response.
            let h = |m: &crate::RateLoopModel| {
                let n = m.a.nrows();
                let a = m.a.map(nalgebra::Complex::from);
                let lhs = nalgebra::DMatrix::<nalgebra::Complex<f64>>::identity(n, n) * s - a;
                let x = lhs.lu().solve(&m.b.map(nalgebra::Complex::from)).unwrap();
                (m.c.map(nalgebra::Complex::from) * x)[(0, 0)]
            };
            let loop_expected = h(&plain_loop) * factor;
            assert!(
                (h(&rate_loop) - loop_expected).norm() < 1e-6 * loop_expected.norm(),
                "{f} Hz"
            );
        }
    }
}

#[test]
fn a_high_passed_measured_rate_loses_its_steady_value() {
    let mut p = DriveParams::default();
    p.extension.highpass_enabled = true;
    let mut d = prepared(p);
    for _ in 0..400 {
        d.step(0.5, 0.0, 0.1).unwrap();
    }
    let out = d.outputs(0.5, 0.0);
    assert!(
        out.omega > 0.3 && out.omega_meas.abs() < 1e-6 * out.omega,
        "{out:?}"
    );
}

#[test]
fn measurement_delay_shifts_the_measured_rate_only() {
    let mut p = DriveParams::default();
    p.static_friction = 0.0;
    p.coulomb_friction = 0.0;
    let mut plain = prepared(p);
    p.extension.delay = 2e-3;
    let mut delayed = prepared(p);
    let mut history = Vec::new();
    for k in 0..2000 {
        let u = 0.3 * (k as f64 * 1e-4 * std::f64::consts::TAU * 20.0).sin();
        plain.step(u, 0.0, 1e-4).unwrap();
        delayed.step(u, 0.0, 1e-4).unwrap();
        history.push(plain.outputs(u, 0.0).omega_meas);
        let out = delayed.outputs(u, 0.0);
        assert_eq!(out.omega, plain.outputs(u, 0.0).omega);
        if k >= 20 {
            assert!((out.omega_meas - history[k - 20]).abs() < 1e-12, "step {k}");
        }
    }
}

#[test]
fn backlash_holds_the_encoder_until_the_load_crosses_the_play() {
    let mut p = DriveParams::default();
    p.static_friction = 0.0;
    p.coulomb_friction = 0.0;
    p.extension.backlash = 4e-3;
    let mut drive = prepared(p);
    let run = |u: f64, steps: usize, drive: &mut Drive| {
        for _ in 0..steps {
            drive.step(u, 0.0, 1e-3).unwrap();
        }
        drive.outputs(u, 0.0)
    };
    // Forward: the encoder trails the load by half the play.
    let forward = run(0.5, 300, &mut drive);
    assert!(forward.theta > 0.02, "{forward:?}");
    assert!(
        (forward.theta - forward.theta_meas - 2e-3).abs() < 1e-9,
        "{forward:?}"
    );
    // Reversing: the reading stays put while the load crosses the gap, then trails on the
    // other side.
    let mut held = drive.outputs(0.0, 0.0).theta_meas;
    let mut crossed = false;
    for _ in 0..3000 {
        let out = run(-0.5, 1, &mut drive);
        if !crossed {
            crossed = out.theta_meas < held - 1e-12;
            if !crossed {
                assert!(out.theta >= held - 2e-3 - 1e-9, "{out:?}");
            }
        }
        held = held.min(out.theta_meas);
    }
    let back = drive.outputs(-0.5, 0.0);
    assert!(crossed);
    assert!(
        (back.theta_meas - back.theta - 2e-3).abs() < 1e-9,
        "{back:?}"
    );
}

/// While the load crosses the play after a reversal, the encoder shaft stands still: the rate
/// derived from it falls towards zero though the load turns, and the loop that feeds it back
/// sees no motion. Without play the measured rate follows the load.
#[test]
fn the_measured_rate_stands_still_while_the_load_crosses_the_play() {
    let reversal = |backlash: f64| {
        let mut p = DriveParams::default();
        p.static_friction = 0.0;
        p.coulomb_friction = 0.0;
        p.extension.backlash = backlash;
        let mut drive = prepared(p);
        for _ in 0..300 {
            drive.step(0.5, 0.0, 1e-3).unwrap();
        }
        // The smallest measured rate, against the load's, while the load runs backward.
        let mut least: f64 = f64::INFINITY;
        for _ in 0..400 {
            drive.step(-0.5, 0.0, 1e-3).unwrap();
            let out = drive.outputs(-0.5, 0.0);
            if out.omega < -0.05 {
                least = least.min(out.omega_meas.abs() / out.omega.abs());
            }
        }
        least
    };
    let with_play = reversal(20e-3);
    let without = reversal(0.0);
    assert!(
        with_play < 0.05,
        "the encoder stands still in the gap: {with_play}"
    );
    assert!(without > 0.3, "the encoder follows the load: {without}");
}

/// Everything the drive reports of itself, without the base's and the gyro's outputs.
fn drive_signals(o: &DriveOutputs) -> [f64; 9] {
    [
        o.theta,
        o.theta_meas,
        o.omega,
        o.omega_meas,
        o.alpha,
        o.current,
        o.motor_torque,
        o.friction_torque,
        o.v_motor,
    ]
}

#[test]
fn the_gyro_and_a_base_at_rest_leave_the_drive_bit_for_bit() {
    let mut p = DriveParams::default();
    p.compliance.enabled = true;
    p.inductance = 6.197e-3;
    p.extension.mode_enabled = true;
    let mut other_gyro = p;
    other_gyro.gyro_bandwidth = 7.0;
    other_gyro.gyro_damping = 0.2;
    let (mut a, mut b) = (prepared(p), prepared(other_gyro));
    for k in 0..3000 {
        let u = 0.6 * (k as f64 * 0.004).sin() + if k % 700 < 300 { 0.2 } else { -0.3 };
        a.step(u, 0.01, 1e-3).unwrap();
        b.step_on_base(u, 0.01, 0.0, 1e-3).unwrap();
        let (oa, ob) = (a.outputs(u, 0.01), b.outputs(u, 0.01));
        let bits = |o: &DriveOutputs| drive_signals(o).map(f64::to_bits);
        assert_eq!(bits(&oa), bits(&ob), "step {k}");
    }
    assert!(a.outputs(0.0, 0.0).omega_gyro != b.outputs(0.0, 0.0).omega_gyro);
}

#[test]
fn a_free_load_stays_still_in_space_while_its_base_turns() {
    let mut p = DriveParams::default();
    p.static_friction = 0.0;
    p.coulomb_friction = 0.0;
    p.viscous_friction = 0.0;
    p.kb = 0.0;
    let mut d = prepared(p);
    for k in 1..=2000 {
        let base = 0.3 * (k as f64 * 1e-3 * 9.0).sin();
        d.step_on_base(0.0, 0.0, base, 1e-3).unwrap();
        let o = d.outputs(0.0, 0.0);
        assert!(
            o.omega_inertial.abs() < 1e-12,
            "step {k}: {}",
            o.omega_inertial
        );
        assert!(
            (o.omega + base).abs() < 1e-12,
            "relative rate {} at base {base}",
            o.omega
        );
        assert!(
            o.tau_base.abs() < 1e-12,
            "no torque through the drive: {}",
            o.tau_base
        );
    }
}

#[test]
fn static_friction_carries_the_load_on_a_gently_accelerating_base_and_lets_it_slip_beyond() {
    let p = DriveParams::default();
    let breakaway = p.breakaway_torque();
    for (fraction, holds) in [(0.8, true), (1.3, false)] {
        let accel = fraction * breakaway / p.inertia;
        let mut d = prepared(p);
        let h = 1e-3;
        for k in 1..=200 {
            d.step_on_base(0.0, 0.0, accel * h * k as f64, h).unwrap();
        }
        let o = d.outputs(0.0, 0.0);
        if holds {
            assert!(
                o.stuck && o.omega == 0.0,
                "{fraction}: slipped at {}",
                o.omega
            );
            let expected = -p.inertia * accel;
            assert!(
                (o.tau_base - expected).abs() < 1e-9,
                "{} vs {expected}",
                o.tau_base
            );
        } else {
            // Sliding back against the base: J ω' = −J a + Fc (plus viscous and back-EMF drag).
            assert!(!o.stuck && o.omega < 0.0, "{fraction}: {o:?}");
            assert!(o.alpha < -(accel - p.coulomb_friction / p.inertia) * 0.5);
        }
    }
}

#[test]
fn the_reaction_on_the_base_returns_the_load_momentum() {
    let p = DriveParams::default();
    let mut d = prepared(p);
    let h = 1e-4;
    let mut impulse = 0.0;
    for k in 0..30_000 {
        let u = if k < 12_000 { 0.8 } else { -0.5 };
        let start = d.outputs(u, 0.0).tau_base;
        d.step(u, 0.0, h).unwrap();
        impulse += 0.5 * h * (start + d.outputs(u, 0.0).tau_base);
    }
    let momentum = p.inertia * d.outputs(0.0, 0.0).omega_inertial;
    assert!(momentum.abs() > 0.1, "the load moves: {momentum}");
    assert!(
        (impulse + momentum).abs() < 1e-3 * momentum.abs(),
        "base impulse {impulse} vs load momentum {momentum}"
    );
}

#[test]
fn the_gyro_reads_the_inertial_rate_through_its_second_order_response() {
    let mut p = DriveParams::default();
    p.static_friction = 1e3;
    p.coulomb_friction = 1e3;
    let mut d = prepared(p);
    d.set_base_rate(0.7);
    d.step(0.0, 0.0, 1e-3).unwrap();
    let o = d.outputs(0.0, 0.0);
    assert!((o.omega_gyro - 0.7).abs() < 1e-12 && o.omega_inertial == 0.7);
    // A base sine at the gyro's bandwidth, the load held by friction: the reading is the
    // inertial rate at 1/(2ζ) and 90° behind.
    let f = p.gyro_bandwidth;
    let h = 1e-5;
    let (mut gyro, mut rate) = (
        nalgebra::Complex::new(0.0, 0.0),
        nalgebra::Complex::new(0.0, 0.0),
    );
    let periods = 40;
    let n = (periods as f64 / f / h).round() as usize;
    for k in 1..=2 * n {
        let t = k as f64 * h;
        d.step_on_base(
            0.0,
            0.0,
            0.7 + 0.1 * (std::f64::consts::TAU * f * t).sin(),
            h,
        )
        .unwrap();
        if k > n {
            let o = d.outputs(0.0, 0.0);
            let phasor = nalgebra::Complex::from_polar(1.0, -std::f64::consts::TAU * f * t);
            gyro += phasor * (o.omega_gyro - 0.7);
            rate += phasor * (o.omega_inertial - 0.7);
        }
    }
    let ratio = gyro / rate;
    let expected = 1.0 / (2.0 * p.gyro_damping);
    assert!(
        (ratio.norm() - expected).abs() < 1e-3,
        "{} vs {expected}",
        ratio.norm()
    );
    assert!(
        (ratio.arg().to_degrees() + 90.0).abs() < 0.1,
        "{}",
        ratio.arg().to_degrees()
    );
}

#[test]
fn the_gyro_rate_loop_model_reads_the_load_rate_through_the_gyro() {
    let p = DriveParams::default();
    let lin = LinearDrive::new(&p).unwrap();
    let model = lin.rate_loop(&p, RateSensor::Gyro);
    assert_eq!(model.states, ["omega", "gyro.rate", "gyro.acceleration"]);
    let n = model.a.nrows();
    for f in [0.5, 10.0, 100.0] {
        let jw = nalgebra::Complex::new(0.0, std::f64::consts::TAU * f);
        let m = nalgebra::DMatrix::<nalgebra::Complex<f64>>::identity(n, n) * jw
            - model.a.map(nalgebra::Complex::from);
        let x = m.lu().solve(&model.b.map(nalgebra::Complex::from)).unwrap();
        let y = (model.c.map(nalgebra::Complex::from) * x)[(0, 0)];
        let wg = std::f64::consts::TAU * p.gyro_bandwidth;
        let gyro = wg * wg / (jw * jw + 2.0 * p.gyro_damping * wg * jw + wg * wg);
        let expected = lin.frequency_response(f, 1, 0) * gyro;
        assert!(
            (y - expected).norm() < 1e-9 * expected.norm(),
            "{f} Hz: {y} vs {expected}"
        );
    }
}

/// An HSM150-like servo drive behind a current amplifier (1 A/V, torque constant 1 N·m/A, so the
/// command is the torque; a tenth of its inertia, to settle sooner): steady rates at two commands give the friction back by hand.
fn current_amplified() -> DriveParams {
    let mut p = DriveParams::default();
    p.amp_mode = CURRENT_AMPLIFIER;
    p.amp_gain = 1.0;
    p.kt = 1.0;
    p.inertia = 1.2e-5;
    p.static_friction = 0.02;
    p.coulomb_friction = 0.015;
    p.viscous_friction = 7e-5;
    p.current_limit = 0.39;
    p
}

fn steady_rate(p: DriveParams, u: f64) -> f64 {
    // Five seconds: thirty time constants J/b.
    let mut d = prepared(p);
    for _ in 0..5_000 {
        d.step(u, 0.0, 1e-3).unwrap();
    }
    d.outputs(u, 0.0).omega
}

#[test]
fn a_current_amplifier_forces_the_current_and_ignores_back_emf_and_winding() {
    let p = current_amplified();
    // (Kt i - Tc) / b at two torques, and the current is the command.
    for u in [0.05, 0.06] {
        let omega = steady_rate(p, u);
        assert!(
            (omega - (u - p.coulomb_friction) / p.viscous_friction).abs() < 1e-6,
            "{omega}"
        );
    }
    let mut other = p;
    other.kb = 0.5;
    other.inductance = 0.01;
    other.resistance = 100.0;
    assert_eq!(steady_rate(p, 0.05), steady_rate(other, 0.05));
    let d = prepared(p);
    let o = d.outputs(0.05, 0.0);
    assert_eq!(o.current, 0.05);
    assert!(!o.saturated);
    let limited = d.outputs(2.0, 0.0);
    assert_eq!(limited.current, p.current_limit);
    assert!(limited.saturated);
    // The linearisation: DC gain Ka Kt N / b, the mechanical pole b / (2 pi J), current = Ka u.
    let lin = LinearDrive::new(&p).unwrap();
    let dc = lin.frequency_response(1e-6, 1, 0).norm();
    assert!((dc / p.dc_gain() - 1.0).abs() < 1e-6 && (p.dc_gain() - 1.0 / 7e-5).abs() < 1e-6);
    assert!((p.mechanical_pole_hz() - 7e-5 / (std::f64::consts::TAU * 1.2e-5)).abs() < 1e-12);
    assert!((lin.frequency_response(10.0, 3, 0).re - 1.0).abs() < 1e-12);
    assert!((p.acceleration_gain() - 1.0 / 1.2e-5).abs() < 1e-6);
}

#[test]
fn asymmetric_friction_acts_in_the_negative_direction_only() {
    let mut p = current_amplified();
    let forward = steady_rate(p, 0.05);
    p.friction_asymmetric = true;
    p.coulomb_friction_neg = 0.025;
    p.viscous_friction_neg = 9e-5;
    assert_eq!(steady_rate(p, 0.05), forward, "forward is untouched");
    let reverse = steady_rate(p, -0.05);
    assert!((reverse - (-0.05 + 0.025) / 9e-5).abs() < 1e-6, "{reverse}");
    // Breakaway: the static friction (0.02) forward, the larger Coulomb friction (0.025) backward.
    let moves = |u: f64| {
        let mut d = prepared(p);
        for _ in 0..200 {
            d.step(u, 0.0, 1e-3).unwrap();
        }
        !d.outputs(u, 0.0).stuck
    };
    assert!(moves(0.021) && !moves(-0.024) && moves(-0.026));
    // Asymmetry switched on with equal values changes nothing, to the bit.
    let mut same = current_amplified();
    let plain: Vec<f64> = sine_run(same);
    same.friction_asymmetric = true;
    same.coulomb_friction_neg = same.coulomb_friction;
    same.viscous_friction_neg = same.viscous_friction;
    let differing = sine_run(same)
        .iter()
        .zip(&plain)
        .filter(|(a, b)| a != b)
        .count();
    assert_eq!(differing, 0);
}

/// The rate through 3 s of a sine that sticks and reverses.
fn sine_run(p: DriveParams) -> Vec<f64> {
    let mut d = prepared(p);
    (0..3000)
        .map(|k| {
            let u = 0.04 * (k as f64 * 4e-3).sin();
            d.step(u, 0.0, 1e-3).unwrap();
            d.outputs(u, 0.0).omega
        })
        .collect()
}

#[test]
fn whole_steps_follow_the_sub_step_loop_with_asymmetric_friction() {
    let mut p = current_amplified();
    p.friction_asymmetric = true;
    p.coulomb_friction_neg = 0.025;
    p.viscous_friction_neg = 9e-5;
    let whole = sine_run(p);
    p.extension.delay = 1e-6;
    let sub_stepped = sine_run(p);
    for (k, (a, b)) in whole.iter().zip(&sub_stepped).enumerate() {
        assert!(
            (a - b).abs() <= 1e-9 * (1.0 + b.abs()),
            "step {k}: {a} vs {b}"
        );
    }
    assert!(whole.iter().any(|w| *w < -1.0) && whole.iter().any(|w| *w > 1.0));
}

#[test]
fn a_drive_started_moving_holds_its_rate_with_every_filter_settled() {
    // A current amplifier commanding exactly the friction torque at the initial rate: the load
    // keeps turning at that rate, and every measured rate reads it from the first step.
    let mut p = DriveParams::default();
    p.amp_mode = crate::params::CURRENT_AMPLIFIER;
    p.amp_gain = 1.0;
    p.extension.mode_enabled = true;
    p.extension.lag_enabled = true;
    (p.init_theta, p.init_omega) = (0.3, -0.8);
    let torque = -(p.coulomb_friction + p.viscous_friction * 0.8);
    let u = torque / p.kt;
    let mut d = prepared(p);
    d.start_moving();
    for _ in 0..200 {
        d.step(u, 0.0, 1e-3).unwrap();
        let o = d.outputs(u, 0.0);
        assert!((o.omega + 0.8).abs() < 1e-9, "rate {}", o.omega);
        assert!(
            (o.omega_meas + 0.8).abs() < 1e-6,
            "measured {}",
            o.omega_meas
        );
        assert!((o.omega_gyro + 0.8).abs() < 1e-6, "gyro {}", o.omega_gyro);
    }
    let o = d.outputs(u, 0.0);
    assert!(
        (o.theta - (0.3 - 0.8 * 0.2)).abs() < 1e-9,
        "angle {}",
        o.theta
    );
}

#[test]
fn a_drive_started_at_zero_rate_is_the_drive_at_rest() {
    let mut moved = prepared(DriveParams::default());
    moved.start_moving();
    let rest = prepared(DriveParams::default());
    assert_eq!(moved.state(), rest.state());
}

#[test]
fn a_step_to_the_switch_stops_at_each_stick_and_slip_and_the_rest_meets_the_whole_step() {
    let mut p = DriveParams::default();
    p.inductance = 6.197e-3;
    let mut d = prepared(p);
    let (mut whole, h) = (d.clone(), 0.8);
    // From rest the winding's current builds up: the load breaks away inside the step.
    let breakaway = d.step_on_base_to_switch(0.5, 0.0, 0.0, h).unwrap();
    assert!(breakaway > 0.0 && breakaway < 0.1, "{breakaway}");
    assert!(!d.outputs(0.5, 0.0).stuck, "sliding from the switch on");
    // The switch is located to the event ladder's last rung (0.1 ms / 4096, 24 ns).
    let mut before = whole.clone();
    before.step(0.5, 0.0, breakaway - 1e-7).unwrap();
    assert!(before.outputs(0.5, 0.0).stuck, "still stuck just before it");
    let rest = d
        .step_on_base_to_switch(0.5, 0.0, 0.0, h - breakaway)
        .unwrap();
    assert_eq!(
        rest,
        h - breakaway,
        "no other switch while the command holds"
    );
    whole.step(0.5, 0.0, h).unwrap();
    // Released, the load slides to a stop inside the next step and stays stopped.
    let stop = d.step_on_base_to_switch(0.0, 0.0, 0.0, h).unwrap();
    assert!(stop > 0.0 && stop < h, "{stop}");
    assert!(d.outputs(0.0, 0.0).stuck && d.outputs(0.0, 0.0).omega == 0.0);
    let tail = d.step_on_base_to_switch(0.0, 0.0, 0.0, h - stop).unwrap();
    assert_eq!(tail, h - stop);
    whole.step(0.0, 0.0, h).unwrap();
    let (a, b) = (d.outputs(0.0, 0.0), whole.outputs(0.0, 0.0));
    for (x, y) in [
        (a.theta, b.theta),
        (a.omega, b.omega),
        (a.current, b.current),
    ] {
        assert!((x - y).abs() <= 1e-9 * (1.0 + y.abs()), "{x} vs {y}");
    }
    assert_eq!(a.stuck, b.stuck);
}
