#!/bin/sh
# result.sh ID [OUT.json]: GET /v1/jobs/ID/result to stdout or OUT.json.
# 409 while the job runs; a failed job's problem document otherwise.
# shellcheck source=clients/curl/common.sh
. "$(dirname "$0")/common.sh"
[ $# -ge 1 ] || usage "ID [OUT.json]"
if [ -n "${2:-}" ]; then
  rotord_curl GET "/v1/jobs/$1/result" -o "$2"
else
  rotord_curl GET "/v1/jobs/$1/result" -w '\n'
fi
