#!/bin/sh
# wait.sh ID: long-polls GET /v1/jobs/ID?wait=30 until the job is
# successful, failed or dismissed; prints the final job document.
# Exit 0 when successful, 1 otherwise.  Retries while the daemon is down.
# shellcheck source=clients/curl/common.sh
. "$(dirname "$0")/common.sh"
[ $# -eq 1 ] || usage "ID"
while :; do
  if doc=$(rotord_curl GET "/v1/jobs/$1?wait=30" 2>/dev/null); then
    status=$(printf '%s' "$doc" | grep -o '"status":"[a-z]*"' | head -1 | cut -d'"' -f4)
    progress=$(printf '%s' "$doc" | grep -o '"progress":[0-9]*' | head -1 | cut -d: -f2)
    [ -t 2 ] && printf '\r%s %s%% ' "$status" "$progress" >&2
    case $status in
      successful) [ -t 2 ] && echo >&2; echo "$doc"; exit 0 ;;
      failed|dismissed) [ -t 2 ] && echo >&2; echo "$doc"; exit 1 ;;
    esac
  else
    case $doc in
      *'"status":404'*|*'"status":401'*) echo "$doc" >&2; exit 1 ;;
    esac
    sleep 1   # daemon restarting or busy: try again
  fi
done
