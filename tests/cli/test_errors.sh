#!/bin/sh
# test_errors.sh: bad input files exit 1 with "retimectl: FILE:LINE: ..." (or
# FILE: $.json.path / FILE:LINE:COL for JSON), usage errors exit 2 with a
# pointer to the help, and help, version and every --param name work.
. "$(dirname "$0")/lib.sh"

s=bouncing_ball_retiming
REF="$PAIRS/$s/ref.csv"
NEW="$PAIRS/$s/new.csv"
CUR="$PAIRS/$s/curves.json"

# ---- signal files ----
printf 't,s\n0,1\n0.1,abc\n' >"$TMP/nonnum.csv"
printf 't,s\n0,1\n0.2,2\n0.1,3\n' >"$TMP/unsorted.csv"
printf 't,s\n0,1\n0.1,2\n0.1,3\n' >"$TMP/dup.csv"
printf 't,s\n0,1\n0.1,nan\n' >"$TMP/nan.csv"
printf 't,s\n0,1\n0.1,2,3\n' >"$TMP/ragged.csv"
printf 't,v\n0,1\n0.1,2\n' >"$TMP/nocol.csv"
printf '# only a comment\n' >"$TMP/comments.csv"
printf 't,s\n0,1\n' >"$TMP/one.csv"
printf 't,s\n' >"$TMP/header.csv"
: >"$TMP/empty.csv"

expect 1 "$CTL" correspond "$TMP/nonnum.csv" "$NEW"
expect_err "retimectl: $TMP/nonnum.csv:3: column 's': expected a number, found 'abc'"
expect 1 "$CTL" correspond "$REF" "$TMP/unsorted.csv"
expect_err "retimectl: $TMP/unsorted.csv:4: time 0.1 is before 0.2 on line 3"
expect 1 "$CTL" correspond "$TMP/dup.csv" "$NEW"
expect_err "retimectl: $TMP/dup.csv:4: time 0.1 repeats line 3's"
expect 1 "$CTL" correspond "$TMP/nan.csv" "$NEW"
expect_err "retimectl: $TMP/nan.csv:3: column 's': 'nan' is NaN"
expect 1 "$CTL" correspond "$TMP/ragged.csv" "$NEW"
expect_err "retimectl: $TMP/ragged.csv:3: 3 fields, expected 2"
expect 1 "$CTL" correspond "$TMP/nocol.csv" "$NEW"
expect_err "retimectl: $TMP/nocol.csv:1: no value column 's'"
expect_err "found columns 't', 'v'"
expect 1 "$CTL" correspond "$TMP/comments.csv" "$NEW"
expect_err "retimectl: $TMP/comments.csv:1: only comments"
expect 1 "$CTL" correspond "$TMP/one.csv" "$NEW"
expect_err "retimectl: $TMP/one.csv:2: only one sample"
expect 1 "$CTL" correspond "$TMP/header.csv" "$NEW"
expect_err "retimectl: $TMP/header.csv:1: no data rows"
expect 1 "$CTL" correspond "$TMP/empty.csv" "$NEW"
expect_err "retimectl: $TMP/empty.csv:1: empty file"
expect 1 "$CTL" correspond "$TMP/missing.csv" "$NEW"
expect_err "retimectl: $TMP/missing.csv: cannot open"
expect 1 "$CTL" correspond "$REF" "$NEW" --column vy
expect_err "retimectl: $REF:2: no value column 'vy'"

# ---- curves files ----
printf '{"fps": 24,\n "curves": [{"name": "a",\n  "keys": [{"t": 1, "v": NaN}]}]}\n' >"$TMP/nan.json"
printf '{"fps": 24, "curves": [{"name": "a", "keys": [{"t": 2, "v": 0}, {"t": 1, "v": 0}]}]}\n' >"$TMP/order.json"
printf '{"fps": 24, "curves": [{"name": "a", "keys": []}]}\n' >"$TMP/nokeys.json"
printf '{"fps": 24, "curves": [{"name": "a", "keys": [{"t": "1", "v": 0}]}]}\n' >"$TMP/type.json"
printf '{"fps": 24, "curves": [{"name": "a", "keys": [{"t": 1}]}]}\n' >"$TMP/missing.json"
printf '{"fps": 24, "curves": [\n' >"$TMP/trunc.json"

run_retime() {
	expect 1 "$CTL" retime --ref "$REF" --new "$NEW" --curves "$1" -o "$TMP/never.json"
	[ ! -e "$TMP/never.json" ] || fail "output written despite an error"
}
run_retime "$TMP/nan.json"
expect_err "retimectl: $TMP/nan.json:3:"
expect_err "NaN"
run_retime "$TMP/order.json"
expect_err "retimectl: $TMP/order.json: \$.curves[0].keys[1].t: 1 is not after keys[0].t = 2"
run_retime "$TMP/nokeys.json"
expect_err "retimectl: $TMP/nokeys.json: \$.curves[0].keys: empty"
run_retime "$TMP/type.json"
expect_err "retimectl: $TMP/type.json: \$.curves[0].keys[0].t: expected a number, found a string"
run_retime "$TMP/missing.json"
expect_err "retimectl: $TMP/missing.json: \$.curves[0].keys[0].v: missing"
run_retime "$TMP/trunc.json"
expect_err "retimectl: $TMP/trunc.json:"
expect 1 "$CTL" retime --ref "$REF" --new "$NEW" --curves "$CUR" -o "$TMP/x.json" \
	--channels nothing
