#!/usr/bin/env bash
# Installs what the test suite needs and is missing, then runs all of it:
# formatting, clippy with -D warnings, and every test (unit, integration, CLI, rendering).
# Usage: scripts/test.sh            (from anywhere; CI calls it through .ci/run)
set -euo pipefail
cd "$(dirname "$0")/.."

have() { command -v "$1" >/dev/null 2>&1; }

APT_UPDATED=""
apt_install() {
    local sudo=""
    [ "$(id -u)" -eq 0 ] || sudo="sudo"
    if [ -z "$APT_UPDATED" ]; then
        $sudo apt-get update -qq
        APT_UPDATED=1
    fi
    DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "$@"
}

# A C toolchain links the Rust binaries; cargo itself comes with the machine image (or Debian).
have cc || apt_install build-essential
have cargo || apt_install cargo
have patch || apt_install patch
if ! cargo fmt --version >/dev/null 2>&1 && have rustup; then rustup component add rustfmt; fi
if ! cargo clippy --version >/dev/null 2>&1 && have rustup; then rustup component add clippy; fi

# Rendering without a GPU: Mesa's lavapipe (Vulkan on the CPU) and the Vulkan loader. The
# renderer tests pin the Vulkan backend so every machine rasterises the same way.
# A real window under Xvfb (xwd takes its picture, ImageMagick measures it). `render --video`
# streams to ffmpeg (its tests decode with ffmpeg and ffprobe).
missing=()
# `prsviz html`'s page is tested in Debian's Chromium, driven by its chromedriver.
for pkg in mesa-vulkan-drivers libvulkan1 xvfb xauth x11-apps imagemagick ffmpeg chromium \
    chromium-driver; do
    dpkg -s "$pkg" >/dev/null 2>&1 || missing+=("$pkg")
done
[ ${#missing[@]} -eq 0 ] || apt_install "${missing[@]}"
export WGPU_BACKEND=vulkan
# lavapipe wants a private runtime directory.
if [ -z "${XDG_RUNTIME_DIR:-}" ] || [ ! -d "$XDG_RUNTIME_DIR" ]; then
    XDG_RUNTIME_DIR="$(mktemp -d)"
    chmod 700 "$XDG_RUNTIME_DIR"
    export XDG_RUNTIME_DIR
fi

# A clean run writes about 4.4 GB under target/ (debug build, clippy, the venv and the Python
# build). With less room the linker dies of SIGBUS mid-build; say so first.
free_kb="$(df -Pk . | awk 'NR == 2 { print $4 }')"
if [ -n "$free_kb" ] && [ "$free_kb" -lt $((6 * 1024 * 1024)) ]; then
    echo "warning: $((free_kb / 1024)) MB free here; a clean test run needs about 4.4 GB in target/" >&2
fi

echo "== cargo fmt --check"
cargo fmt --all -- --check
echo "== the layers point one way (core has no GPU, GUI or CLI crate)"
bash scripts/check-layers.sh
echo "== vendor/egui-wgpu is the release plus its patch"
bash scripts/check-vendor.sh
echo "== cargo clippy -D warnings"
# The Python bindings (python/) are checked too: pyo3's build script needs python3.
have python3 || apt_install python3
cargo clippy --workspace --all-targets --locked -- -D warnings
echo "== cargo doc, warnings denied"
RUSTDOCFLAGS="-D warnings" cargo doc --workspace --no-deps --locked
echo "== a real window under Xvfb"
cargo build --locked
xvfb-run -a -s "-screen 0 1280x800x24" bash scripts/window-check.sh target/debug/prsviz

echo "== cargo test"
# Every crate's unit tests and doctests, and the app's integration tests (tests/integration);
# the Python layer is tested through Python below.
cargo test --workspace --exclude prsviz-python --locked

# MuJoCo checks prsviz's dynamics as an independent engine (tests/mujoco): the Python package
# from the registry, in a virtual environment under target/ (kept between runs, made once).
echo "== MuJoCo cross-check (pytest)"
python3 -c 'import ensurepip, venv' >/dev/null 2>&1 || apt_install python3-venv
VENV=target/venv
[ -x "$VENV/bin/python" ] || python3 -m venv "$VENV"
"$VENV/bin/python" -c 'import mujoco, numpy, pytest, mypy, dask.distributed, matplotlib, maturin, ziglang' \
    >/dev/null 2>&1 \
    || bash scripts/pip-install.sh "$VENV" "mujoco==4.0.1" numpy pytest "mypy==2.4.1" \
        "dask[distributed]==2026.11.0" "matplotlib==3.11.2" "maturin==1.16.0" "ziglang==0.17.1"
PRSVIZ_BIN=target/debug/prsviz "$VENV/bin/python" -m pytest -q tests/mujoco

# The Python package as users install it: the manylinux2014 wheel (maturin, linked by zig), built
# once in the dev profile (about 2 minutes: zig's target compiles the dependencies once more) and
# installed; then its stubs against the installed module (mypy's stubtest, run outside python/
# so that the installed package is the one imported) and its tests against the CLI, the docs'
# examples and the Dask example included.
echo "== the Python wheel (scripts/build-wheel.sh --dev), stubtest, pytest"
WHEEL=$(bash scripts/build-wheel.sh --dev | tail -n 1)
"$VENV/bin/pip" install -q --force-reinstall --no-deps "$WHEEL"
(cd target && ./venv/bin/python -m mypy.stubtest prsviz)
PRSVIZ_BIN=target/debug/prsviz "$VENV/bin/python" -m pytest -q python/tests

# The HTML page in a real browser (tests/browser): headless Chromium through chromedriver, WebGL
# on SwiftShader, the network refused; the notebook's iframe through the wheel installed above.
echo "== the HTML page in headless Chromium (pytest)"
PRSVIZ_BIN=target/debug/prsviz "$VENV/bin/python" -m pytest -q tests/browser
