#!/bin/sh
# check-deps.sh: includes only point down the layers (DEVELOPERS.md).
# Each folder lists the project folders it may include from.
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
			[ "$top" = "$inc" ] && continue	# same-folder include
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
exit $bad