expect_err "retimectl: $CUR: no curve is called 'nothing'; the curves are 'Ball: location Z'"
expect 1 "$CTL" retime --ref "$REF" --new "$NEW" --curves "$CUR" \
	-o "$TMP/no/such/dir/out.json"
expect_err "retimectl: $TMP/no/such/dir/out.json: cannot create"

# ---- usage ----
expect 2 "$CTL"
expect_err "Try 'retimectl help'"
expect 2 "$CTL" frobnicate
expect_err "unknown command 'frobnicate'"
expect 2 "$CTL" correspond "$REF"
expect_err "retimectl correspond: expected two signal files"
expect 2 "$CTL" correspond "$REF" "$NEW" "$NEW"
expect_err "unexpected argument"
expect 2 "$CTL" correspond "$REF" "$NEW" --bogus
expect_err "retimectl correspond: unknown option '--bogus'"
expect_err "Try 'retimectl help correspond'"
expect 2 "$CTL" correspond "$REF" "$NEW" --curves "$CUR"
expect_err "unknown option '--curves'"
expect 2 "$CTL" correspond "$REF" "$NEW" --rate abc
expect_err "--rate: 'abc' is not valid"
expect 2 "$CTL" correspond "$REF" "$NEW" --rate 0
expect_err "expected a finite number > 0"
expect 2 "$CTL" correspond "$REF" "$NEW" --rate
expect_err "option '--rate' needs a value"
expect 2 "$CTL" correspond "$REF" "$NEW" --json=yes
expect_err "option '--json' takes no value"
expect 2 "$CTL" correspond "$REF" "$NEW" --param nope=1
expect_err "unknown parameter 'nope'"
expect 2 "$CTL" correspond "$REF" "$NEW" --param delta_e_min=abc
expect_err "delta_e_min: 'abc' is not valid"
expect 2 "$CTL" correspond "$REF" "$NEW" --param delta_e_min
expect_err "expected NAME=VALUE"
expect 2 "$CTL" retime --ref "$REF" --new "$NEW" --curves "$CUR"
expect_err "expected an output file"
expect 2 "$CTL" retime --ref "$REF" --new "$NEW" -o "$TMP/x.json"
expect_err "expected the curves"
expect 2 "$CTL" retime --ref "$REF" --new "$NEW" --curves "$CUR" -o "$TMP/x.json" \
	--regularization -1
expect_err "--regularization: '-1' is not valid"
expect 2 "$CTL" retime --ref "$REF" --new "$NEW" --curves "$CUR" -o "$TMP/x.json" \
	--ref-frame-at-t0 x
expect 2 "$CTL" plot "$REF" "$NEW" -o "$TMP/x.jpg"
expect_err "expected a .png or .svg file name"
expect 2 "$CTL" help nothing

# ---- help, version, every parameter ----
expect 0 "$CTL" --help
expect_out "correspond"
expect_out "retime"
expect_out "plot"
expect 0 "$CTL" --version
expect_out "retimectl "
for c in correspond retime plot; do
	expect 0 "$CTL" help "$c"
	expect_out "Usage: retimectl $c"
	expect 0 "$CTL" "$c" --help
	expect_out "Usage: retimectl $c"
done
expect 0 "$CTL" help params
cp "$TMP/out" "$TMP/params.txt"
n=0
for kv in delta_e_min=2 area_max_pct=0.1 area_use_neighbours=1 suppress_s=0.25 \
	local_max_rel_eps=1e-9 square_weight=0.5 square_gate=2 fix_counts=1 bar_cost=7 bar_rel=0.6 bar_cost_min=5 \
	bar_window_cells=10 \
	max_rounds=3 blend_samples=4 full_max_cells=16777216 band_radius=96 \
	coarse_factor=0 regularization=1 w_aligned=1 w_broken=0.2 \
	w_neighbour=0.2 handle_mode=keep_angle snap_max_frames=inf \
	warp_anchors=0 amplitude=0 amplitude_window=3 gain_min=0.25 gain_max=4 \
	smooth_strict=0 ends_unit_scale=0 no_overshoot=1 authors_compat=0 \
	local_weight=0 local_window_s=0.25 \
	local_snr_off=6 local_snr_full=12 \
	instant_radius_s=0.1 instant_subsample=1 instant_de_rel=1 hypotheses=1 hyp_cand_rel=0.12 \
	hyp_noise_sigmas=3 hyp_report_rel=0.3 hyp_report_sigmas=5 hyp_partner_rel=0.3 \
	hyp_partner_sigmas=2.5 hyp_skip=1 \
	hyp_end_factor=0.85 hyp_tempo_w=3 hyp_tempo_clip=2 hyp_sign=0 \
	hyp_amp_w=0.5 hyp_amp_clip=8 hyp_trust_de=8 hyp_sure_sigmas=4 \
	peak_gate_sigmas=2.5 rescue_sigmas=3 rescue_delta_e=0.35 \
	rescue_snr_max=20 guide_radius_s=0.05; do
	grep -q "^  ${kv%%=*} " "$TMP/params.txt" || fail "help params lacks ${kv%%=*}"
	expect 0 "$CTL" correspond "$REF" "$NEW" --json --param "$kv"
	n=$((n + 1))
done
[ "$(grep -c '^  [a-z_]* *\(real\|count\|switch\|mode\) ' "$TMP/params.txt")" -eq "$n" ] ||
	fail "help params lists other than the $n parameters"
exit 0
