#!/bin/sh
# Install the missing Debian packages for the given roles (apt-get; sudo when
# not root). Does nothing, quickly, when everything is there already.
set -eu
dir=$(dirname "$0")
need=$("$dir/packages.sh" --missing "$@")
[ -n "$need" ] || exit 0
echo "deps: installing$need" >&2
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends $need
