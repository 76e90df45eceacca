#!/bin/sh
# list.sh [STATUS] [LIMIT] [AFTER]: GET /v1/jobs, newest first.  STATUS is
# accepted, running, successful, failed or dismissed ("" for all); AFTER
# is the "next" cursor of the previous page.
# shellcheck source=clients/curl/common.sh
. "$(dirname "$0")/common.sh"
q="limit=${2:-20}${1:+&status=$1}${3:+&after=$3}"
rotord_curl GET "/v1/jobs?$q" -w '\n'
