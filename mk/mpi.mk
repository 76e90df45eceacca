# build/rotor-sweep: sweeps across MPI ranks (mpi/rotor_sweep.c,
# docs/cluster.md).  Built, and tested by tests/e2e/test_mpi.py, only when
# an MPI compiler wrapper is found (Debian: libopenmpi-dev, openmpi-bin);
# without one nothing here takes part in the build.  MPICC=... overrides.

MPICC ?= $(shell command -v mpicc 2>/dev/null)

ifneq ($(strip $(MPICC)),)
# the wrapper's flags, so that $(CC) (also clang under make asan) compiles
MPI_CFLAGS := $(shell $(MPICC) -showme:compile 2>/dev/null || $(MPICC) -show 2>/dev/null | cut -d' ' -f2- | tr ' ' '\n' | grep '^-I' | tr '\n' ' ')
MPI_LIBS   := $(shell $(MPICC) -showme:link 2>/dev/null || echo -lmpi)

$(BUILD)/obj/mpi/rotor_sweep.o: CFLAGS += $(MPI_CFLAGS)

$(BUILD)/rotor-sweep: $(BUILD)/obj/mpi/rotor_sweep.o $(BUILD)/obj/cli/textio.o $(BUILD)/librotorapi.a $(BUILD)/librotorcore.a
	$(CC) $(LDFLAGS) -o $@ $^ $(MPI_LIBS) $(API_LIBS) $(MATH_LIBS)

all: $(BUILD)/rotor-sweep
unit: $(BUILD)/rotor-sweep
e2e: $(BUILD)/rotor-sweep
endif

# server/mpi_runner.c uses api/task_io.h: the fake engine's stand-in.
$(BUILD)/rotord-fake: $(BUILD)/obj/tests/fake/fake_task_io.o
