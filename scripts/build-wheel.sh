#!/usr/bin/env bash
# Builds the prsviz Python wheel into target/wheels/: manylinux2014 (glibc 2.17 and later, linked
# with zig) and abi3 (CPython 3.9 and later), so one file installs in seconds on any x86-64 Linux.
#
#   scripts/build-wheel.sh          release build (what a user installs)
#   scripts/build-wheel.sh --dev    the dev profile (the test script's: quicker to build, the
#                                   code slower)
#
# Needs a Rust toolchain and python3 with venv; maturin and ziglang are installed with pip into
# target/venv (the test script's environment). Prints the wheel's path last.
set -euo pipefail
cd "$(dirname "$0")/.."
VENV=target/venv
[ -x "$VENV/bin/python" ] || python3 -m venv "$VENV"
"$VENV/bin/python" -c 'import maturin, ziglang' >/dev/null 2>&1 \
    || bash scripts/pip-install.sh "$VENV" "maturin>=1.7,<2.0" "ziglang==0.17.1"
profile=release
[ "${1:-}" = "--dev" ] && profile=dev
# zig links for its own target (target/x86_64-unknown-linux-gnu/), so the first build compiles
# every dependency once more, apart from the host's target/debug and target/release; later
# builds reuse that folder and compile only what changed. cargo's progress goes to stderr.
built="target/x86_64-unknown-linux-gnu/$([ "$profile" = dev ] && echo debug || echo "$profile")"
fresh="first build for zig's target: every dependency is compiled"
[ -d "$built" ] && fresh="reusing $built: only what changed is compiled"
echo "building the prsviz wheel ($profile profile, manylinux2014 through zig; $fresh)" >&2
started=$SECONDS
rm -rf target/wheels
PATH="$PWD/$VENV/bin:$PATH" "$VENV/bin/maturin" build --locked \
    --manifest-path python/Cargo.toml --profile "$profile" \
    --zig --compatibility manylinux2014 --out target/wheels >&2
took=$((SECONDS - started))
echo "built the wheel in $((took / 60)) min $((took % 60)) s" >&2
ls target/wheels/*.whl
