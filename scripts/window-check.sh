#!/usr/bin/env bash
# Runs inside xvfb-run (see scripts/test.sh): opens the visualiser playing a trajectory, takes a
# picture of the screen, checks that the picture is not blank, and lets the window close itself.
# Usage: xvfb-run -a -s "-screen 0 1280x800x24" bash scripts/window-check.sh PATH/TO/prsviz
set -euo pipefail
bin="$1"
out="$(mktemp -d)"
"$bin" view --trajectory tilt-circle --play --exit-after 14 >"$out/log" 2>&1 &
pid=$!
sleep 10
if ! kill -0 "$pid" 2>/dev/null; then
    echo "the window exited early:"; cat "$out/log"; exit 1
fi
xwd -root -silent >"$out/screen.xwd"
convert "xwd:$out/screen.xwd" "$out/screen.png"
wait "$pid" || { echo "the window failed:"; cat "$out/log"; exit 1; }
# Not blank: the picture varies (standard deviation of grey) and has many colours.
spread="$(convert "$out/screen.png" -colorspace gray -format '%[fx:standard_deviation]' info:)"
colours="$(convert "$out/screen.png" -format '%k' info:)"
echo "window: $(tail -n 1 "$out/log"); screenshot grey spread $spread, $colours colours"
awk -v s="$spread" -v c="$colours" 'BEGIN { exit !(s > 0.05 && c > 200) }' || {
    echo "the window's screenshot looks blank"; exit 1; }
cp "$out/screen.png" "${PRSVIZ_WINDOW_SHOT:-$out/screen.png}" 2>/dev/null || true
rm -rf "$out"
# An idle window draws (next to) nothing: no trajectory, nothing moving, 6 s; the map's arrival
# and the view refined after it are all it may draw (it drew 33 frames in 9 s when the 3D view
# asked for a frame every quarter second).
idle="$("$bin" view --exit-after 6 2>&1 | tail -n 1)"
echo "idle window: $idle"
frames="${idle%% frames*}"
[ "$frames" -le 4 ] 2>/dev/null || { echo "an idle window kept drawing: $idle"; exit 1; }
