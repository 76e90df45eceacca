/* server/mpi_runner.h - large sweeps handed to MPI: a job whose parallel
 * sweep has at least --mpi-threshold points runs as one child process
 * "<--mpi-launcher> rotor-sweep - -o /dev/null --progress --tasks-out -"
 * (e.g. launcher "mpirun -np 8 --hostfile hosts"), see docs/cluster.md.
 *
 * The queue deals such a job as a single task; the worker that takes it
 * calls mpi_runner_run instead of api_job_run_task.  The request goes to
 * the child's stdin, its "progress D N" stderr lines become the task's
 * progress, its stdout carries every task's result (api/task_io.h), which
 * is imported into the daemon's own job, so that api_job_result writes the
 * document as for an in-process run.  Cancel kills the child's process
 * group (SIGTERM, SIGKILL after 2 s).
 *
 * Thread safety: mpi_runner_configure once, by the main thread, before any
 * worker starts; the rest from any thread.
 */
#ifndef SRV_MPI_RUNNER_H
#define SRV_MPI_RUNNER_H

#include <stddef.h>

#include "api/job.h"

/* launcher: a shell command prefix ("" = off); threshold: sweep points
 * (>= 1); sweep_bin: the rotor-sweep program (NULL: next to the running
 * executable).  0, or -1 with a message in err. */
int mpi_runner_configure(const char *launcher, int threshold, const char *sweep_bin, char *err,
                         size_t errsz);

/* 1 when job goes to MPI: on, a parallel sweep, points >= threshold. */
int mpi_runner_wants(const api_job *job);

/* Runs every task of job in the child (see the top); progress is reported
 * as task 0's.  API_OK (all tasks imported), API_ECANCELLED, API_EFAILED
 * (the child failed: logged) or API_ENOMEM. */
api_status mpi_runner_run(api_job *job, const volatile int *cancel, api_progress_fn progress,
                          void *ctx);

#endif
