"""The README's examples work as printed: every Python block runs as a script saved in the
repository's root, from another working directory; every block after an `output:` marker is
what its command prints now (scripts/readme_outputs.py pastes them)."""

import re
import subprocess
import sys

import pytest

from conftest import ROOT

BLOCKS = re.findall(r"```python\n(.*?)```", (ROOT / "README.md").read_text(), flags=re.S)


def test_the_readme_has_its_python_examples():
    assert len(BLOCKS) >= 4


@pytest.mark.parametrize("index", range(len(BLOCKS)))
def test_a_readme_python_block_runs_from_anywhere(plant_fmu, tmp_path, index):
    script = ROOT / f"readme_example_{index}.py"
    script.write_text(BLOCKS[index])
    try:
        out = subprocess.run([sys.executable, str(script)], cwd=tmp_path, capture_output=True, text=True,
                             timeout=300)
    finally:
        script.unlink()
    assert out.returncode == 0, out.stderr
    if "rad/s" in BLOCKS[index]:
        assert "rad/s" in out.stdout, out.stdout


def test_the_pasted_outputs_are_what_the_commands_print(plant_fmu):
    out = subprocess.run([sys.executable, str(ROOT / "scripts" / "readme_outputs.py"), "--check"],
                         capture_output=True, text=True)
    assert out.returncode == 0, out.stdout + out.stderr
