#!/bin/sh
# validate.sh REQUEST.json: POST /v1/validate ("-" reads stdin).  Prints the
# normalised request (every default filled in) or the 400 problem document
# naming each bad field by JSON pointer.
# shellcheck source=clients/curl/common.sh
. "$(dirname "$0")/common.sh"
[ $# -eq 1 ] || usage "REQUEST.json|-"
rotord_curl POST /v1/validate -H 'Content-Type: application/json' --data-binary "@$1" -w '\n'
