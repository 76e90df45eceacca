# rotord: one entry point.  make | make run | make test | make asan | make bench
# Package list: deps/packages.txt (read here, by .ci/run and docker/Dockerfile).

CC       ?= cc
BUILD    ?= build
OPT      ?= -O2
SAN      ?=
CFLAGS   ?= $(OPT) -g
CFLAGS   += -std=c11 -Wall -Wextra -Werror -Wshadow -Wstrict-prototypes \
            -D_DEFAULT_SOURCE -D_POSIX_C_SOURCE=200809L -I. \
            -I/usr/include/x86_64-linux-gnu/openblas-pthread $(SAN)
LDFLAGS  += $(SAN)
MATH_LIBS = -llapacke -lopenblas -lfftw3 -lm -lpthread
API_LIBS  = -ljansson -lcrypto
SRV_LIBS  = -lmicrohttpd -lsqlite3

CORE_SRC  := $(wildcard core/*.c)
API_SRC   := $(wildcard api/*.c)
SRV_SRC   := $(filter-out server/main.c,$(wildcard server/*.c))
CORE_OBJ  := $(CORE_SRC:%.c=$(BUILD)/obj/%.o)
API_OBJ   := $(API_SRC:%.c=$(BUILD)/obj/%.o)
SRV_OBJ   := $(SRV_SRC:%.c=$(BUILD)/obj/%.o)
UNIT_SRC  := $(wildcard tests/unit/test_*.c)
UNIT_BIN  := $(UNIT_SRC:tests/unit/%.c=$(BUILD)/tests/%)

PROGRAMS  := $(BUILD)/rotor $(if $(wildcard server/main.c),$(BUILD)/rotord)

.PHONY: all deps run test unit e2e asan clean paper coaxial
.SECONDARY:
all: $(PROGRAMS)

deps:
	@deps/install.sh build run test

# The engine's inner loops want the vectoriser (GCC enables it at -O2 only
# for loops of known trip count); sanitizer builds keep their own OPT.
CORE_OPT ?= -O3
$(CORE_OBJ): OPT := $(if $(SAN),$(OPT),$(CORE_OPT))

$(BUILD)/obj/%.o: %.c
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS) -MMD -MP -c $< -o $@

# The engine's identity (api_engine_id): a digest of core/ and api/, written
# only when it changes, so that the result cache serves a result only to
# the engine that computed it (docs/operations.md, "Cache").
ENGINE_SRC := $(sort $(wildcard core/*.c core/*.h api/*.c api/*.h))
.PHONY: engine-id
$(BUILD)/gen/engine_id.h: engine-id
	@mkdir -p $(dir $@)
	@id=$$(cat $(ENGINE_SRC) | sha256sum | cut -c1-16); \
	 printf '#define API_ENGINE_ID "%s"\n' "$$id" > $@.tmp; \
	 if cmp -s $@.tmp $@; then rm -f $@.tmp; else mv $@.tmp $@; fi
$(BUILD)/obj/api/job.o: $(BUILD)/gen/engine_id.h
$(BUILD)/obj/api/job.o: CFLAGS += -I$(BUILD)/gen

# each archive is made anew: "ar r" would keep members of deleted sources
$(BUILD)/librotorcore.a: $(CORE_OBJ)
	@mkdir -p $(dir $@)
	@rm -f $@
	$(AR) rcs $@ $^
$(BUILD)/librotorapi.a: $(API_OBJ)
	@mkdir -p $(dir $@)
	@rm -f $@
	$(AR) rcs $@ $^
$(BUILD)/librotorsrv.a: $(SRV_OBJ)
	@mkdir -p $(dir $@)
	@rm -f $@
	$(AR) rcs $@ $^

$(BUILD)/rotor: $(BUILD)/obj/cli/rotor.o $(BUILD)/obj/cli/textio.o $(BUILD)/librotorapi.a $(BUILD)/librotorcore.a
	$(CC) $(LDFLAGS) -o $@ $^ $(API_LIBS) $(MATH_LIBS)
$(BUILD)/rotord: $(BUILD)/obj/server/main.o $(BUILD)/librotorsrv.a $(BUILD)/librotorapi.a $(BUILD)/librotorcore.a
	$(CC) $(LDFLAGS) -o $@ $^ $(SRV_LIBS) $(API_LIBS) $(MATH_LIBS)

# tests/unit/test_srv_*.c also link the server library
$(BUILD)/tests/test_srv_%: $(BUILD)/obj/tests/unit/test_srv_%.o $(BUILD)/librotorsrv.a $(BUILD)/librotorapi.a $(BUILD)/librotorcore.a
	@mkdir -p $(dir $@)
	$(CC) $(LDFLAGS) -o $@ $^ -lcmocka $(SRV_LIBS) $(API_LIBS) $(MATH_LIBS)
$(BUILD)/tests/%: $(BUILD)/obj/tests/unit/%.o $(BUILD)/librotorapi.a $(BUILD)/librotorcore.a
	@mkdir -p $(dir $@)
	$(CC) $(LDFLAGS) -o $@ $^ -lcmocka $(API_LIBS) $(MATH_LIBS)

# The README's test command: unit tests (cmocka), then end-to-end tests.
test: deps
	@$(MAKE) --no-print-directory unit e2e

unit: $(UNIT_BIN) $(PROGRAMS)
	@tests/run-unit.sh $(UNIT_BIN)

e2e: $(PROGRAMS)
	@tests/run-e2e.sh $(BUILD)

# Sanitizers: the whole suite under ASan + UBSan in a separate build tree.
asan: deps
	@$(MAKE) --no-print-directory BUILD=build-asan OPT=-O1 CC=clang \
	  SAN="-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all" \
	  unit e2e

# Builds and starts rotord on 127.0.0.1:8080 (data in ./var/) and prints
# how to submit the paper's case (mk/server.mk).
run: deps all
	@$(MAKE) --no-print-directory run-daemon

# The paper's experiments (docs/model.md s11): results in out/paper/, one table.
paper: deps all
	@python3 tools/paper.py --build $(BUILD) --out out/paper

# The co-axial studies of docs/coaxial.md: results in out/coaxial/,
# figures in docs/img/coaxial/ (matplotlib: Debian's python3).
coaxial: deps all
	@deps/install.sh tools
	@/usr/bin/python3 tools/coaxial.py --build $(BUILD) --out out/coaxial --img docs/img/coaxial

clean:
	rm -rf build build-asan build-tsan out

# Rules of the parts (server, fuzz, bench, ...) live in mk/*.mk.
-include mk/*.mk

-include $(shell find $(BUILD) -name '*.d' 2>/dev/null)
