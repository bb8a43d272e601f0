"""The win64 binaries of both FMUs, tested for real: a small C master (tests/win64/closed_loop.c)
compiled with mingw and run under Debian's Wine must print, digit for digit, what the same
master compiled with gcc prints against the linux64 binaries, for every law. Wine 8 lacks
bcryptprimitives.dll, which Rust's standard library imports: the test puts a stand-in beside the
master's .exe (tests/win64/bcryptprimitives.c); the FMUs never carry it. Both platforms pass
fmpy's validator and the FMU Manipulation Toolbox's checker."""

import os
import pathlib
import shutil
import subprocess
import sys
import zipfile

import pytest
from fmpy.validation import validate_fmu

from conftest import CONTROLLER_FMU, CONTROLLER_FMU3, PLANT_FMU, PLANT_FMU3, ROOT

SOURCES = ROOT / "tests" / "win64"
FMUS = {"plant": PLANT_FMU, "controller": CONTROLLER_FMU}
WINE = shutil.which("wine64") or "/usr/lib/wine/wine64"


def platforms(fmu):
    return sorted({pathlib.PurePosixPath(n).parts[1] for n in zipfile.ZipFile(fmu).namelist()
                   if n.startswith("binaries/")})


@pytest.fixture(scope="module")
def unpacked(plant_fmu, tmp_path_factory):
    if "win64" not in platforms(PLANT_FMU):
        pytest.skip("the FMUs hold no win64 binaries: scripts/build said why it skipped them")
    work = tmp_path_factory.mktemp("win64")
    dirs = {}
    for name, fmu in FMUS.items():
        dirs[name] = work / name
        zipfile.ZipFile(fmu).extractall(dirs[name])
    subprocess.run(["gcc", "-O2", "-o", str(work / "closed_loop"), str(SOURCES / "closed_loop.c"), "-ldl"],
                   check=True)
    subprocess.run(["x86_64-w64-mingw32-gcc", "-O2", "-o", str(work / "closed_loop.exe"),
                    str(SOURCES / "closed_loop.c")], check=True)
    subprocess.run(["x86_64-w64-mingw32-gcc", "-shared", "-O2", "-o", str(work / "bcryptprimitives.dll"),
                    str(SOURCES / "bcryptprimitives.c"), "-ladvapi32"], check=True)
    return work, dirs


def test_both_fmus_carry_linux64_and_win64_and_no_shim(plant_fmu):
    for fmu in FMUS.values():
        assert platforms(fmu) == ["linux64", "win64"], platforms(fmu)
        assert not any("bcryptprimitives" in n for n in zipfile.ZipFile(fmu).namelist())


def test_the_fmi3_fmus_carry_the_same_libraries_under_fmi3_platform_tuples(plant_fmu):
    """One library per platform serves both versions: the FMI 3.0 FMU's x86_64-linux and
    x86_64-windows binaries are the FMI 2.0 FMU's linux64 and win64 ones, byte for byte."""
    for fmu2, fmu3 in [(PLANT_FMU, PLANT_FMU3), (CONTROLLER_FMU, CONTROLLER_FMU3)]:
        assert platforms(fmu3) == ["x86_64-linux", "x86_64-windows"], platforms(fmu3)
        two, three = zipfile.ZipFile(fmu2), zipfile.ZipFile(fmu3)
        for old, new in [("linux64", "x86_64-linux"), ("win64", "x86_64-windows")]:
            library = next(n for n in two.namelist() if n.startswith(f"binaries/{old}/"))
            assert two.read(library) == three.read(library.replace(old, new, 1)), library


@pytest.mark.parametrize("law", [1, 2, 3])
def test_the_win64_binaries_under_wine_print_the_linux64_numbers(unpacked, law):
    work, dirs = unpacked
    linux = subprocess.run([str(work / "closed_loop"), str(dirs["plant"]), str(dirs["controller"]), str(law)],
                           check=True, capture_output=True, text=True).stdout
    env = dict(os.environ, WINEDEBUG="-all", WINEPREFIX=str(work / "wineprefix"))
    windows = subprocess.run([WINE, str(work / "closed_loop.exe"), "plant", "controller", str(law)], cwd=work,
                             env=env, check=True, capture_output=True, text=True).stdout.replace("\r", "")
    assert len(linux.splitlines()) == 41
    assert windows == linux


def test_fmpy_and_the_fmu_manipulation_toolbox_accept_both_platforms(plant_fmu):
    fmutool = pathlib.Path(sys.executable).parent / "fmutool"
    for fmu in FMUS.values():
        assert validate_fmu(str(fmu)) == [], fmu
        out = subprocess.run([str(fmutool), "-input", str(fmu), "-check"], capture_output=True, text=True)
        text = out.stdout + out.stderr
        assert "No semantic error against the FMI-2 standard" in text, text
