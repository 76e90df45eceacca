#!/bin/sh
# preset.sh [NAME]: GET /v1/presets/NAME (default paper), the model that a
# request's "model" member patches.
# shellcheck source=clients/curl/common.sh
. "$(dirname "$0")/common.sh"
rotord_curl GET "/v1/presets/${1:-paper}" -w '\n'
