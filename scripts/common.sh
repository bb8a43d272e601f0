# Shared set-up for the scripts: sourced, not run. Installs what a fresh machine lacks.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
VENV="$ROOT/.venv"
PYTHON="$VENV/bin/python"
# A fresh clone builds once: incremental state would only take disk (1.3 GB of a CI run).
if [ "${CI:-}" = true ]; then export CARGO_INCREMENTAL=0; fi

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

# Headless Chromium and its WebDriver: the FMUs' documentation pages rendered to PNG, the
# diagnosis reports tested in a real browser.
ensure_chromium() {
    if ! command -v chromium >/dev/null || ! command -v chromedriver >/dev/null; then
        echo "== installing chromium and chromium-driver"
        as_root apt-get update -qq
        DEBIAN_FRONTEND=noninteractive as_root apt-get install -y -qq --no-install-recommends chromium chromium-driver >/dev/null
    fi
}

# cmake, to build the FMI standard's Reference FMUs from ../shared/reference-fmus for the
# master's conformance tests.
ensure_cmake() {
    if ! command -v cmake >/dev/null; then
        echo "== installing cmake"
        as_root apt-get update -qq
        DEBIAN_FRONTEND=noninteractive as_root apt-get install -y -qq --no-install-recommends cmake >/dev/null
    fi
}

# The win64 cross toolchain: Debian's mingw-w64 gcc (the linker, and the C headers fmi-sys's
# bindgen needs) and Rust's x86_64-pc-windows-gnu target; Wine to run the win64 test master.
WIN64_TARGET=x86_64-pc-windows-gnu
ensure_win64_tools() {
    local missing=()
    dpkg -s gcc-mingw-w64-x86-64 >/dev/null 2>&1 || missing+=(gcc-mingw-w64-x86-64)
    dpkg -s wine64 >/dev/null 2>&1 || missing+=(wine64)
    if [ ${#missing[@]} -gt 0 ]; then
        echo "== installing ${missing[*]}"
        as_root apt-get update -qq
        DEBIAN_FRONTEND=noninteractive as_root apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
    fi
    rustup target list --installed | grep -qx "$WIN64_TARGET" || rustup target add "$WIN64_TARGET"
}

# Why win64 cannot be built here, or nothing when it can.
win64_missing() {
    command -v x86_64-w64-mingw32-gcc >/dev/null || { echo "no x86_64-w64-mingw32-gcc (Debian: gcc-mingw-w64-x86-64)"; return; }
    command -v rustup >/dev/null && rustup target list --installed | grep -qx "$WIN64_TARGET" \
        || echo "no Rust target $WIN64_TARGET (rustup target add $WIN64_TARGET)"
}

# Build the release binaries (the gimbal command line, the FMU cdylibs, the master's fmi-run) and package
# build/fmus/GimbalAzimuthPlant.fmu and GimbalRateController.fmu, for linux64 and, where the
# cross toolchain is present, win64 too.
build_fmus() {
    echo "== building the FMUs and the gimbal command line"
    cargo build --release --quiet -p plant-fmu -p controller-fmu -p plant-fmu-tool -p controller-fmu-tool -p gimbal-cli
    cargo build --release --quiet -p fmi-master --bin fmi-run
    local plant=(--library target/release/libgimbal_azimuth_plant.so)
    local controller=(--library target/release/libgimbal_rate_controller.so)
    local missing
    missing="$(win64_missing)"
    if [ -z "$missing" ]; then
        echo "== building the FMUs for win64 ($WIN64_TARGET)"
        local mingw_include
        mingw_include="$(dirname "$(x86_64-w64-mingw32-gcc -print-libgcc-file-name)")/include"
        BINDGEN_EXTRA_CLANG_ARGS_x86_64_pc_windows_gnu="-I$mingw_include -I/usr/x86_64-w64-mingw32/include" \
            cargo build --release --quiet --target "$WIN64_TARGET" -p plant-fmu -p controller-fmu
        plant+=(--library "win64=target/$WIN64_TARGET/release/gimbal_azimuth_plant.dll")
        controller+=(--library "win64=target/$WIN64_TARGET/release/gimbal_rate_controller.dll")
    else
        echo "== win64 SKIPPED: $missing; the FMUs hold linux64 only"
    fi
    ./target/release/plant-fmu-tool package "${plant[@]}" --out build/fmus
    ./target/release/controller-fmu-tool package "${controller[@]}" --out build/fmus
}

# The gimbal_fmi Python package (maturin, PyO3) installed into .venv, carrying the FMUs of
# build/fmus (so a wheel installed on a cluster's workers needs nothing else). Run after
# build_fmus.
build_python_package() {
    echo "== building and installing the gimbal_fmi Python package (maturin)"
    mkdir -p python/gimbal_fmi/fmus
    cp build/fmus/GimbalAzimuthPlant.fmu build/fmus/GimbalRateController.fmu python/gimbal_fmi/fmus/
    PATH="$VENV/bin:$PATH" "$PYTHON" -m pip install -q --disable-pip-version-check --no-build-isolation \
        --no-deps --force-reinstall ./python
}
