#!/bin/sh
# events.sh ID: GET /v1/jobs/ID/events, the job's progress as Server-Sent
# Events ("event: progress" ... "event: end"), printed as they arrive.
# shellcheck source=clients/curl/common.sh
. "$(dirname "$0")/common.sh"
[ $# -eq 1 ] || usage "ID"
rotord_curl GET "/v1/jobs/$1/events" -N -H 'Accept: text/event-stream'
