#!/bin/sh
# status.sh ID [WAIT_S]: GET /v1/jobs/ID, long-polling up to WAIT_S seconds
# for a change when given.  Prints the job document.
# shellcheck source=clients/curl/common.sh
. "$(dirname "$0")/common.sh"
[ $# -ge 1 ] || usage "ID [WAIT_S]"
rotord_curl GET "/v1/jobs/$1${2:+?wait=$2}" -w '\n'
