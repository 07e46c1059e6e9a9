#!/bin/sh
# demo.sh: the embedded default. Matches the impulses of a bundled reference
# and new take, retimes the bundled bouncing-ball animation, prints the
# matched impulses and where the keys moved, and writes the plot.
# Env: RT_BUILD (build dir).
set -eu
build=${RT_BUILD:-build}
fx=fixtures/bouncing_ball_retiming
out=${RT_DEMO_OUT:-$build/demo}
mkdir -p "$out"

echo "== matched impulses (retimectl correspond)"
"$build/retimectl" correspond "$fx/ref.csv" "$fx/new.csv"
echo
echo "== retimed animation (retimectl retime)"
"$build/retimectl" retime --ref "$fx/ref.csv" --new "$fx/new.csv" \
	--curves "$fx/curves.json" --ref-frame-at-t0 3 --new-frame-at-t0 3 \
	-o "$out/retimed.json"
"$build/retimectl" plot "$fx/ref.csv" "$fx/new.csv" \
	--curves "$fx/curves.json" --ref-frame-at-t0 3 --new-frame-at-t0 3 \
	-o "$out/plot.png"
echo
echo "wrote $out/retimed.json and $out/plot.png"
