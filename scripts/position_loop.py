"""Write two SYNTHETIC records of a drive held by a PID position loop, its amplifier command
logged (tests/recordgen.py: position_loop_records, POSITION_LOOP_TRUTH), as loop1.csv and
loop2.csv in OUT_DIR: the README's example of `gimbal diagnose --segments`.

    .venv/bin/python scripts/position_loop.py OUT_DIR      (after scripts/build)
"""

import argparse
import pathlib
import sys

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / "tests"))
import recordgen  # noqa: E402


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out", type=pathlib.Path)
    parser.add_argument("--plant", default="build/fmus/GimbalAzimuthPlant.fmu")
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    for path in recordgen.position_loop_records(args.plant, args.out):
        print(f"wrote {path}")


if __name__ == "__main__":
    main()
