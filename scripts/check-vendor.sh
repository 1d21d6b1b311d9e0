#!/usr/bin/env bash
# Checks that vendor/egui-wgpu is exactly the published egui-wgpu 0.37.0 with
# vendor/egui-wgpu.patch applied (vendor/README.md): cargo fetches the release into its cache,
# the script unpacks it, applies the patch and compares the two trees file by file.
# Usage: scripts/check-vendor.sh   (scripts/test.sh runs it)
set -euo pipefail
cd "$(dirname "$0")/.."
VERSION=0.37.0
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT

mkdir -p "$work/probe/src"
cat > "$work/probe/Cargo.toml" <<TOML
[package]
name = "vendor-probe"
version = "0.0.0"
edition = "2021"
publish = false

[dependencies]
egui-wgpu = { version = "=$VERSION", default-features = false }
TOML
echo 'fn main() {}' > "$work/probe/src/main.rs"
# Not this repository's workspace or [patch]: the published release itself.
(cd "$work/probe" && cargo fetch --quiet)

cargo_home="${CARGO_HOME:-$HOME/.cargo}"
crate="$(ls "$cargo_home"/registry/cache/*/egui-wgpu-$VERSION.crate 2>/dev/null | head -n 1)"
if [ -z "$crate" ]; then
    echo "check-vendor: egui-wgpu-$VERSION.crate is not in $cargo_home/registry/cache" >&2
    exit 1
fi
tar -xzf "$crate" -C "$work"
release="$work/egui-wgpu-$VERSION"
rm -f "$release/.cargo-ok" "$release/Cargo.lock"
patch --quiet -p1 -d "$release" < vendor/egui-wgpu.patch
if ! diff -r "$release" vendor/egui-wgpu; then
    echo "check-vendor: vendor/egui-wgpu differs from egui-wgpu $VERSION + vendor/egui-wgpu.patch" >&2
    exit 1
fi
echo "vendor/egui-wgpu is egui-wgpu $VERSION + vendor/egui-wgpu.patch"

# vendor/three: files of the npm package three 0.170.0 (tarball sha256 4a608a35…, vendor/README.md),
# checked by their own sums here (no network needed); renew them with the steps in the README.
(cd vendor/three && sha256sum --quiet -c SHA256SUMS) || {
    echo "check-vendor: vendor/three differs from three 0.170.0's files (vendor/three/SHA256SUMS)" >&2
    exit 1
}
