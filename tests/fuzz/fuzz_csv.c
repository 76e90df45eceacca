/* tests/fuzz/fuzz_csv.c - libFuzzer harness (d): the CSV converter.
 * The input is a result document's text as `rotor csv` may be given it (a
 * user's file: any JSON, members of any type).  For the default table and
 * every table name, api_result_csv must give CSV text or a 400 problem
 * document, never crash, leak or hang.  CSV text is checked for its form:
 * a header line, every line ending in LF, quotes balanced per field.
 */
#include <jansson.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "api/job.h"

static void die(const char *what, const char *table, const char *text)
{
    fprintf(stderr, "fuzz_csv: %s (table %s)\n%.4000s\n", what, table ? table : "(default)",
            text ? text : "(null)");
    abort();
}

/* Every line ends in LF, and a quote opens a field only at its start. */
static void check_csv(const char *csv, const char *table)
{
    size_t n = strlen(csv);
    if (n == 0 || csv[n - 1] != '\n')
        die("CSV text that does not end in LF", table, csv);
    int quoted = 0, field_start = 1;
    for (const char *p = csv; *p; p++) {
        if (quoted) {
            if (*p == '"' && p[1] == '"')
                p++;
            else if (*p == '"')
                quoted = 0;
            continue;
        }
        if (*p == '"') {
            if (!field_start)
                die("a quote inside an unquoted field", table, csv);
            quoted = 1;
        }
        field_start = *p == ',' || *p == '\n';
    }
    if (quoted)
        die("an unterminated quoted field", table, csv);
}

static void check_problem(const char *problem, const char *table)
{
    json_t *doc = json_loads(problem, JSON_REJECT_DUPLICATES, NULL);
    if (!json_is_object(doc) || json_integer_value(json_object_get(doc, "status")) != 400 ||
        !json_is_string(json_object_get(doc, "detail")))
        die("the problem is not a 400 problem document", table, problem);
    json_decref(doc);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static const char *const tables[] = {
        NULL,       "orbit",        "spectrum",           "peaks",       "poincare",
        "rub",      "bearings",     "bifurcation",        "waterfall",   "campbell",
        "regime_map", "sfd",        "failures",           "continuation", "bifurcation_points",
        "multipliers", "lyapunov",  "unbalance_response", "no-such-table",
    };
    for (size_t i = 0; i < sizeof tables / sizeof tables[0]; i++) {
        char *problem = NULL;
        char *csv = api_result_csv((const char *)data, size, tables[i], &problem);
        if (csv && problem)
            die("CSV and a problem", tables[i], problem);
        if (csv)
            check_csv(csv, tables[i]);
        else if (problem)
            check_problem(problem, tables[i]);
        /* neither: out of memory, which libFuzzer's -rss_limit_mb reports */
        free(csv);
        free(problem);
    }
    return 0;
}
