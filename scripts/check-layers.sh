#!/usr/bin/env bash
# The layers point one way (ARCHITECTURE.md): prsviz-core has no GPU, GUI, CLI or plotting crate
# among its dependencies, prsviz-render none of the window's or the CLI's, the Python package
# nothing of the app; the workspace holds one copy of wgpu; and no library crate names the app.
# Fails naming the crate that crept in and the path by which it came.
set -euo pipefail
cd "$(dirname "$0")/.."

status=0
# deny PACKAGE CRATE...: none of CRATE may be in PACKAGE's normal or build dependencies.
deny() {
    local package="$1"
    shift
    local tree
    tree="$(cargo tree --locked -p "$package" -e normal,build --prefix none --format '{p}' \
        | sed 's/ (.*//' | sort -u)"
    for crate in "$@"; do
        if grep -qx "$crate v[0-9.]*.*" <<<"$tree"; then
            echo "error: $package depends on $crate, which its layer must not:" >&2
            cargo tree --locked -p "$package" -e normal,build -i "$crate" >&2 || true
            status=1
        fi
    done
}

# deny_direct PACKAGE CRATE...: none of CRATE may be a direct dependency of PACKAGE.
deny_direct() {
    local package="$1"
    shift
    local direct
    direct="$(cargo tree --locked -p "$package" -e normal,build --depth 1 --prefix none \
        --format '{p}' | sed 's/ (.*//' | sort -u)"
    for crate in "$@"; do
        if grep -qx "$crate v[0-9.]*.*" <<<"$direct"; then
            echo "error: $package depends on $crate directly, which its layer must not" >&2
            status=1
        fi
    done
}

gui=(eframe egui egui-wgpu egui-winit egui_plot egui_tiles winit)
deny prsviz-core "${gui[@]}" wgpu image ab_glyph clap indicatif plotters ctrlc
# glam only inside parry3d-f64 (the interference check's geometry, docs/real-machine.md): the
# core's own types are nalgebra's.
deny_direct prsviz-core glam
deny prsviz-render "${gui[@]}" clap indicatif plotters ctrlc prsviz-plot prsviz
deny prsviz-plot "${gui[@]}" clap indicatif ctrlc prsviz
deny prsviz-python "${gui[@]}" clap indicatif plotters ctrlc prsviz-plot prsviz

# One wgpu: the renderer's and egui-wgpu's must be the same copy, or their types do not meet.
copies="$(cargo tree --locked --workspace -e normal --prefix none --format '{p}' \
    | sed -n 's/^wgpu \(v[0-9.]*\).*/\1/p' | sort -u)"
if [ "$(wc -l <<<"$copies")" -ne 1 ]; then
    echo "error: more than one wgpu in the workspace: $(tr '\n' ' ' <<<"$copies")" >&2
    status=1
fi

# Nothing under crates/ or python/src names the app crate (`prsviz::`), and the library crates
# do not print (they return warnings and errors to the front end).
if grep -rnE '\bprsviz::' crates python/src --include='*.rs'; then
    echo "error: a library crate or the Python layer uses the app crate (above)" >&2
    status=1
fi
if grep -rnE '\b(e?println|e?print)!' crates --include='*.rs' | grep -v '^\S*/tests\.rs:' \
    | grep -vE '^\S+:[0-9]+:\s*//'; then
    echo "error: a library crate prints (above): return the text to the front end instead" >&2
    status=1
fi
[ "$status" -eq 0 ] && echo "layers: core, render, plot and python depend on nothing above them"
exit "$status"
