/* cli/rotor.c - the in-process runner: rotor run | csv | validate | preset.
 *
 * Exit codes: 0 ok, 2 bad request (problem document on stderr), 1 run
 * failed (problem document on stderr).  The result goes to stdout or -o;
 * progress goes to stderr only when it is a terminal, so that scripts see
 * documents only.  Sweep tasks run on N threads taking the next task index
 * from a shared counter; results land in per-task slots, so the document is
 * the same whatever N.
 */
#include <errno.h>
#include <jansson.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "api/job.h"
#include "cli/textio.h"
#include "core/analysis.h"

void openblas_set_num_threads(int);


static void usage(void)
{
    fprintf(stderr, "usage: rotor run REQ.json [-o OUT] [--threads N] [--csv [--table T]]\n"
                    "       rotor csv RESULT.json [--table T] [-o OUT.csv]\n"
                    "       rotor validate REQ.json\n"
                    "       rotor preset NAME   (paper, friswell-coaxial, twin-spool)\n"
                    "REQ.json and RESULT.json may be - for stdin.  --csv writes one table of\n"
                    "the result as CSV (T: orbit, spectrum, peaks, poincare, rub, bearings,\n"
                    "bifurcation, waterfall, campbell, regime_map, sfd, failures, continuation,\n"
                    "bifurcation_points, multipliers, lyapunov, unbalance_response,\n"
                    "unbalance_peaks, campbell_shapes, campbell_support_shapes,\n"
                    "campbell_crossings, campbell_thresholds, critical_speed_map,\n"
                    "support_intersections, frequency_response, frequency_peaks,\n"
                    "operating_points; default the analysis's main table).\n");
}

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* ---- running the tasks ---------------------------------------------------- */

typedef struct runner {
    api_job *job;
    int n_tasks;
    pthread_mutex_t lock;
    int next;              /* next task index to take */
    int finished;          /* tasks done */
    api_status status;     /* first failure */
    volatile int cancel;   /* raised on the first failure: the others stop */
    int show;              /* progress on stderr */
    int shown;             /* last percentage printed */
} runner;

static void show_progress(runner *r, double fraction)
{
    int pct = (int)(100.0 * fraction);
    if (pct == r->shown)
        return;
    r->shown = pct;
    fprintf(stderr, "\r%s: %3d%% (%d/%d tasks)", api_job_analysis(r->job), pct, r->finished,
            r->n_tasks);
}

static void on_progress(void *ctx, int task, double fraction)
{
    runner *r = ctx;
    (void)task;
    if (!r->show)
        return;
    pthread_mutex_lock(&r->lock);
    show_progress(r, (r->finished + fraction) / r->n_tasks);
    pthread_mutex_unlock(&r->lock);
}

static void *worker(void *arg)
{
    runner *r = arg;
    for (;;) {
        pthread_mutex_lock(&r->lock);
        int i = r->cancel ? r->n_tasks : r->next++;
        pthread_mutex_unlock(&r->lock);
        if (i >= r->n_tasks)
            return NULL;
        api_status st = api_job_run_task(r->job, i, &r->cancel, on_progress, r);
        pthread_mutex_lock(&r->lock);
        r->finished++;
        if (st != API_OK && r->status == API_OK) {
            r->status = st;
            __atomic_store_n(&r->cancel, 1, __ATOMIC_RELAXED);   /* read by running tasks */
        }
        if (r->show)
            show_progress(r, (double)r->finished / r->n_tasks);
        pthread_mutex_unlock(&r->lock);
    }
}

static api_status run_tasks(api_job *job, int threads)
{
    runner r = {.job = job, .n_tasks = api_job_task_count(job), .status = API_OK,
                .show = isatty(2), .shown = -1};
    pthread_t tid[256];
    int n = 0;
    pthread_mutex_init(&r.lock, NULL);
    if (api_job_is_sequential(job) || threads < 1)
        threads = 1;
    if (threads > r.n_tasks)
        threads = r.n_tasks;
    if (threads > 256)
        threads = 256;
    /* the calling thread is a worker too */
    for (; n < threads - 1; n++)
        if (pthread_create(&tid[n], NULL, worker, &r) != 0)
            break;
    worker(&r);
    for (int k = 0; k < n; k++)
        pthread_join(tid[k], NULL);
    if (r.show)
        fputc('\n', stderr);
    pthread_mutex_destroy(&r.lock);
    return r.status;
}

/* ---- commands ------------------------------------------------------------- */

static api_job *load_job(const char *path, int *code)
{
    size_t len = 0;
    char *text = textio_read(path, &len), *problem = NULL;
    api_job *job = NULL;
    if (!text) {
        char detail[512];
        snprintf(detail, sizeof detail, "cannot read %s: %s", path, strerror(errno));
        *code = textio_problem(api_problem(400, "Invalid request", detail), EXIT_BAD_REQUEST);
        return NULL;
    }
    api_status st = api_job_create(text, len, &job, &problem);
    free(text);
    if (st != API_OK)
        *code = textio_problem(problem, st == API_EINVALID ? EXIT_BAD_REQUEST : EXIT_RUN_FAILED);
    return job;
}

