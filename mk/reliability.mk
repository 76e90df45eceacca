# Reliability targets (included by the Makefile): fuzzing, ThreadSanitizer,
# valgrind, the long soak.  docs/reliability.md says what each one proves.
#
#   make fuzz [FUZZ_SECONDS=60] [FUZZERS="fuzz_request fuzz_http fuzz_result fuzz_csv"]
#       libFuzzer + ASan + UBSan harnesses of tests/fuzz/ built in build-fuzz/,
#       each run for FUZZ_SECONDS on its corpus (tests/fuzz/corpus/<name>/,
#       new inputs go to build-fuzz/corpus/<name>/), crashes in build-fuzz/crash/.
#   make tsan       unit + e2e tests built with -fsanitize=thread in build-tsan/;
#                   fails on any ThreadSanitizer report (reports in build-tsan/tsan-reports/).
#   make valgrind   memcheck on rotor run|validate|preset and one rotord session.
#   make soak [SOAK_KILLS=50]   SIGKILL/restart soak (tests/e2e/test_soak.py).
#   make attack     issue 17's attacks at full size (ATTACK=1): 1200 connections,
#                   300 idempotency race rounds, 400 DELETE race rounds, the
#                   largest accepted response's peak memory; prints the figures.

FUZZ_SECONDS ?= 60
FUZZERS      ?= fuzz_request fuzz_http fuzz_result fuzz_csv
FUZZ_BUILD   := build-fuzz
FUZZ_SAN     := -fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer \
                -fno-sanitize-recover=all
SOAK_KILLS   ?= 50

.PHONY: fuzz fuzz-build fuzz-bins tsan valgrind soak attack

# --- fuzzing -------------------------------------------------------------
# The libraries are built by the ordinary rules with BUILD=build-fuzz and
# coverage instrumentation; only the harness link adds libFuzzer's main.
FUZZ_LINK = $(CC) $(LDFLAGS) -fsanitize=fuzzer -o $@ $^

$(BUILD)/fuzz/fuzz_request: $(BUILD)/obj/tests/fuzz/fuzz_request.o $(BUILD)/librotorapi.a $(BUILD)/librotorcore.a
	@mkdir -p $(dir $@)
	$(FUZZ_LINK) $(API_LIBS) $(MATH_LIBS)
$(BUILD)/fuzz/fuzz_result: $(BUILD)/obj/tests/fuzz/fuzz_result.o $(BUILD)/librotorapi.a $(BUILD)/librotorcore.a
	@mkdir -p $(dir $@)
	$(FUZZ_LINK) $(API_LIBS) $(MATH_LIBS)
$(BUILD)/fuzz/fuzz_csv: $(BUILD)/obj/tests/fuzz/fuzz_csv.o $(BUILD)/librotorapi.a $(BUILD)/librotorcore.a
	@mkdir -p $(dir $@)
	$(FUZZ_LINK) $(API_LIBS) $(MATH_LIBS)
