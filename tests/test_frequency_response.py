"""Frequency behaviour: a stepped-sine measurement through the FMU (the thesis's swept-sine test,
one frequency at a time) against the analytic response of the linearised plant.

Friction's nonlinear part is switched off (static and Coulomb zero; the viscous part is linear
and stays), the amplitude is small so the amplifier never saturates. At each frequency the
command is a sine sampled at least 32 times a period and at 1 kHz or faster (as a DSP would; a
coarser hold would alias the compliance resonance into the band), held over each communication
step. After the slow mechanical mode has settled, gain and phase are fitted over 4 whole periods
by least squares (sine, cosine, offset and drift). The hold's known effect on the input's
fundamental, sinc(f h) and a delay of h/2, is divided out. What remains for the true rate
omega (about 0.03 dB at 32 samples a period) is the hold's images aliasing back through the
plant's first-order roll-off; omega_meas, behind the 60 Hz filter, agrees to 1e-4 dB.
"""

import numpy as np
import pytest

FREQUENCIES_HZ = np.logspace(np.log10(0.5), np.log10(100.0), 20)
MIN_SAMPLES_PER_PERIOD = 32
MAX_STEP_S = 1e-3
SETTLE_S = 12.0  # 8 time constants of the slowest mode (0.70 rad/s with the defaults)
PERIODS = 4
AMPLITUDE_V = 0.05

CONFIGS = {
    "thesis physics-based model": {},
    "with motor pole and compliance": {"motor.inductance": 6.197e-3, "compliance.enabled": True},
    "with a high-pass and a lead on the measured rate": {
        "extension.highpass_enabled": True, "extension.highpass_freq": 0.8,
        "extension.zero_enabled": True, "extension.zero_freq": 15.0},
    "with a non-minimum-phase zero on the measured rate": {
        "extension.zero_enabled": True, "extension.zero_freq": 40.0, "extension.zero_rhp": True},
}


def analytic(p, f):
    """omega/u_cmd and omega_meas/u_cmd from the block diagram (thesis Fig. 2.1), written
    here independently of the FMU's state-space code."""
    s = 2j * np.pi * f
    n = p["drive.ratio"]
    if p["compliance.enabled"]:
        wz = 2 * np.pi * p["compliance.zero_freq"]
        wp = 2 * np.pi * p["compliance.pole_freq"]
        zz, zp = p["compliance.zero_damping"], p["compliance.pole_damping"]
        h = (wp / wz) ** 2 * (s**2 + 2 * zz * wz * s + wz**2) / (s**2 + 2 * zp * wp * s + wp**2)
    else:
        h = 1.0
    winding = p["motor.resistance"] + p["motor.inductance"] * s
    load = p["load.inertia"] * s + p["friction.viscous"]
    kt, kb, ka = p["motor.kt"], p["motor.kb"], p["amp.gain"]
    rate = n * h * kt * ka / (winding * load + n * n * h * kt * kb)
    wc, zc = 2 * np.pi * p["encoder.filter_freq"], p["encoder.filter_damping"]
    measured = rate * wc**2 / (s**2 + 2 * zc * wc * s + wc**2)
    if p["extension.highpass_enabled"]:
        measured *= s / (s + 2 * np.pi * p["extension.highpass_freq"])
    if p["extension.zero_enabled"]:
        measured *= 1 + (-1 if p["extension.zero_rhp"] else 1) * s / (2 * np.pi * p["extension.zero_freq"])
    return rate, measured


def stepped_sine(m, f):
    """Measured complex responses of omega and omega_meas to u_cmd at frequency f."""
    per_period = max(MIN_SAMPLES_PER_PERIOD, int(np.ceil(1.0 / (f * MAX_STEP_S))))
    w, h = 2 * np.pi * f, 1.0 / (f * per_period)
    n_settle = int(np.ceil(SETTLE_S * f)) * per_period
    n_total = n_settle + PERIODS * per_period
    t_end, samples = [], []
    for k in range(n_total):
        m.set("u_cmd", AMPLITUDE_V * np.sin(w * k * h))
        m.step(h)
        if k >= n_settle:
            t_end.append((k + 1) * h)
            samples.append(m.get("omega", "omega_meas"))
    t = np.array(t_end)
    basis = np.column_stack([np.sin(w * t), np.cos(w * t), np.ones_like(t), t - t[0]])
    coef, *_ = np.linalg.lstsq(basis, np.array(samples), rcond=None)
    hold = np.sinc(f * h) * np.exp(-1j * np.pi * f * h)  # np.sinc(x) = sin(pi x)/(pi x)
    return (coef[0] + 1j * coef[1]) / AMPLITUDE_V / hold


@pytest.mark.parametrize("config", CONFIGS)
def test_stepped_sine_through_the_fmu_matches_the_linearised_plant(master, plant_md, config):
    overrides = {"friction.static": 0.0, "friction.coulomb": 0.0, **CONFIGS[config]}
    p = {v.name: (v.start in ("true", True)) if v.type == "Boolean" else float(v.start)
         for v in plant_md.modelVariables if v.causality == "parameter"}
    p.update(overrides)
    worst_db = worst_deg = 0.0
    for f in FREQUENCIES_HZ:
        m = master(f"sine{f:.2f}").initialize(overrides)
        measured = stepped_sine(m, f)
        m.free()
        for got, expected in zip(measured, analytic(p, f)):
            err_db = abs(20 * np.log10(abs(got) / abs(expected)))
            err_deg = abs(np.degrees(np.angle(got / expected)))
            worst_db, worst_deg = max(worst_db, err_db), max(worst_deg, err_deg)
            assert err_db < 0.1, f"{config}, {f:.2f} Hz: gain off by {err_db:.3f} dB"
            assert err_deg < 1.0, f"{config}, {f:.2f} Hz: phase off by {err_deg:.3f} deg"
    print(f"{config}: worst {worst_db:.2e} dB, {worst_deg:.2e} deg over {len(FREQUENCIES_HZ)} points")
