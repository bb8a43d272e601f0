# Shared set-up for the scripts: sourced, not run. Installs what a fresh machine lacks.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
VENV="$ROOT/.venv"
PYTHON="$VENV/bin/python"

as_root() {
    if [ "$(id -u)" = 0 ]; then "$@"; else sudo "$@"; fi
}

# bindgen (through fmi-sys) needs libclang; the plots of `gimbal` need a TrueType font.
ensure_libclang() {
    local missing=()
    dpkg -s libclang-dev >/dev/null 2>&1 || missing+=(libclang-dev)
    dpkg -s fonts-dejavu-core >/dev/null 2>&1 || missing+=(fonts-dejavu-core)
    if [ ${#missing[@]} -gt 0 ]; then
        echo "== installing ${missing[*]}"
        as_root apt-get update -qq
        DEBIAN_FRONTEND=noninteractive as_root apt-get install -y -qq "${missing[@]}" >/dev/null
    fi
}

# A virtual environment with the pinned requirements; rebuilt when they change.
ensure_venv() {
    local stamp="$VENV/.requirements"
    if [ ! -x "$PYTHON" ] || ! cmp -s tests/requirements.txt "$stamp"; then
        echo "== creating the Python environment (.venv)"
        rm -rf "$VENV"
        python3 -m venv "$VENV"
        "$PYTHON" -m pip install -q --disable-pip-version-check -r tests/requirements.txt
        cp tests/requirements.txt "$stamp"
    fi
}

# Build the release binaries (the gimbal command line, the FMU cdylibs) and package
# build/fmus/GimbalAzimuthPlant.fmu and GimbalRateController.fmu.
build_fmus() {
    echo "== building the FMUs and the gimbal command line"
    cargo build --release --quiet -p plant-fmu -p controller-fmu -p plant-fmu-tool -p controller-fmu-tool -p gimbal
    ./target/release/plant-fmu-tool package \
        --library target/release/libgimbal_azimuth_plant.so --out build/fmus
    ./target/release/controller-fmu-tool package \
        --library target/release/libgimbal_rate_controller.so --out build/fmus
}
