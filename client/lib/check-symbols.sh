#!/bin/sh
# check-symbols.sh SO: the shared client library exports its API (rt_client_*)
# and nothing else: every defined dynamic symbol must start with rt_client_,
# and the ones retime.h declares must all be there. Exit 1 otherwise.
set -u
so=${1:?usage: check-symbols.sh LIB.so}
hdr=$(dirname "$0")/retime.h
[ -r "$so" ] || { echo "check-symbols: no $so" >&2; exit 1; }
defined=$(nm -D --defined-only "$so" | awk '{ print $3 }' | sort -u)
[ -n "$defined" ] || { echo "check-symbols: $so exports nothing" >&2; exit 1; }
bad=$(printf '%s\n' "$defined" | grep -v '^rt_client_')
if [ -n "$bad" ]; then
	echo "check-symbols: $so exports symbols outside rt_client_*:" >&2
	printf '  %s\n' $bad >&2
	exit 1
fi
# Every function retime.h declares with RT_CLIENT_API is exported.
want=$(sed -n 's/.*RT_CLIENT_API[^(]*[ *]\(rt_client_[a-z_]*\)(.*/\1/p' "$hdr" | sort -u)
missing=$(printf '%s\n' "$want" | grep -vxF "$defined")
if [ -n "$missing" ]; then
	echo "check-symbols: retime.h declares but $so lacks:" >&2
	printf '  %s\n' $missing >&2
	exit 1
fi
echo "check-symbols: $(printf '%s\n' "$defined" | wc -l) symbols, all rt_client_*"
