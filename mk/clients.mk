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

.PHONY: paper-plots
# PNGs of make paper's result documents (out/paper/*.json) in
# out/paper/plots/, drawn by `rotorclient plot` (matplotlib: the system
# Python with Debian's python3-matplotlib).
paper-plots:
	@ls out/paper/*.json >/dev/null 2>&1 || { echo "paper-plots: run make paper first" >&2; exit 1; }
	@PYTHONPATH=clients/python /usr/bin/python3 -m rotorclient plot \
	  $$(ls out/paper/*.json | grep -v '\.request\.json$$') -o out/paper/plots
