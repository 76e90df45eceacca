# shellcheck shell=sh
# Sourced by the scripts here.  ROTORD_URL (default http://127.0.0.1:8080)
# is the daemon, ROTORD_TOKEN (optional) the bearer token.  The token goes
# to curl through a temporary header file, not the command line (where
# `ps` would show it).
ROTORD_URL=${ROTORD_URL:-http://127.0.0.1:8080}
ROTORD_URL=${ROTORD_URL%/}

# rotord_curl METHOD PATH [CURL ARGS...]: one call; prints the body (a
# problem document on errors) and fails (exit 22) on an HTTP error status.
rotord_curl() {
  _method=$1 _path=$2
  shift 2
  if [ -n "${ROTORD_TOKEN:-}" ]; then
    _hdr=$(mktemp)
    trap 'rm -f "$_hdr"' EXIT
    printf 'Authorization: Bearer %s\n' "$ROTORD_TOKEN" > "$_hdr"
    set -- -H "@$_hdr" "$@"
  fi
  curl -sS --fail-with-body -X "$_method" "$@" "$ROTORD_URL$_path"
}

usage() {
  echo "usage: $0 $1" >&2
  exit 2
}
