# Clients (included by the Makefile): the browser test of the dashboard.
#
# make test-browser: builds rotord, installs chromium/nodejs/npm and
# playwright-core when missing (tests/browser/run.sh), runs
# tests/browser/test_dashboard.js against a real rotord on loopback and
# saves out/dashboard.png.  The Python client's tests (tests/e2e/
# test_client.py) run in make e2e with the other end-to-end tests.

.PHONY: test-browser
test-browser: $(BUILD)/rotord
	@tests/browser/run.sh $(BUILD)
