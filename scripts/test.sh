#!/usr/bin/env bash
# Installs what the test suite needs and is missing, then runs all of it:
# formatting, clippy with -D warnings, and every test (unit, integration, CLI).
# Usage: scripts/test.sh            (from anywhere; CI calls it through .ci/run)
set -euo pipefail
cd "$(dirname "$0")/.."

have() { command -v "$1" >/dev/null 2>&1; }

apt_install() {
    local sudo=""
    [ "$(id -u)" -eq 0 ] || sudo="sudo"
    if [ -z "${APT_UPDATED:-}" ]; then
        $sudo apt-get update -qq
        APT_UPDATED=1
    fi
    DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "$@"
}

# A C toolchain links the Rust binaries; cargo itself comes with the machine image (or Debian).
have cc || apt_install build-essential
have cargo || apt_install cargo
if ! cargo fmt --version >/dev/null 2>&1 && have rustup; then rustup component add rustfmt; fi
if ! cargo clippy --version >/dev/null 2>&1 && have rustup; then rustup component add clippy; fi

echo "== cargo fmt --check"
cargo fmt --all -- --check
echo "== cargo clippy -D warnings"
cargo clippy --all-targets --locked -- -D warnings
echo "== cargo test"
cargo test --locked
