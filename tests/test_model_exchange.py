"""The plant and the controller under an external integrator: fmpy's Model Exchange master
(`fmi_type='ModelExchange'` named explicitly) with CVode and with forward Euler, against the
co-simulation FMU's exact stick-slip on the same input (docs/model-exchange.md).

fmpy's ME master samples its inputs at each communication point and holds them through the
integrator's step. A command held per millisecond is given to it as a table with a duplicate
row at each millisecond, which fmpy turns into input events (an event, then the integrator
restarted); a plain table is only sampled, and CVode's multistep history then runs across the
changes: the last test measures what that costs."""

import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi2 import FMU2Slave

STOP = 1.5
PERIOD = 1e-3
#: Resolution of the co-simulation reference's switch times (s).
REFINED = 1e-6
GRID = np.arange(PERIOD, STOP + PERIOD / 2, PERIOD)


def command():
    """A 1.5 Hz sine about a small bias at each millisecond: the load sticks at its reversals
    and breaks away again when a millisecond's command exceeds the breakaway torque."""
    t = np.arange(0.0, STOP + PERIOD / 2, PERIOD)
    return np.array(list(zip(t, 0.6 * np.sin(2 * np.pi * 1.5 * t) + 0.05)),
                    dtype=[("time", np.float64), ("u_cmd", np.float64)])


def held(table):
    """The same command held per millisecond, as input events: rows (t_k, u_{k-1}), (t_k, u_k)."""
    rows = [tuple(table[0])]
    for j in range(1, len(table)):
        rows += [(table["time"][j], table["u_cmd"][j - 1]), tuple(table[j])]
    return np.array(rows, dtype=table.dtype)


