#!/bin/sh
# cancel.sh ID: DELETE /v1/jobs/ID (cancel a queued or running job, or
# forget a finished one).  Prints the job, status "dismissed".
# shellcheck source=clients/curl/common.sh
. "$(dirname "$0")/common.sh"
[ $# -eq 1 ] || usage "ID"
rotord_curl DELETE "/v1/jobs/$1" -w '\n'
