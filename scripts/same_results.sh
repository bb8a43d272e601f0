#!/usr/bin/env bash
# Do this tree's FMUs and command line print, byte for byte, what those of commit REV print?
# Runs 24 closed-loop simulations (every law; Jacobi; compliance with inductance; a quantised
# encoder with delay; backlash with bias; every measurement extension; 0.1 ms and 5 ms steps) and
# three frequency responses with both builds and compares every CSV and every printed line.
# For changes that must leave existing results alone (a new port, a new output). By hand:
#     bash scripts/same_results.sh [REV]      (default 4061c98, before the base-motion port)
source "$(dirname "$0")/common.sh"
REV="${1:-4061c98}"
TREE="${TMPDIR:-/tmp}/gimbal-same-$REV"
OUT="$(mktemp -d)"
ensure_libclang
build_fmus
if [ ! -e "$TREE/.git" ]; then git worktree add --detach "$TREE" "$REV" >/dev/null; fi
echo "== building $REV in $TREE"
(cd "$TREE" && bash scripts/build >/dev/null)

outputs() {
    local gimbal=$1 fmus=$2 out=$3 i=0
    mkdir -p "$out"
    run() { i=$((i + 1)); "$gimbal" simulate --fmu-dir "$fmus" --duration 1.5 -o "$out/sim$i.csv" "$@" >"$out/sim$i.txt" 2>&1; }
    for law in classical pole-placement lqr; do
        run --law $law
        run --law $law --master jacobi
        run --law $law --set compliance.enabled=1 --set motor.inductance=0.006197
        run --law $law --set encoder.counts_per_rev=4096 --set extension.delay=0.0015
        run --law $law --set extension.backlash=0.002 --set current.bias=0.15
        run --law $law --set extension.mode_enabled=1 --set extension.lag_enabled=1 \
            --set extension.zero_enabled=1 --set extension.highpass_enabled=1
        run --law $law --step-size 0.0001 --step 0.3
        run --law $law --step-size 0.005 --step 2
    done
    local frf=(frf --fmu-dir "$fmus" --from-hz 1 --to-hz 100 --points 8)
    "$gimbal" "${frf[@]}" --method stepped-sine >"$out/frf1.csv" 2>/dev/null
    "$gimbal" "${frf[@]}" --method stepped-sine --set compliance.enabled=1 >"$out/frf2.csv" 2>/dev/null
    "$gimbal" "${frf[@]}" >"$out/frf3.csv" 2>/dev/null
}

outputs "$TREE/target/release/gimbal" "$TREE/build/fmus" "$OUT/baseline"
outputs "$ROOT/target/release/gimbal" "$ROOT/build/fmus" "$OUT/current"
if diff -rq "$OUT/baseline" "$OUT/current"; then
    echo "== the same: $(ls "$OUT/current" | wc -l) files byte-identical to $REV"
else
    echo "== different from $REV (files in $OUT)"
    exit 1
fi
