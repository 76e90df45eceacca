/* server/worker.c - see worker.h. */
#include "server/worker.h"

#include <pthread.h>
#include <stdlib.h>
#include <string.h>

#include "server/log.h"
#include "server/metrics.h"
#include "server/mpi_runner.h"

struct worker_pool {
    queue *q;
    store *st;
    int n;
    pthread_t *threads;
};

/* After the job's last task: the result document, durable before the row
 * says successful; or the failure's problem document. */
static void finalize(worker_pool *p, queue_task *t, int failed)
{
    double wall_s = (double)(srv_mono_ms() - t->started_mono_ms) / 1000.0;
    char *result = NULL, *problem = NULL;
    srv_job_status status = SRV_JOB_FAILED;
    api_status rc = api_job_result(t->api, wall_s, &result, &problem);
    if (rc == API_OK && result != NULL && !failed) {
        int err = store_write_result(p->st, t->id, result, strlen(result));
        if (err == 0) {
            status = SRV_JOB_SUCCESSFUL;
        } else {
            srv_log(SRV_LOG_ERROR, "job %s: cannot write result: %s", t->id, strerror(-err));
            problem = api_problem(500, "Result not stored",
                                  "the daemon could not write the result document");
        }
    } else if (problem == NULL) {
        problem = api_problem(500, "Run failed", "the run failed without a problem document");
    }
    int n = store_finish(p->st, t->id, status, srv_now_ms(),
                         status == SRV_JOB_FAILED ? problem : NULL);
    if (n < 0)
        srv_log(SRV_LOG_ERROR, "job %s: cannot record the end of the job", t->id);
    if (n == 0 && status == SRV_JOB_SUCCESSFUL)
        store_remove_result(p->st, t->id);   /* dismissed meanwhile */
    srv_log(SRV_LOG_INFO, "job %s %s (%s, %.3f s)", t->id, srv_job_status_name(status),
            t->analysis, wall_s);
    metrics_job(t->analysis, status, wall_s);
    queue_job_done(p->q, t, status);
    free(result);
    free(problem);
}

static void *worker_main(void *arg)
{
    worker_pool *p = arg;
    queue_task t;
    while (queue_take(p->q, &t) == 0) {
        if (t.first) {
            if (store_set_running(p->st, t.id, srv_now_ms()) < 0)
                srv_log(SRV_LOG_ERROR, "job %s: cannot mark running", t.id);
            srv_log(SRV_LOG_DEBUG, "job %s running", t.id);
        }
        api_status rc = API_OK;
        if (t.index >= 0 && mpi_runner_wants(t.api))
            rc = mpi_runner_run(t.api, t.cancel, queue_progress, &t);
        else if (t.index >= 0)
            rc = api_job_run_task(t.api, t.index, t.cancel, queue_progress, &t);
        if (rc != API_OK)
            srv_log(SRV_LOG_DEBUG, "job %s task %d: status %d", t.id, t.index, (int)rc);
        int failed = 0;
        if (queue_task_end(p->q, &t, rc, &failed) == QUEUE_TASK_FINALIZE)
            finalize(p, &t, failed);
    }
    return NULL;
}

int worker_pool_start(int n, queue *q, store *st, worker_pool **out)
{
    worker_pool *p = calloc(1, sizeof *p);
    if (p == NULL)
        return -1;
    p->q = q;
    p->st = st;
    p->threads = calloc((size_t)n, sizeof *p->threads);
    if (p->threads == NULL) {
        free(p);
        return -1;
    }
    for (; p->n < n; p->n++) {
        if (pthread_create(&p->threads[p->n], NULL, worker_main, p) != 0) {
            srv_log(SRV_LOG_ERROR, "cannot start worker %d", p->n);
            break;
        }
    }
    *out = p;
    return p->n == n ? 0 : -1;
}

void worker_pool_join(worker_pool *p)
{
    if (p == NULL)
        return;
    for (int i = 0; i < p->n; i++)
        pthread_join(p->threads[i], NULL);
    free(p->threads);
    free(p);
}
