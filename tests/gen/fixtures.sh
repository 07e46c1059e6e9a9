#!/bin/sh
# fixtures.sh: renders the synthetic gesture clips that test_synth_video
# reads besides the committed ones (fixtures/synth/, fixtures/demo/): too
# big to commit (up to 1280x720, raw YUYV: ~210 MB), cheap to make
# (~40 s of CPU, in two parallel lanes; the 720p clips dominate).
# Usage: fixtures.sh GEN_VIDEO OUT_DIR. Each clip: OUT_DIR/NAME.rtv + .json.
set -eu
gen=$1
out=$2
mkdir -p "$out"

clip() {
	name=$1
	shift
	"$gen" "$@" -o "$out/$name.rtv" >/dev/null
}

small() {
	# one hand, random impulses of every kind, the default camera
	clip one_320_mjpeg --seed 11 --size 320x180 --seconds 8
	# the same command again: test_synth_video compares the bytes
	clip one_320_mjpeg_again --seed 11 --size 320x180 --seconds 8
	clip one_320_yuyv --seed 12 --size 320x180 --seconds 6 --format yuyv
	clip two_320_mjpeg --seed 13 --size 320x180 --seconds 8 --hands 2
	# a dim room: strong sensor noise and lamp flicker
	clip one_640_noisy --seed 14 --size 640x360 --seconds 6 --noise 5 \
		--flicker 0.05
	# two hands, each with impulses of its own and one at the same instant
	clip two_640_noisy_yuyv --seed 15 --size 640x360 --seconds 3 \
		--hands 2 --format yuyv --noise 4 --flicker 0.04 \
		--impulses "0.5:tap,1.5:open,2.4:snap" \
		--impulses-right "0.9:snap,1.5:tap,2.0:open"
	# taps as close as the generator allows (0.3-0.35 s apart)
	clip taps_close --seed 18 --size 320x180 --seconds 3 \
		--impulses "0.5:tap,0.8:tap,1.15:tap,1.45:tap,1.8:tap,2.1:tap,2.45:tap"
}

big() {
	clip one_1280_5994 --seed 16 --size 1280x720 --fps 59.94 --seconds 5
	clip two_1280_mjpeg --seed 17 --size 1280x720 --seconds 4 --hands 2 \
		--impulses "0.6:open,1.6:tap,2.6:snap,3.4:tap" \
		--impulses-right "1.0:tap,1.6:snap,2.2:open,3.4:open"
}

small &
lane=$!
big
wait "$lane"
