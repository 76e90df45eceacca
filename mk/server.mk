# rotord extras (included by the Makefile).
#
# build/rotord-fake: the daemon linked against tests/fake/fake_job.c (a
# sleep-based engine behind api/job.h) instead of api/ and core/: the
# queue, fairness, cancel and restart tests use it, independent of physics.

# api/csv.c reads result texts only (no core), api/analyses.c is the list of
# analysis names: the fake links the real ones.
FAKE_OBJ := $(BUILD)/obj/tests/fake/fake_job.o $(BUILD)/obj/api/csv.o $(BUILD)/obj/api/analyses.o

$(BUILD)/rotord-fake: $(BUILD)/obj/server/main.o $(SRV_OBJ) $(FAKE_OBJ)
	$(CC) $(LDFLAGS) -o $@ $^ $(SRV_LIBS) $(API_LIBS) -lopenblas -lm -lpthread

# make e2e also builds the fake daemon.
e2e: $(BUILD)/rotord-fake

.PHONY: run-daemon
# Starts rotord on 127.0.0.1:8080 with its data in ./var/ (Ctrl-C stops it)
# and prints the command that gets the paper's pitching case back as JSON.
run-daemon: $(BUILD)/rotord
	@echo "rotord on http://127.0.0.1:8080, data in ./var/ (Ctrl-C stops it)."
	@echo "In another terminal, submit the paper's pitching case, wait for it, print the result:"
	@echo
	@printf '%s\n' '  ID=$$(curl -s -X POST -H '\''Content-Type: application/json'\'' -d '\''{"analysis":"response","speed":2400,"attitude":"pitch","G":5,"rub":{"disk1":true,"disk2":true}}'\'' http://127.0.0.1:8080/v1/jobs | sed '\''s/.*"id":"\([0-9a-f]*\)".*/\1/'\''); until curl -s "http://127.0.0.1:8080/v1/jobs/$$ID?wait=30" | grep -qE '\''"status":"(successful|failed|dismissed)"'\''; do sleep 1; done; curl -s http://127.0.0.1:8080/v1/jobs/$$ID/result'
	@echo
	@mkdir -p var
	@exec $(BUILD)/rotord --listen 127.0.0.1:8080 --data var