def co_simulation(plant_fmu, name, start=None):
    """The plant's co-simulation FMU initialised with the `start` values: the slave and the
    value reference of each variable by name."""
    md = read_model_description(plant_fmu)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    s = FMU2Slave(guid=md.guid, unzipDirectory=extract(plant_fmu),
                  modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
    s.instantiate()
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    for variable, value in (start or {}).items():
        s.setReal([vr[variable]], [value])
    s.exitInitializationMode()
    return s, vr


@pytest.fixture(scope="module")
def exact(plant_fmu):
    """The co-simulation FMU stepped per millisecond with the command; a millisecond in which
    the load sticks or slips is redone from its saved state in 1 µs steps, so each switch is
    known to 1 µs. Returns the switches (time, stuck after) and the rate at each millisecond."""
    s, vr = co_simulation(plant_fmu, "exact")
    stuck, switches, rates = s.getBoolean([vr["stuck"]])[0], [], []
    for t, u in command()[:-1]:
        s.setReal([vr["u_cmd"]], [u])
        saved = s.getFMUstate()
        s.doStep(t, PERIOD)
        if s.getBoolean([vr["stuck"]])[0] != stuck:
            s.setFMUstate(saved)
            n = int(round(PERIOD / REFINED))
            for j in range(n):
                s.doStep(t + j * REFINED, REFINED)
                if s.getBoolean([vr["stuck"]])[0] != stuck:
                    switches.append((t + (j + 1) * REFINED, not stuck))
                    break
            s.setFMUstate(saved)
            s.doStep(t, PERIOD)
            stuck = not stuck
        s.freeFMUstate(saved)
        rates.append(s.getReal([vr["omega"]])[0])
    s.terminate()
    s.freeInstance()
    assert len(switches) >= 4, f"the command sticks and slips: {switches}"
    return switches, np.array(rates)


def under_model_exchange(plant_fmu, solver, table, output=("omega", "stuck"), **options):
    return simulate_fmu(plant_fmu, fmi_type="ModelExchange", solver=solver, stop_time=STOP,
                        input=table, output=list(output), **options)


def switches_of(result):
    """(time, stuck after) at each change of `stuck`, the first row with the new value."""
    stuck = result["stuck"].astype(bool)
    changed = np.flatnonzero(stuck[1:] != stuck[:-1]) + 1
    return list(zip(result["time"][changed], stuck[changed]))


def rates_on_the_millisecond(result):
    """The rate at each millisecond after its events (the last row of that time)."""
    last = np.searchsorted(result["time"], GRID + 1e-12, side="right") - 1
    return result["omega"][last]


def state_events(result):
    """Times of the events that fell between milliseconds (not input events)."""
    t = result["time"]
    repeated = np.unique(t[1:][t[1:] == t[:-1]])
    return repeated[np.abs(repeated / PERIOD - np.round(repeated / PERIOD)) > 1e-6]


def compare(exact, result):
    """Largest differences of switch time (s) and rate (rad/s); asserts the same switches."""
    (expected, rates), found = exact, switches_of(result)
    assert [s for _, s in found] == [s for _, s in expected], (found, expected)
    dt = max(abs(a - b) for (a, _), (b, _) in zip(found, expected))
    return dt, np.max(np.abs(rates_on_the_millisecond(result) - rates))


def test_the_plant_declares_both_interfaces(plant_fmu):
    md = read_model_description(plant_fmu)
    assert md.modelExchange is not None and md.coSimulation is not None
    assert md.numberOfContinuousStates == 13 and md.numberOfEventIndicators == 6


def test_cvode_meets_the_exact_stick_slip(plant_fmu, exact):
    """CVode (relative tolerance 1e-8): the same switches in the same order, each within 5 µs
    of the reference's (measured: 1 µs, the reference's resolution), no chattering (at most
    one state event per switch), the rate within 5e-6 rad/s at every millisecond (measured
    1.5e-6)."""
    result = under_model_exchange(plant_fmu, "CVode", held(command()), output_interval=PERIOD,
                                  relative_tolerance=1e-8)
    dt, dw = compare(exact, result)
    print(f"CVode: switch times within {dt:.2e} s, rates within {dw:.2e} rad/s")
    assert dt < 5e-6 and dw < 5e-6, (dt, dw)
    assert len(state_events(result)) <= len(exact[0]), state_events(result)


def test_euler_meets_the_switches_within_its_step(plant_fmu, exact):
    """Forward Euler at 0.1 ms, which notices an event at the first step past it: the same
    switches, each within two steps (measured: 14 µs), the rate within 1e-4 rad/s (3.3e-5)."""
    result = under_model_exchange(plant_fmu, "Euler", held(command()), step_size=1e-4,
                                  output_interval=1e-4)
    dt, dw = compare(exact, result)
    print(f"Euler: switch times within {dt:.2e} s, rates within {dw:.2e} rad/s")
    assert dt < 2e-4 and dw < 1e-4, (dt, dw)


def test_a_plain_table_under_cvode_is_the_documented_sample_and_hold(plant_fmu, exact):
    """Without input events fmpy holds the sampled command but CVode steps across its changes:
    the same switches (a breakaway a millisecond's command causes is seen where the FMU asks
    for the event at the end of the integrator's step), but their times off by up to 2 ms and
    the rates by up to 2e-3 rad/s (measured: 0.93 ms, 6.4e-4 rad/s), the bounds
    docs/model-exchange.md gives."""
    result = under_model_exchange(plant_fmu, "CVode", command(), output_interval=PERIOD,
                                  relative_tolerance=1e-8)
    dt, dw = compare(exact, result)
    print(f"CVode on a plain table: switch times within {dt:.2e} s, rates within {dw:.2e} rad/s")
    assert dt < 2e-3 and dw < 2e-3, (dt, dw)


#: The play the backlash tests put between load and encoder (rad).
PLAY = 4e-3


def stepped(plant_fmu, commands, period, outputs, start=None):
    """The co-simulation FMU stepped by `period` with `commands` (one per millisecond, held);
    `outputs` at each millisecond."""
    s, vr = co_simulation(plant_fmu, "stepped", start)
    per_ms = int(round(PERIOD / period))
    rows = []
    for k, u in enumerate(commands):
        s.setReal([vr["u_cmd"]], [u])
        for j in range(per_ms):
            s.doStep(k * PERIOD + j * period, period)
        rows.append(s.getReal([vr[name] for name in outputs]))
    s.terminate()
    s.freeInstance()
    return np.array(rows)


def on_the_millisecond(result, name):
    """`name` at each millisecond after its events (the last row of that time)."""
    last = np.searchsorted(result["time"], GRID + 1e-12, side="right") - 1
    return result[name][last]


def contact(theta, theta_meas):
    """Where the load is in the play, from the angles: +1 pushing forward, -1 backward, 0 free."""
    ahead = theta - theta_meas
    return np.where(ahead >= PLAY / 2 - 1e-9, 1, np.where(ahead <= -PLAY / 2 + 1e-9, -1, 0))


#: The play under each solver: its options, and the bounds on the measured angle (rad) and on
#: the measured rate against the co-simulation step at 0.1 ms sub-steps (rad/s).
PLAY_RUNS = {
    "CVode": (dict(output_interval=PERIOD, relative_tolerance=1e-8), 1e-6, 1e-3),
    "Euler": (dict(step_size=1e-4, output_interval=1e-4), 1e-4, 2e-3),
}


@pytest.mark.parametrize("solver", PLAY_RUNS)
def test_the_play_under_an_integrator_is_the_limit_of_the_steps_held_shaft(plant_fmu, solver):
    """Backlash under CVode (relative tolerance 1e-8) and forward Euler at 0.1 ms: the load takes
    up the play, leaves it and takes it up on the other flank as in co-simulation, at the same
    milliseconds; no chattering; the measured angle within PLAY_RUNS's bound; the measured rate
    within its bound of the co-simulation step, which holds the encoder shaft's angle over each
    0.1 ms sub-step, and under CVode within a fifth of that of the step at 10 µs sub-steps
    (measured, with -s: the numbers printed; docs/model-exchange.md).

    fmpy's Euler keeps the indicators from before an event (`ForwardEuler.reset` does nothing),
    so it sees each event it has just handled once more at its next step: it is allowed two
    events per change where CVode is allowed one."""
    options, angle_bound, rate_bound = PLAY_RUNS[solver]
    table = command()
    start = {"extension.backlash": PLAY}
    outputs = ["theta", "theta_meas", "omega_meas"]
    result = under_model_exchange(plant_fmu, solver, held(table), outputs + ["stuck"],
                                  start_values=start, **options)
    me = np.array([on_the_millisecond(result, name) for name in outputs]).T
    coarse = stepped(plant_fmu, table["u_cmd"][:-1], PERIOD, outputs, start)
    pushed = contact(me[:, 0], me[:, 1])
    np.testing.assert_array_equal(pushed, contact(coarse[:, 0], coarse[:, 1]))
    switches = np.count_nonzero(np.diff(pushed))
    assert switches >= 3, f"the play is taken up and left: {switches}"
    changes = switches + len(switches_of(result))
    events = len(state_events(result))
    assert events <= changes * (1 if solver == "CVode" else 2), (events, changes)
    angle = np.max(np.abs(me[:, 1] - coarse[:, 1]))
    rate = np.max(np.abs(me[:, 2] - coarse[:, 2]))
    print(f"play under {solver}: {switches} contact changes, {events} state events, measured "
          f"angle within {angle:.2e} rad, measured rate within {rate:.2e} rad/s of the step")
    assert angle < angle_bound and rate < rate_bound, (angle, rate)
    if solver == "CVode":
        fine = stepped(plant_fmu, table["u_cmd"][:-1], 1e-5, outputs, start)
        rate_fine = np.max(np.abs(me[:, 2] - fine[:, 2]))
        print(f"  against the step at 10 µs sub-steps: {rate_fine:.2e} rad/s")
        assert rate_fine < rate / 5, (rate, rate_fine)


def test_the_amplifiers_limits_under_cvode_are_the_steps(plant_fmu):
    """A command past the bus voltage's limit, held per millisecond: under CVode the amplifier
    reaches and leaves its limit at the input events where the command crosses it, the
    `saturated` flag at every millisecond is the co-simulation step's (both under the command
    of the millisecond that ends there) and the rate within
    5e-6 rad/s of it (measured: the number printed with -s)."""
    table = command()
    table["u_cmd"] *= 5.0
    me = under_model_exchange(plant_fmu, "CVode", held(table), ["omega", "saturated"],
                              output_interval=PERIOD, relative_tolerance=1e-8)
    cs = stepped(plant_fmu, table["u_cmd"][:-1], PERIOD, ["omega", "v_motor"])
    bus = next(float(v.start) for v in read_model_description(plant_fmu).modelVariables
               if v.name == "amp.bus_voltage")
    # At each millisecond before its input event: under the command that millisecond's step took.
    first = np.searchsorted(me["time"], GRID - 1e-12, side="left")
    saturated = me["saturated"][first].astype(bool)
    assert saturated.any() and not saturated.all()
    np.testing.assert_array_equal(saturated, np.abs(cs[:, 1]) >= bus)
    rate = np.max(np.abs(on_the_millisecond(me, "omega") - cs[:, 0]))
    print(f"amplifier limits under CVode: rate within {rate:.2e} rad/s")
    assert rate < 5e-6, rate


def test_the_controller_samples_at_its_time_events(controller_fmu):
    """Under Model Exchange the controller samples at its time events, the first at the start:
    the same samples as the co-simulation FMU's stepped at 1 ms, each seen at its own instant
    (after the event there) where a co-simulation master sees it at the end of the step that
    takes it."""
    signal = np.array([(0.0, 0.1, 0.0), (1.0, 0.1, 0.05)],
                      dtype=[("time", np.float64), ("rate_cmd", np.float64), ("omega_meas", np.float64)])
    me = simulate_fmu(controller_fmu, fmi_type="ModelExchange", stop_time=0.05, output_interval=1e-3,
                      input=signal, output=["u_cmd"], record_events=False)
    cs = simulate_fmu(controller_fmu, fmi_type="CoSimulation", stop_time=0.05, output_interval=1e-3,
                      input=signal, output=["u_cmd"])
    assert np.abs(me["u_cmd"]).max() > 0
    assert cs["u_cmd"][0] == 0.0
    np.testing.assert_array_equal(me["u_cmd"][:-1], cs["u_cmd"][1:])
