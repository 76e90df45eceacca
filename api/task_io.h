/* api/task_io.h - one finished task's result as a byte string and back, so
 * that a task may run in another process (an MPI rank, a child process)
 * than the one that writes the result document.
 *
 * Both processes create the job from the same request text; the worker runs
 * task i with api_job_run_task() and exports it; the collector imports the
 * blob into its own job's task i instead of running it.  After every task
 * ran or was imported, api_job_result() writes the same document as if all
 * had run in the collector (numbers are carried bit for bit).
 *
 * Only sweep tasks (bifurcation, waterfall, campbell points) travel; a
 * response job (one task) and a continuation sweep (each task needs the
 * previous one's end state) run where their document is written.
 *
 * The blob is portable between hosts of any byte order: a magic "RTK5",
 * then 64-bit little-endian integers and IEEE-754 binary64 bit patterns.
 */
#ifndef API_TASK_IO_H
#define API_TASK_IO_H

#include <stddef.h>

#include "api/job.h"

/* 1 if task i of job can be exported / imported (a task of a sweep that is
 * not sequential), 0 otherwise. */
int api_job_task_portable(const api_job *job, int i);

/* Serialises the result of task i, which must have run to its end
 * (api_job_run_task returned API_OK).  Allocates *blob (free() it) of *len
 * bytes.  API_EINVALID: the task is not portable (or nothing of the sweep
 * ran here); API_ENOMEM. */
api_status api_job_task_export(const api_job *job, int i, char **blob, size_t *len);

/* Stores a blob from api_job_task_export of a job made from the same
 * request as task i's result, replacing whatever the slot held.  Call it
 * on the thread that will call api_job_result, with no task running, and
 * after at least one task of this job ran here (its sweep exists).
 * API_EINVALID: not portable, or the blob is malformed or belongs to
 * another task or analysis (the slot is left as it was); API_ENOMEM. */
api_status api_job_task_import(api_job *job, int i, const char *blob, size_t len);

#endif
