"""Type stubs of the native module (Rust, PyO3): the `gimbal` command line in-process."""

class GimbalError(Exception):
    """A command refused its input or failed; the message names the keyword argument."""

def simulate(argv: list[str], trace: bool) -> tuple[dict, list[tuple[str, list[float]]] | None]:
    """Run `gimbal simulate ARGV...`; returns the run's figures (the fields of its JSON, numbers
    not finite as NaN or infinity) and, with `trace`, the trace's columns by name."""

def design(argv: list[str]) -> dict:
    """`gimbal design ARGV...`'s design: the fields of its JSON (poles as [re, im] pairs)."""

def diagnose(argv: list[str]) -> dict:
    """`gimbal diagnose ARGV...`'s diagnosis: the fields of its JSON (numbers not finite as NaN
    or infinity)."""

def start_values(fmu_dir: str) -> list[tuple[str, float]]:
    """The start values of both FMUs in `fmu_dir` by name (a Boolean as 0 or 1)."""

def law_name(text: str) -> str | None:
    """The one name of the control law `text` spells (`place` is `pole_placement`), or None."""

def frf(argv: list[str]) -> tuple[str, str, list[tuple[str, list[float]]]]:
    """`gimbal frf ARGV...`'s response: input and output names, and the columns by name."""

def frf_estimate(argv: list[str]) -> tuple[str, str, str, list[tuple[str, list[float]]]]:
    """`gimbal frf-estimate ARGV...`'s estimate: input and output names, how it was estimated,
    and the columns by name (with the spectra)."""
