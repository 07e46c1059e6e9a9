#!/bin/sh
# test_plot.sh: "retimectl plot" writes a PNG and an SVG, with and without
# curves, on real pairs.
. "$(dirname "$0")/lib.sh"

s=bouncing_ball_plus1_pretty
expect 0 "$CTL" plot "$PAIRS/$s/ref.csv" "$PAIRS/$s/new.csv" \
	--curves "$PAIRS/$s/curves.json" --ref-frame-at-t0 4 --new-frame-at-t0 4 \
	-o "$TMP/a.png"
expect_out "wrote $TMP/a.png"
[ "$(head -c 8 "$TMP/a.png" | od -An -c | tr -d ' \n')" = '211PNG\r\n032\n' ] ||
	fail "a.png is not a PNG"
s=bouncing_ball_x2
expect 0 "$CTL" plot "$PAIRS/$s/ref.csv" "$PAIRS/$s/new.csv" -o "$TMP/b.svg" \
	--title "x2" -q
grep -q '<svg' "$TMP/b.svg" || fail "b.svg is not an SVG"
exit 0
