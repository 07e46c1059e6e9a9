#!/bin/sh
# install-deps.sh: installs the Debian 12 packages retimed builds and tests
# with, only those missing. Idempotent and quick when nothing is missing.
# Usage: scripts/install-deps.sh [--check]   (--check: list missing, exit 1)
set -eu

PKGS="
build-essential pkg-config python3
libcmocka-dev
libjansson-dev
libinih-dev libsystemd-dev systemd
systemd-container util-linux
libcairo2-dev
libopencv-dev
libturbojpeg0-dev
libusb-1.0-0-dev
libcamera-dev
v4l-utils valgrind
blender xvfb xauth
clang libclang-rt-14-dev llvm
"

missing=""
for p in $PKGS; do
	if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "ok installed"; then
		missing="$missing $p"
	fi
done

[ -z "$missing" ] && exit 0
if [ "${1:-}" = "--check" ]; then
	echo "missing:$missing"
	exit 1
fi

SUDO=""
[ "$(id -u)" -ne 0 ] && SUDO="sudo"
echo "install-deps: installing$missing" >&2
export DEBIAN_FRONTEND=noninteractive
# A fresh machine has no package lists yet; refresh them once.
if ! $SUDO apt-get install -y --no-install-recommends $missing; then
	$SUDO apt-get update
	$SUDO apt-get install -y --no-install-recommends $missing
fi
