"""Type stubs of the native module (Rust, PyO3): the `gimbal` command line in-process."""

class GimbalError(Exception):
    """A command refused its input or failed; the message names the keyword argument."""

def run(argv: list[str]) -> str:
    """Run `gimbal ARGV...` (without the program name); returns what it prints."""

def simulate(argv: list[str], trace: bool) -> tuple[str, list[tuple[str, list[float]]] | None]:
    """Run `gimbal simulate ARGV...`; returns what it prints and, with `trace`, the trace's
    columns by name."""
