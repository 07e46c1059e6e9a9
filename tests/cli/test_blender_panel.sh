#!/bin/sh
# test_blender_panel.sh: the add-on's sidebar in a real Blender window
# under Xvfb (not background mode): a daemon replaying a take, two takes,
# a retimed ball; every panel must draw without a Python error, and the
# screenshot is written. RTB_SCREENSHOT=FILE keeps the picture there
# (docs/blender-panel.png is made so). The window is 1920x1080: the
# Last Retime box must show without scrolling at that size (look at it).
. "$(dirname "$0")/../blender/lib.sh"
for f in "$RT_BUILD/retimed" "$RT_BUILD/libvv4l2.so"; do
	[ -e "$f" ] || fail "no $f (make)"
done
command -v xvfb-run >/dev/null 2>&1 || fail "no xvfb-run (apt-get install xvfb)"
fx="$TMP/fixtures"
gen_pairs "$fx"
out=${RTB_SCREENSHOT:-$TMP/blender-panel.png}
BLENDER_XVFB=1920x1080x24 \
	BLENDER_ARGS="--enable-event-simulate --window-geometry 0 0 1920 1080" \
	run_blender blender_panel tests/blender/screenshot.py --fixtures "$fx" --out "$out"
if grep -n "Traceback\|Error: Python\|^Error" "$TMP/blender_panel.log"; then
	fail "Python errors while drawing the panels (above)"
fi
[ -s "$out" ] || fail "no screenshot at $out"
echo "screenshot: $out"