# The HTTP harness runs the daemon's HTTP layer, queue, workers and store
# in-process with the fake engine (no physics: fast, deterministic).
# Every tests/fake/*.c is part of the fake engine; api/csv.c reads result
# texts only (no core) and api/analyses.c is the list of analysis names, so
# the harness links the real ones, as rotord-fake.
FUZZ_FAKE_OBJ = $(patsubst %.c,$(BUILD)/obj/%.o,$(wildcard tests/fake/*.c)) $(BUILD)/obj/api/csv.o \
                $(BUILD)/obj/api/analyses.o
$(BUILD)/fuzz/fuzz_http: $(BUILD)/obj/tests/fuzz/fuzz_http.o $(SRV_OBJ) $(FUZZ_FAKE_OBJ)
	@mkdir -p $(dir $@)
	$(FUZZ_LINK) $(SRV_LIBS) $(API_LIBS) -lopenblas -lm -lpthread

fuzz-bins: $(addprefix $(BUILD)/fuzz/,$(FUZZERS))

fuzz-build:
	@$(MAKE) --no-print-directory BUILD=$(FUZZ_BUILD) CC=clang OPT="-O1" SAN="$(FUZZ_SAN)" fuzz-bins

fuzz: fuzz-build
	@set -e; for f in $(FUZZERS); do \
	  mkdir -p $(FUZZ_BUILD)/corpus/$$f $(FUZZ_BUILD)/crash/$$f; \
	  echo "== $$f: $(FUZZ_SECONDS) s"; \
	  ASAN_OPTIONS=detect_leaks=1:abort_on_error=0 UBSAN_OPTIONS=print_stacktrace=1 \
	  OPENBLAS_NUM_THREADS=1 \
	  $(FUZZ_BUILD)/fuzz/$$f -max_total_time=$(FUZZ_SECONDS) -timeout=20 -report_slow_units=20 \
	    -rss_limit_mb=2048 \
	    -dict=tests/fuzz/json.dict -print_final_stats=1 \
	    -artifact_prefix=$(FUZZ_BUILD)/crash/$$f/ \
	    $(FUZZ_BUILD)/corpus/$$f tests/fuzz/corpus/$$f 2>&1 | tee $(FUZZ_BUILD)/$$f.log | \
	    grep -E '^(#[0-9]+ +(INITED|DONE)|stat::number_of_executed_units|stat::peak_rss|==[0-9]+==ERROR|SUMMARY|.*runtime error)' || true; \
	  if grep -qE '==[0-9]+==ERROR|runtime error|deadly signal|Test unit written' $(FUZZ_BUILD)/$$f.log; then \
	    echo "$$f: FAILED (see $(FUZZ_BUILD)/$$f.log, $(FUZZ_BUILD)/crash/$$f/)"; exit 1; fi; \
	done

# --- ThreadSanitizer -----------------------------------------------------
# halt_on_error=0 + log_path: the suite runs to its end and every report
# lands in a file; any file there fails the target.
TSAN_REPORTS = $(CURDIR)/build-tsan/tsan-reports
tsan: deps
	@rm -rf $(TSAN_REPORTS); mkdir -p $(TSAN_REPORTS)
	@$(MAKE) --no-print-directory BUILD=build-tsan OPT=-O1 CC=clang \
	  SAN="-fsanitize=thread -fno-omit-frame-pointer" all build-tsan/rotord-fake $(subst $(BUILD)/,build-tsan/,$(UNIT_BIN))
	@OPENBLAS_NUM_THREADS=1 TSAN_OPTIONS="halt_on_error=0 second_deadlock_stack=1 log_path=$(TSAN_REPORTS)/tsan" \
	  SOAK_KILLS=2 $(MAKE) --no-print-directory BUILD=build-tsan OPT=-O1 CC=clang \
	  SAN="-fsanitize=thread -fno-omit-frame-pointer" unit e2e; rc=$$?; \
	n=$$(ls $(TSAN_REPORTS) | wc -l); \
	echo "tsan: $$n report file(s) in $(TSAN_REPORTS)"; \
	for f in $(TSAN_REPORTS)/*; do [ -f "$$f" ] && grep -m3 -E 'WARNING: ThreadSanitizer|#[0-2] ' "$$f"; done; \
	[ $$rc -eq 0 ] && [ $$n -eq 0 ]

# --- valgrind ------------------------------------------------------------
valgrind: all
	@python3 tests/valgrind/run.py $(BUILD)

# --- soak ----------------------------------------------------------------
soak: all
	@SOAK_KILLS=$(SOAK_KILLS) ROTOR_BUILD=$(CURDIR)/$(BUILD) python3 tests/e2e/test_soak.py

# --- attack --------------------------------------------------------------
ATTACK_TESTS = tests/e2e/test_connections.py tests/e2e/test_jobs_attack.py \
               tests/e2e/test_storage.py tests/e2e/test_budget.py
attack: all $(BUILD)/rotord-fake
	@rc=0; for t in $(ATTACK_TESTS); do echo "== $$t"; \
	  ATTACK=1 ROTOR_BUILD=$(CURDIR)/$(BUILD) python3 $$t || rc=1; done; exit $$rc
