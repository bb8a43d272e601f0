"""The linear gain margin of `simulate --margins` against the nonlinear FMUs: with the amplifier
gain scaled 10 % short of the margin the closed loop of both FMUs settles, 10 % past it it
oscillates without end, for every law, on the nominal plant and on one a production run could
build. Stick-slip friction is off (the linearisation keeps only its viscous part); the amplifier
and the DSP output still saturate, so an unstable loop ends in a limit cycle rather than
diverging, which is what the test detects: the command's sample-to-sample changes in the last
second against those in the first."""

import numpy as np
import pytest
from fmpy import read_model_description

import gimbal_fmi
from conftest import ROOT

FMUS = str(ROOT / "build" / "fmus")
NO_STICK_SLIP = {"friction.static": 0.0, "friction.coulomb": 0.0}
# Parameters scaled from their nominal values: inertia -20 %, resistance +10 %.
PLANTS = {"nominal": {}, "off-nominal": {"load.inertia": 0.8, "motor.resistance": 1.1}}


def plant_parameters(plant_fmu, plant):
    """The plant's parameters: stick-slip off, and `plant`'s scale factors applied to the FMU's
    own start values."""
    start = {v.name: float(v.start) for v in read_model_description(plant_fmu).modelVariables
             if v.name in (*PLANTS[plant], "amp.gain")}
    return {**NO_STICK_SLIP, **{name: f * start[name] for name, f in PLANTS[plant].items()}}, start


def command_activity(law, params):
    """RMS of the command's sample-to-sample change (V) in the first and the last second of a
    4 s run after a small rate step."""
    run = gimbal_fmi.simulate(law=law, params=params, step=0.05, duration=4.0, arrays=True,
                              fmu_dir=FMUS)
    t, du = run["trace"]["time"][1:], np.diff(run["trace"]["u_cmd"])
    return (np.sqrt(np.mean(du[t < 1.0] ** 2)), np.sqrt(np.mean(du[t >= 3.0] ** 2)))


@pytest.mark.parametrize("plant", PLANTS)
@pytest.mark.parametrize("law", ["classical", "pole_placement", "lqr"])
def test_gain_margin_is_where_the_fmu_loop_goes_unstable(plant_fmu, law, plant):
    params, start = plant_parameters(plant_fmu, plant)
    linear = gimbal_fmi.simulate(law=law, params=params, margins=True, duration=0.01,
                                 fmu_dir=FMUS)["linear"]
    margin = 10 ** (linear["gain_margin_db"] / 20)
    assert margin > 1.0, linear
    amp_gain = start["amp.gain"]
    first, last = command_activity(law, {**params, "amp.gain": 0.9 * margin * amp_gain})
    assert last < 0.1 * first, f"{law} short of its {linear['gain_margin_db']:.2f} dB: {first} -> {last}"
    first, last = command_activity(law, {**params, "amp.gain": 1.1 * margin * amp_gain})
    assert last > 0.5 * first, f"{law} past its {linear['gain_margin_db']:.2f} dB: {first} -> {last}"
