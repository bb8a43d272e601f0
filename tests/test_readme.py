"""The README's and docs/'s examples work as printed: every Python block runs as a script saved in
the repository's root, from another working directory; every block after an `output:` marker is
what its command prints now (scripts/readme_outputs.py pastes them); the README stays a page a
newcomer reads (under 300 lines) and its links lead somewhere."""

import re
import subprocess
import sys

import pytest

from conftest import ROOT

PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
# Each block once: the README's examples stand in docs/ too.
BLOCKS = list(dict.fromkeys(block for page in PAGES
                            for block in re.findall(r"```python\n(.*?)```", page.read_text(), flags=re.S)))


def test_the_readme_is_short_has_its_examples_and_its_links_lead_somewhere():
    readme = (ROOT / "README.md").read_text()
    assert len(readme.splitlines()) < 300
    assert len(re.findall(r"```python\n", readme)) >= 2 and len(BLOCKS) >= 4
    for page in PAGES:
        for target in re.findall(r"\]\(([^)#]+)\)", page.read_text()):
            if not target.startswith("http"):
                assert (page.parent / target).exists(), (page.name, target)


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
