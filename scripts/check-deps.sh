#!/bin/sh
# check-deps.sh: includes only point down the layers (DEVELOPERS.md).
# Each folder lists the project folders it may include from; every project
# header is named by its folder ("core/dtw.h"), its own folder's too.
#   sh scripts/check-deps.sh [DAEMON_OBJECT...]
# With the daemon's objects (build/obj/daemon/*.o), the calls inside
# daemon/ are checked too (the "Daemon files" table of DEVELOPERS.md), read
# from the objects' symbols (nm), so that comments and macros cannot hide
# or fake a call: only main.c uses loop.c, nothing uses main.c, and only
# dispatch.c reaches the method files (methods_*.c, import.c).
set -u
allowed() {
	case "$1" in
	base) echo "base" ;;
	core) echo "base core" ;;
	formats) echo "base core formats" ;;
	vision) echo "base vision" ;;
	analysis) echo "base core vision analysis" ;;
	capture) echo "base core vision analysis capture" ;;
	protocol) echo "base core formats protocol" ;;
	daemon) echo "base core formats vision analysis capture protocol daemon" ;;
	client/lib) echo "base protocol client" ;;
	client) echo "base core formats vision analysis capture protocol client" ;;
	*) echo "*" ;;
	esac
}
bad=0
for dir in base core formats vision analysis capture protocol daemon client; do
	[ -d "$dir" ] || continue
	for f in $(find "$dir" -name '*.[ch]' -o -name '*.cpp'); do
		# the C client library is thinner than the rest of client/
		case "$f" in
		client/lib/*) ok=$(allowed client/lib) ;;
		*) ok=$(allowed "$dir") ;;
		esac
		grep -n '^#include "' "$f" | while IFS= read -r line; do
			inc=$(printf '%s' "$line" | sed 's/.*#include "\([^"]*\)".*/\1/')
			top=${inc%%/*}
			if [ "$top" = "$inc" ]; then
				echo "check-deps: $f:${line%%:*}: include '$inc' by its folder"
				continue
			fi
			case " $ok " in
			*" $top "*) ;;
			*) echo "check-deps: $f:${line%%:*}: '$dir' may not include '$inc'" ;;
			esac
		done
	done
done >"${TMPDIR:-/tmp}/rt-check-deps.$$"
if [ -s "${TMPDIR:-/tmp}/rt-check-deps.$$" ]; then
	cat "${TMPDIR:-/tmp}/rt-check-deps.$$" >&2
	bad=1
else
	echo "check-deps: layering ok"
fi
rm -f "${TMPDIR:-/tmp}/rt-check-deps.$$"

# tier FILE: who may use FILE's symbols ("*": any daemon file).
tier() {
	case "$1" in
	main) echo "" ;;
	loop) echo "main" ;;
	methods_*|import) echo "dispatch" ;;
	*) echo "*" ;;
	esac
}
if [ $# -ge 1 ]; then
	tmp=${TMPDIR:-/tmp}/rt-check-calls.$$
	for o in "$@"; do
		[ -e "$o" ] || { echo "check-deps: $o: no such object" >&2; exit 1; }
		f=$(basename "$o" .o)
		nm --defined-only -g "$o" | awk -v f="$f" 'NF == 3 { print "D", $3, f }'
		nm -u "$o" | awk -v f="$f" '{ print "U", $NF, f }'
	done >"$tmp"
	# Each use of another daemon file's symbol: "user owner symbol".
	awk 'NR == FNR { if ($1 == "D") owner[$2] = $3; next }
	     $1 == "U" && ($2 in owner) && owner[$2] != $3 { print $3, owner[$2], $2 }' \
		"$tmp" "$tmp" | sort -u | while read -r user owner sym; do
		ok=$(tier "$owner")
		case " $ok " in
		*" * "*|*" $user "*) ;;
		*) echo "check-deps: daemon/$user.c uses $sym of daemon/$owner.c (allowed: ${ok:-none})" ;;
		esac
	done >"$tmp.bad"
	if [ -s "$tmp.bad" ]; then
		cat "$tmp.bad" >&2
		bad=1
	else
		echo "check-deps: daemon calls ok"
	fi
	rm -f "$tmp" "$tmp.bad"
fi
exit $bad
