#!/usr/bin/env bash
# Runs inside xvfb-run (see scripts/test.sh): opens the visualiser playing a trajectory, takes a
# picture of the screen, checks that the picture is not blank, and lets the window close itself.
# Usage: xvfb-run -a -s "-screen 0 1280x800x24" bash scripts/window-check.sh PATH/TO/prsviz
set -euo pipefail
bin="$1"
out="$(mktemp -d)"
# A home of its own: the window remembers its settings (trajectory, design, layout) in the
# user's data folder, and a check that read yours, or wrote over them, would not be the same
# check on every machine.
home="$(mktemp -d)"
export HOME="$home" XDG_DATA_HOME="$home/.local/share" XDG_CONFIG_HOME="$home/.config"
"$bin" view --trajectory tilt-circle --play --exit-after 20 >"$out/log" 2>&1 &
pid=$!
# Not blank: the picture varies (standard deviation of grey) and has many colours. Pictures are
# taken until one is not blank (the window has drawn) or the window has gone: no fixed wait, so
# a slow start on a loaded machine is waited for, and the window's own clock ends it.
shot() {
    xwd -root -silent >"$out/screen.xwd" && convert "xwd:$out/screen.xwd" "$out/screen.png" \
        && spread="$(convert "$out/screen.png" -colorspace gray -format '%[fx:standard_deviation]' info:)" \
        && colours="$(convert "$out/screen.png" -format '%k' info:)" \
        && awk -v s="$spread" -v c="$colours" 'BEGIN { exit !(s > 0.05 && c > 200) }'
}
drawn=""
while kill -0 "$pid" 2>/dev/null; do
    if shot; then drawn=1; break; fi
    sleep 0.5
done
wait "$pid" || { echo "the window failed:"; cat "$out/log"; exit 1; }
[ -n "$drawn" ] || {
    echo "the window closed before its screenshot showed anything (grey spread ${spread:-none}," \
        "${colours:-no} colours):"; cat "$out/log"; exit 1; }
echo "window: $(tail -n 1 "$out/log"); screenshot grey spread $spread, $colours colours"
cp "$out/screen.png" "${PRSVIZ_WINDOW_SHOT:-$out/screen.png}" 2>/dev/null || true
rm -rf "$out"
# An idle window draws nothing once it has started: no trajectory, nothing moving, 15 s, and no
# frame in its last 5 s but the one that reports (it drew 33 frames in 9 s when the 3D view asked
# for a frame every quarter second). Its start-up frames (the map's arrival, the window's first
# events) take a second here, several on a loaded machine: counting from the end leaves them out
# however long they take, short of a hang.
idle="$("$bin" view --exit-after 15 2>&1 | tail -n 1)"
echo "idle window: $idle"
tail_frames="${idle##*; }"
tail_frames="${tail_frames%% frames in the last*}"
[ "$tail_frames" = 0 ] || { echo "an idle window kept drawing: $idle"; exit 1; }
rm -rf "$home"
