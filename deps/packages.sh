#!/bin/sh
# Print the packages of deps/packages.txt that serve any of the given roles.
#   deps/packages.sh build test      -> all packages for building and testing
#   deps/packages.sh --missing build -> only those not installed yet
set -eu
dir=$(dirname "$0")
missing=0
if [ "${1:-}" = "--missing" ]; then missing=1; shift; fi
[ $# -gt 0 ] || { echo "usage: $0 [--missing] ROLE..." >&2; exit 2; }
pkgs=$(awk -v roles="$*" '
  BEGIN { n = split(roles, want, " ") }
  /^[[:space:]]*(#|$)/ { next }
  { for (i = 2; i <= NF; i++) for (j = 1; j <= n; j++) if ($i == want[j]) { print $1; next } }
' "$dir/packages.txt")
if [ $missing -eq 0 ]; then echo $pkgs; exit 0; fi
out=""
for p in $pkgs; do
  s=$(dpkg-query -W -f='${Status}' "$p" 2>/dev/null || true)
  case "$s" in *"install ok installed"*) ;; *) out="$out $p" ;; esac
done
echo $out
