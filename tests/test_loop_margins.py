"""The linear margins of `simulate --margins` against the nonlinear FMUs, for every law, on the
nominal plant and on one a production run could build:
* gain margin: with the amplifier gain scaled 10 % short of the margin the closed loop of both
  FMUs settles, 10 % past it it oscillates without end;
* phase margin: a measurement delay (`extension.delay`) of PM / crossover, the delay that uses
  the margin up at the crossover, 10 % short of it the loop settles, 10 % past it it oscillates.
  (Each of these loops crosses 0 dB once, so that delay is the loop's critical one.)
Stick-slip friction is off (the linearisation keeps only its viscous part); the amplifier and
the DSP output still saturate, so an unstable loop ends in a limit cycle rather than diverging.
What the test measures is the command's activity, the RMS of its sample-to-sample change, in
the last second of a 6 s run after a small rate step against that in the first second: a
settling loop's falls below 0.3 of it (the slowest, the classical law 10 % short of its critical
delay, reaches 0.16), an oscillating loop's stays above 0.5 of it (the lowest seen is 0.96)."""

import math

import numpy as np
import pytest
from fmpy import read_model_description

import gimbal_fmi
from conftest import ROOT

FMUS = str(ROOT / "build" / "fmus")
LAWS = ["classical", "pole_placement", "lqr"]
NO_STICK_SLIP = {"friction.static": 0.0, "friction.coulomb": 0.0}
# Parameters scaled from their nominal values: inertia -20 %, resistance +10 %.
PLANTS = {"nominal": {}, "off-nominal": {"load.inertia": 0.8, "motor.resistance": 1.1}}
SETTLED, OSCILLATING = 0.3, 0.5


def plant_parameters(plant_fmu, plant):
    """The plant's parameters, stick-slip off and `plant`'s scale factors applied to the FMU's
    own start values, and the nominal amplifier gain (1)."""
    start = {v.name: float(v.start) for v in read_model_description(plant_fmu).modelVariables
             if v.name in (*PLANTS[plant], "amp.gain")}
    scaled = {name: f * start[name] for name, f in PLANTS[plant].items()}
    return {**NO_STICK_SLIP, **scaled}, start["amp.gain"]


def linear_figures(law, params):
    return gimbal_fmi.simulate(law=law, params=params, margins=True, duration=0.01,
                               fmu_dir=FMUS).linear


def activity_ratio(law, params):
    """The command's activity in the last second of a 6 s run over that in the first."""
    run = gimbal_fmi.simulate(law=law, params=params, step=0.05, duration=6.0, arrays=True,
                              fmu_dir=FMUS)
    t, du = run.trace.time[1:], np.diff(run.trace.u_cmd)
    return math.sqrt(np.mean(du[t >= 5.0] ** 2) / np.mean(du[t < 1.0] ** 2))


def assert_margin_holds(law, params, name, critical, what):
    short = activity_ratio(law, {**params, name: 0.9 * critical})
    past = activity_ratio(law, {**params, name: 1.1 * critical})
    assert short < SETTLED, f"{law}, {name} 10 % short of {what}: activity ratio {short}"
    assert past > OSCILLATING, f"{law}, {name} 10 % past {what}: activity ratio {past}"


@pytest.mark.parametrize("plant", PLANTS)
@pytest.mark.parametrize("law", LAWS)
def test_gain_margin_is_where_the_fmu_loop_goes_unstable(plant_fmu, law, plant):
    params, amp_gain = plant_parameters(plant_fmu, plant)
    gm_db = linear_figures(law, params).gain_margin_db
    assert gm_db is not None and gm_db > 0, gm_db
    assert_margin_holds(law, params, "amp.gain", 10 ** (gm_db / 20) * amp_gain,
                        f"the {gm_db:.2f} dB gain margin")


@pytest.mark.parametrize("plant", PLANTS)
@pytest.mark.parametrize("law", LAWS)
def test_phase_margin_is_the_delay_the_fmu_loop_tolerates(plant_fmu, law, plant):
    params, _ = plant_parameters(plant_fmu, plant)
    linear = linear_figures(law, params)
    pm_deg, crossover_hz = linear.phase_margin_deg, linear.crossover_hz
    assert pm_deg is not None and pm_deg > 0, linear
    critical_delay = math.radians(pm_deg) / (2 * math.pi * crossover_hz)
    assert_margin_holds(law, params, "extension.delay", critical_delay,
                        f"the {pm_deg:.1f} deg phase margin at {crossover_hz:.2f} Hz")
