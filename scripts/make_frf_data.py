"""Make the embedded "measured" frequency response data/measured_frf.csv: SYNTHETIC.

The thesis's swept-sine records are not public (MODEL.md section 6). This script computes a
higher-fidelity truth model than the baseline plant, independently of the Rust code, and adds
measurement noise:
  * the physics-based drive at the thesis's values (u_cmd -> omega_meas, 60 Hz encoder filter),
  * the thesis's pseudo dynamics (eq. 2.1): anti-resonance 8 Hz, zeta 0.4; resonance 60 Hz,
    zeta 0.25, normalised to unit DC gain as a two-mass drive,
  * a sharp structural mode at 90 Hz, zeta 0.03 (the ring of thesis Fig. 3.4),
  * noise: 0.15 dB and 1 deg (1 sigma), with a coherence column that drops where the response is weak.
With --beyond it makes data/beyond_vocabulary_frf.csv instead: the same gimbal measured through a
rate sensor with a notch filter at 25 Hz (zeros at damping 0.02, poles at 0.3), its drive losing
energy to eddy currents, modelled as a half-order lag 1/sqrt(1 + s/w) cornering at 0.4 Hz. No
effect of the diagnosis's vocabulary is a half-order lag: the example of what it says of data it
cannot explain.
The truth stays in this script; the diagnosis sees only the CSV.
"""

import argparse
import pathlib

import numpy as np

P = dict(ka=28 / 1.5, kt=0.31424, kb=0.31424, r=5.1, n=1.0, j=0.644,
         fv=0.25 * 0.31424 * 28 / 5.1, wc=2 * np.pi * 60, zc=np.sqrt(0.5))


def pair(s, fz, zz, fp, zp):
    wz, wp = 2 * np.pi * fz, 2 * np.pi * fp
    return (wp / wz) ** 2 * (s**2 + 2 * zz * wz * s + wz**2) / (s**2 + 2 * zp * wp * s + wp**2)


def truth(f):
    s = 2j * np.pi * f
    h = pair(s, 8.0, 0.4, 60.0, 0.25)
    rate = P["n"] * h * P["kt"] * P["ka"] / (P["r"] * (P["j"] * s + P["fv"]) + P["n"] ** 2 * h * P["kt"] * P["kb"])
    encoder = P["wc"] ** 2 / (s**2 + 2 * P["zc"] * P["wc"] * s + P["wc"] ** 2)
    wm = 2 * np.pi * 90.0
    mode = wm**2 / (s**2 + 2 * 0.03 * wm * s + wm**2)
    return rate * encoder * mode


def beyond(f):
    """The factor of the effects outside the vocabulary (--beyond)."""
    s, wn, wc = 2j * np.pi * f, 2 * np.pi * 25.0, 2 * np.pi * 0.4
    notch = (s**2 + 2 * 0.02 * wn * s + wn**2) / (s**2 + 2 * 0.3 * wn * s + wn**2)
    return notch / np.sqrt(1 + s / wc)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--beyond", action="store_true", help="add effects outside the vocabulary")
    parser.add_argument("--out", type=pathlib.Path)
    parser.add_argument("--seed", type=int)
    args = parser.parse_args()
    out_path = args.out or pathlib.Path("data/beyond_vocabulary_frf.csv" if args.beyond else "data/measured_frf.csv")
    seed = args.seed if args.seed is not None else (2011 if args.beyond else 2010)
    rng = np.random.default_rng(seed)
    f = np.logspace(np.log10(0.5), np.log10(150.0), 200)
    h = truth(f) * (beyond(f) if args.beyond else 1.0)
    mag = 20 * np.log10(np.abs(h)) + rng.normal(0, 0.15, f.size)
    phase = np.degrees(np.unwrap(np.angle(h))) + rng.normal(0, 1.0, f.size)
    coherence = np.clip(0.995 - 0.02 * (f / 150.0), 0.0, 1.0)
    out_path.parent.mkdir(parents=True, exist_ok=True)
    with open(out_path, "w") as out:
        flag = " --beyond" if args.beyond else ""
        out.write(f"# SYNTHETIC measured frequency response, made by scripts/make_frf_data.py{flag} "
                  f"(seed {seed}); not thesis data\n")
        out.write("# input: u_cmd\n# output: omega_meas\nfreq_hz,mag_db,phase_deg,coherence\n")
        for row in zip(f, mag, phase, coherence):
            out.write(",".join(repr(float(v)) for v in row) + "\n")
    print(f"wrote {out_path}")


if __name__ == "__main__":
    main()