static int cmd_run(int argc, char **argv)
{
    const char *in = NULL, *out = NULL, *table = NULL;
    int csv = 0;
    long threads = sysconf(_SC_NPROCESSORS_ONLN);
    for (int i = 0; i < argc; i++) {
        if (strcmp(argv[i], "-o") == 0 && i + 1 < argc) {
            out = argv[++i];
        } else if (strcmp(argv[i], "--csv") == 0) {
            csv = 1;
        } else if (strcmp(argv[i], "--table") == 0 && i + 1 < argc) {
            table = argv[++i];
        } else if (strcmp(argv[i], "--threads") == 0 && i + 1 < argc) {
            char *end;
            threads = strtol(argv[++i], &end, 10);
            if (*end || threads < 1) {
                usage();
                return EXIT_BAD_REQUEST;
            }
        } else if (!in) {
            in = argv[i];
        } else {
            usage();
            return EXIT_BAD_REQUEST;
        }
    }
    if (!in || (table && !csv)) {
        usage();
        return EXIT_BAD_REQUEST;
    }
    int code = 0;
    api_job *job = load_job(in, &code);
    if (!job)
        return code;
    double t0 = now_s();
    api_status st = run_tasks(job, threads > 0 ? (int)threads : 1);
    code = textio_job_result_as("rotor", job, st, now_s() - t0, out,
                                csv ? (table ? table : "") : NULL);
    api_job_free(job);
    return code;
}

/* rotor csv RESULT.json: a stored result document as CSV, the same
 * conversion as run --csv and rotord's text/csv answers. */
static int cmd_csv(int argc, char **argv)
{
    const char *in = NULL, *out = NULL, *table = NULL;
    for (int i = 0; i < argc; i++) {
        if (strcmp(argv[i], "-o") == 0 && i + 1 < argc) {
            out = argv[++i];
        } else if (strcmp(argv[i], "--table") == 0 && i + 1 < argc) {
            table = argv[++i];
        } else if (!in) {
            in = argv[i];
        } else {
            usage();
            return EXIT_BAD_REQUEST;
        }
    }
    if (!in) {
        usage();
        return EXIT_BAD_REQUEST;
    }
    size_t len = 0;
    char *text = textio_read(in, &len);
    if (!text) {
        char detail[512];
        snprintf(detail, sizeof detail, "cannot read %s: %s", in, strerror(errno));
        return textio_problem(api_problem(400, "Invalid request", detail), EXIT_BAD_REQUEST);
    }
    int code = textio_write_csv("rotor", text, table, out);
    free(text);
    return code;
}

static int cmd_validate(int argc, char **argv)
{
    if (argc != 1) {
        usage();
        return EXIT_BAD_REQUEST;
    }
    int code = 0;
    api_job *job = load_job(argv[0], &code);
    if (!job)
        return code;
    json_error_t jerr;
    json_t *doc = json_loads(api_job_canonical(job), 0, &jerr);
    char *text = doc ? json_dumps(doc, JSON_INDENT(2) | JSON_SORT_KEYS | JSON_REAL_PRECISION(17))
                     : NULL;
    code = text && textio_write(NULL, text) == 0 ? 0 : EXIT_RUN_FAILED;
    /* what the model is made of, on stderr: stdout stays the document */
    char *summary = api_job_summary(job);
    if (summary)
        fprintf(stderr, "model: %s\n", summary);
    free(summary);
    free(text);
    json_decref(doc);
    api_job_free(job);
    return code;
}

static int cmd_preset(int argc, char **argv)
{
    if (argc != 1) {
        usage();
        return EXIT_BAD_REQUEST;
    }
    char *text = api_preset_json(argv[0]);
    if (!text) {
        fprintf(stderr, "rotor: unknown preset %s (known: paper, friswell-coaxial, twin-spool)\n",
                argv[0]);
        return EXIT_BAD_REQUEST;
    }
    int code = textio_write(NULL, text) == 0 ? 0 : EXIT_RUN_FAILED;
    free(text);
    return code;
}

int main(int argc, char **argv)
{
    /* parallelism is ours (one task per thread); OpenBLAS threads on top
     * of that only oversubscribe the cores */
    openblas_set_num_threads(1);
    int code;
    if (argc >= 2 && strcmp(argv[1], "run") == 0)
        code = cmd_run(argc - 2, argv + 2);
    else if (argc >= 2 && strcmp(argv[1], "csv") == 0)
        code = cmd_csv(argc - 2, argv + 2);
    else if (argc >= 2 && strcmp(argv[1], "validate") == 0)
        code = cmd_validate(argc - 2, argv + 2);
    else if (argc >= 2 && strcmp(argv[1], "preset") == 0)
        code = cmd_preset(argc - 2, argv + 2);
    else {
        usage();
        code = EXIT_BAD_REQUEST;
    }
    rotor_spectrum_cleanup();
    return code;
}
