"""The honesty rules of issue 10 as predicates, one source for the blind tests (which assert that
every rule that applies holds) and for scripts/bench_honesty.py (which counts how often each
does). Each function returns {rule: held} with only the rules that apply to the case; the
generator's labels reach a rule, never the diagnosis."""

import re

import recordgen

# The FMU's frequency-response rules, in the order the README's table lists them.
FRF_RULES = [
    "noise estimated within 30 %",
    "never 'noise' when the rest is above it",
    "within_band right on every finding",
    "out-of-band findings described as bounded",
    "no negative value in a finding or its cause",
    "two-mass reading only when the pole is above the zero",
]

RECORD_RULES = [
    "fault found with its size",
    "no data finding elsewhere",
    "hidden effect named, nothing else",
    "hidden effect recovered",
]

NEGATIVE_NUMBER = re.compile(r"(?<![\w.])-\d")


def frequencies(finding):
    return [v for k, v in finding["params"].items() if k.endswith("_hz")]


def frf_rules(result, text, band, noise_db, noise_deg):
    """The rules on one FRF diagnosis (`result` its JSON, `text` its report) of data measured over
    `band` (lo, hi Hz) with the generator's noise `noise_db` / `noise_deg` (1 sigma)."""
    noise, left, findings = result["noise"], result["extended"], result["findings"]
    rules = {FRF_RULES[0]: abs(noise["mag_db"] / noise_db - 1) < 0.3 and abs(noise["phase_deg"] / noise_deg - 1) < 0.3}
    if left["mag_rms_db"] > 2 * noise_db or left["phase_rms_deg"] > 2 * noise_deg:
        rules[FRF_RULES[1]] = (result["unexplained"] is not None and "the residual is noise" not in text
                               and "not explained by any effect" in text)
    inside = [all(band[0] <= f <= band[1] for f in frequencies(x)) for x in findings]
    if findings:
        rules[FRF_RULES[2]] = all(x["within_band"] == i for x, i in zip(findings, inside))
        rules[FRF_RULES[4]] = all(all(v >= 0 for v in x["params"].values())
                                  and not NEGATIVE_NUMBER.search(x["cause"]) for x in findings)
    outside = [x for x, i in zip(findings, inside) if not i]
    if outside:
        rules[FRF_RULES[3]] = all(x["cause"].startswith("outside the measured band") for x in outside)
    pairs = [x for x in findings if x["effect"] == "resonance_pair"]
    if pairs:
        rules[FRF_RULES[5]] = all(two_mass_reading_is_right(x) for x in pairs)
    return rules


def two_mass_reading_is_right(pair):
    two_mass = pair["params"]["pole_hz"] > 1.02 * pair["params"]["zero_hz"]
    return (pair["physical"] is not None) == two_mass and ("two-mass drive with" in pair["cause"]) == two_mass


# The column each late-logging fault delays: (loop, column, sample period s).
LATE_COLUMN = {"late_command": ("open", "u_cmd", 4e-3), "late_rate_command": ("closed", "rate_cmd", 1e-3),
               "late_logged_command": ("closed", "u_cmd", 1e-3)}


def close(a, b, rel=1e-9):
    return abs(a - b) <= rel * abs(b)


def fault_found(found, fault, size):
    """Whether the data findings per loop hold `fault` with its `size`, and only it, in its record."""
    loop = LATE_COLUMN[fault][0] if fault in LATE_COLUMN else "open"
    if len(found[loop]) != 1:
        return False
    [finding] = found[loop]
    if fault in LATE_COLUMN:
        _, column, period = LATE_COLUMN[fault]
        return (finding["kind"] == "misaligned" and finding["signal"] == column and finding["samples"] == size
                and close(finding["lag_s"], size * period, 1e-6))
    if fault == "clipped_current":
        if finding["kind"] != "clipped" or finding["signal"] != "current":
            return False
        limits = [-finding["limit"], finding["limit"]] if "limit" in finding else finding["limits"]
        return all(limit is None or close(limit, side) for limit, side in zip(limits, [-size, size]))
    if fault == "quantized_encoder":
        return finding["kind"] == "quantized" and finding["signal"] == "theta_meas" and close(finding["step"], size)
    return finding["kind"] == "gap" and close(finding["to_s"] - finding["from_s"], (size + 1) * 4e-3, 1e-6)


def record_rules(result, fault, fault_size, kind, size):
    """The rules on one diagnosis of a record pair with logging fault `fault` of `fault_size` and
    hidden effect `kind` of `size`."""
    found = {r["loop"]: r["data_findings"] for r in result["records"]}
    other = "closed" if fault not in LATE_COLUMN or LATE_COLUMN[fault][0] == "open" else "open"
    named = recordgen.found(result)
    return {
        RECORD_RULES[0]: fault_found(found, fault, fault_size),
        RECORD_RULES[1]: found[other] == [],
        RECORD_RULES[2]: set(named) == {kind},
        RECORD_RULES[3]: kind in named and abs(named[kind] / size - 1) < recordgen.tolerance(kind),
    }


def broken(rules):
    """The rules that did not hold."""
    return [rule for rule, held in rules.items() if not held]
