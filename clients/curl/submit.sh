#!/bin/sh
# submit.sh REQUEST.json [CURL ARGS...]: POST /v1/jobs ("-" reads stdin).
# Prints the job document; its "id" is what the other scripts take.
# Example: ./submit.sh paper.json -H 'Idempotency-Key: run-42'
# shellcheck source=clients/curl/common.sh
. "$(dirname "$0")/common.sh"
[ $# -ge 1 ] || usage "REQUEST.json|- [CURL ARGS...]"
req=$1
shift
rotord_curl POST /v1/jobs -H 'Content-Type: application/json' --data-binary "@$req" -w '\n' "$@"
