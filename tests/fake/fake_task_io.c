/* tests/fake/fake_task_io.c - api/task_io.h for the fake engine
 * (build/rotord-fake): no task is portable, so rotord never hands a fake
 * job to MPI (server/mpi_runner.c). */
#include "api/task_io.h"

int api_job_task_portable(const api_job *job, int i)
{
    (void)job;
    (void)i;
    return 0;
}

api_status api_job_task_export(const api_job *job, int i, char **blob, size_t *len)
{
    (void)job;
    (void)i;
    *blob = NULL;
    *len = 0;
    return API_EINVALID;
}

api_status api_job_task_import(api_job *job, int i, const char *blob, size_t len)
{
    (void)job;
    (void)i;
    (void)blob;
    (void)len;
    return API_EINVALID;
}
