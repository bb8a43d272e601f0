"""The FMI cross-check bundle (scripts/cross_check.py, issue 22 §5: FMI 2.0 and 3.0, co-simulation
and Model Exchange): the layout and files the cross-check rules ask for, passed by fmpy's validator
of a vendor repository, which must also catch a fault planted in a copy; its walker skips FMI 3.0,
so each 3.0 directory is checked by its test-FMU validation, which must catch a fault planted in a
3.0 copy; each .fmu carries its reference under extra/org.fmi-standard.fmi-ls-ref/."""

import shutil
import subprocess
import sys
import zipfile

import numpy as np
from fmpy.cross_check.validate_vendor_repo import read_csv, validate_repo, validate_test_fmu
from fmpy.validation import validate_fmu

from conftest import ROOT


def test_the_bundle_passes_the_cross_check_validator_and_a_planted_fault_fails(plant_fmu, controller_fmu, tmp_path):
    out = tmp_path / "bundle"
    subprocess.run([sys.executable, str(ROOT / "scripts" / "cross_check.py"), "--out", str(out)], check=True,
                   capture_output=True)
    count, _, problems = validate_repo(str(out))
    models = sorted(out.glob("fmus/*/*/*/gimbal-fmi/*/*"))
    assert {m.relative_to(out).parts[1:3] for m in models} == {
        ("2.0", "cs"), ("2.0", "me"), ("3.0", "cs"), ("3.0", "me")}
    assert problems == [] and count == len(models) >= 8, (count, problems, models)
    fmi3 = [m for m in models if m.relative_to(out).parts[1] == "3.0"]
    assert {m.relative_to(out).parts[3] for m in fmi3} <= {"x86_64-linux", "x86_64-windows"}
    for model_dir in fmi3:
        assert validate_test_fmu(str(model_dir)) == [], model_dir
    for model_dir in models:
        name = model_dir.name
        assert {p.name for p in model_dir.iterdir()} == {
            f"{name}.fmu", f"{name}_in.csv", f"{name}_ref.csv", f"{name}_ref.opt", "ReadMe.md"}
        header = (model_dir / f"{name}_ref.csv").read_text().splitlines()[0]
        assert header.startswith('"time",') and len(header.split(",")) <= 11, header
        fmu = model_dir / f"{name}.fmu"
        extra = "extra/org.fmi-standard.fmi-ls-ref/"
        with zipfile.ZipFile(fmu) as z:
            assert z.read(f"{extra}{name}_ref.csv") == (model_dir / f"{name}_ref.csv").read_bytes()
            assert f'source="{name}_ref.csv" role="result"' in z.read(f"{extra}fmi-ls-manifest.xml").decode()
        assert validate_fmu(str(fmu)) == [], fmu
    for plant in (m for m in models if m.name == "GimbalAzimuthPlant"):
        ref = read_csv(str(plant / "GimbalAzimuthPlant_ref.csv"))
        assert np.count_nonzero(np.diff(ref["stuck"])) >= 2, f"{plant}: the reference sticks and breaks away"
    plant = next(m for m in models if m.name == "GimbalAzimuthPlant")
    faulty = tmp_path / "faulty"
    shutil.copytree(plant, faulty / plant.relative_to(out))
    ref_csv = faulty / plant.relative_to(out) / "GimbalAzimuthPlant_ref.csv"
    lines = ref_csv.read_text().splitlines()
    lines[2], lines[3] = lines[3], lines[2]
    ref_csv.write_text("\n".join(lines) + "\n")
    found = validate_test_fmu(str(faulty / plant.relative_to(out)))
    assert any("monotonically" in p for p in found), found
    _, _, problems = validate_repo(str(faulty))
    assert problems, "the repository walker reports the planted fault too"
    plant3 = next(m for m in fmi3 if m.name == "GimbalAzimuthPlant")
    faulty3 = tmp_path / "faulty3" / plant3.relative_to(out)
    shutil.copytree(plant3, faulty3)
    ref_csv = faulty3 / "GimbalAzimuthPlant_ref.csv"
    lines = ref_csv.read_text().splitlines()
    lines[2], lines[3] = lines[3], lines[2]
    ref_csv.write_text("\n".join(lines) + "\n")
    found = validate_test_fmu(str(faulty3))
    assert any("monotonically" in p for p in found), found
    _, _, problems = validate_repo(str(tmp_path / "faulty3"))
    assert problems == [], "the walker does not look at 3.0: this is why each 3.0 directory is checked itself"
