/* tests/unit/test_api.c - the request contract: validation with exact JSON
 * pointers, normalisation and hashing, merge patch, preset round trip, and
 * small runs through the job interface. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>
#include <jansson.h>

#include "api/internal.h"
#include "api/job.h"

/* ---- helpers --------------------------------------------------------------- */

/* |a - b| <= tol; tol 0 for values that must come through exactly */
#define assert_near(a, b, tol)                                                          \
    do {                                                                                \
        double a_ = (a), b_ = (b);                                                      \
        if (!(fabs(a_ - b_) <= (tol)))                                                  \
            fail_msg("%s = %.17g, want %.17g (tol %g)", #a, a_, b_, (double)(tol));     \
    } while (0)

/* The normalised request of text (must be valid), parsed. */
static json_t *normalised(const char *text)
{
    api_job *job = NULL;
    char *problem = NULL;
    api_status st = api_job_create(text, strlen(text), &job, &problem);
    if (st != API_OK)
        fail_msg("request rejected: %s\n%s", text, problem ? problem : "(no problem)");
    json_error_t jerr;
    json_t *doc = json_loads(api_job_canonical(job), 0, &jerr);
    assert_non_null(doc);
    api_job_free(job);
    return doc;
}

static char *hash_of(const char *text)
{
    api_job *job = NULL;
    char *problem = NULL;
    if (api_job_create(text, strlen(text), &job, &problem) != API_OK)
        fail_msg("request rejected: %s\n%s", text, problem ? problem : "");
    char *h = strdup(api_job_hash(job));
    api_job_free(job);
    return h;
}

/* The member at a "/"-separated path (no escapes needed in these tests). */
static json_t *at(json_t *doc, const char *path)
{
    char buf[256];
    snprintf(buf, sizeof buf, "%s", path);
    json_t *v = doc;
    for (char *save = NULL, *tok = strtok_r(buf, "/", &save); tok && v;
         tok = strtok_r(NULL, "/", &save))
        v = json_is_array(v) ? json_array_get(v, strtoul(tok, NULL, 10)) : json_object_get(v, tok);
    return v;
}

static double num_at(json_t *doc, const char *path)
{
    json_t *v = at(doc, path);
    if (!json_is_number(v))
        fail_msg("no number at %s", path);
    return json_number_value(v);
}

static const char *str_at(json_t *doc, const char *path)
{
    json_t *v = at(doc, path);
    if (!json_is_string(v))
        fail_msg("no string at %s", path);
    return json_string_value(v);
}

/* ---- preset --------------------------------------------------------------- */

static void test_preset_parses_back_to_paper_model(void **state)
{
    (void)state;
    char *text = api_preset_json("paper");
    assert_non_null(text);
    json_error_t jerr;
    json_t *doc = json_loads(text, 0, &jerr);
    assert_non_null(doc);
    rotor_model *got = calloc(1, sizeof *got), *want = calloc(1, sizeof *want);
    api_errors e;
    assert_int_equal(api_errors_init(&e), 0);
    assert_int_equal(api_model_from_json(doc, NULL, got, &e), 0);
    rotor_model_paper(want);
    /* both start from memset 0, so the bytes compare, padding included */
    assert_memory_equal(got, want, sizeof *got);
    assert_int_equal(got->n_disks, 2);
    assert_string_equal(got->bearings[1].name, "bearing2");
    assert_true(json_is_integer(at(doc, "disks/disk1/node")));
    assert_true(json_is_real(at(doc, "disks/disk1/m")));
    assert_string_equal(str_at(doc, "disks/disk2/rub/stator"), "rest");
    api_errors_release(&e);
    free(got);
    free(want);
    json_decref(doc);
    free(text);
    assert_null(api_preset_json("nonesuch"));
}

/* ---- merge patch (RFC 7386 appendix A) --------------------------------------- */

static void test_merge_patch_rfc7386_examples(void **state)
{
    (void)state;
    static const char *const cases[][3] = {
        {"{\"a\":\"b\"}", "{\"a\":\"c\"}", "{\"a\":\"c\"}"},
        {"{\"a\":\"b\"}", "{\"b\":\"c\"}", "{\"a\":\"b\",\"b\":\"c\"}"},
        {"{\"a\":\"b\"}", "{\"a\":null}", "{}"},
        {"{\"a\":\"b\",\"b\":\"c\"}", "{\"a\":null}", "{\"b\":\"c\"}"},
        {"{\"a\":[\"b\"]}", "{\"a\":\"c\"}", "{\"a\":\"c\"}"},
        {"{\"a\":\"c\"}", "{\"a\":[\"b\"]}", "{\"a\":[\"b\"]}"},
        {"{\"a\":{\"b\":\"c\"}}", "{\"a\":{\"b\":\"d\",\"c\":null}}", "{\"a\":{\"b\":\"d\"}}"},
        {"{\"a\":[{\"b\":\"c\"}]}", "{\"a\":[1]}", "{\"a\":[1]}"},
        {"[\"a\",\"b\"]", "[\"c\",\"d\"]", "[\"c\",\"d\"]"},
        {"{\"a\":\"b\"}", "[\"c\"]", "[\"c\"]"},
        {"{\"a\":\"foo\"}", "null", "null"},
        {"{\"a\":\"foo\"}", "\"bar\"", "\"bar\""},
        {"{\"e\":null}", "{\"a\":1}", "{\"e\":null,\"a\":1}"},
        {"[1,2]", "{\"a\":\"b\",\"c\":null}", "{\"a\":\"b\"}"},
        {"{}", "{\"a\":{\"bb\":{\"ccc\":null}}}", "{\"a\":{\"bb\":{}}}"},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        json_error_t jerr;
        json_t *t = json_loads(cases[i][0], JSON_DECODE_ANY, &jerr);
        json_t *p = json_loads(cases[i][1], JSON_DECODE_ANY, &jerr);
        json_t *want = json_loads(cases[i][2], JSON_DECODE_ANY, &jerr);
        json_t *t_before = json_deep_copy(t);
        json_t *got = api_merge_patch(t, p);
        if (!json_equal(got, want))
            fail_msg("case %zu: %s + %s", i, cases[i][0], cases[i][1]);
        /* the inputs are left alone */
        assert_true(json_equal(t, t_before));
        json_decref(t);
        json_decref(p);
        json_decref(want);
        json_decref(t_before);
        json_decref(got);
    }
}

static void test_merge_patch_nested_keeps_siblings(void **state)
{
    (void)state;
    json_t *n = normalised("{\"analysis\":\"response\",\"model\":{\"bearings\":{\"bearing1\":"
                           "{\"delta0\":5e-6,\"ring\":{\"k\":1e7}}}}}");
    assert_near(num_at(n, "model/bearings/bearing1/delta0"), 5e-6, 0);
    assert_near(num_at(n, "model/bearings/bearing1/ring/k"), 1e7, 0);
    /* untouched siblings come from the preset */
    assert_near(num_at(n, "model/bearings/bearing1/ring/m"), 4, 0);
    assert_near(num_at(n, "model/bearings/bearing2/delta0"), 2e-6, 0);
    json_decref(n);
}

/* ---- normalisation and round trip ------------------------------------------ */

static const char FULL_REQUEST[] =
    "{\"analysis\":\"bifurcation\",\"speed\":1800,\"attitude\":\"custom\",\"G\":3.5,"
    "\"rub\":{\"disk1\":true,\"disk2\":false},"
    "\"maneuver\":{\"v\":150,\"sense\":-1,\"custom\":{\"omega\":[0.1,0.2,0.3],"
    "\"alpha\":[0,0.5,0],\"accel\":[1,2,3]}},"
    "\"preset\":\"paper\","
    "\"model\":{\"shaft\":{\"E\":2e11,\"rho\":7800,\"elements\":[{\"L\":0.2,\"R\":0.03,\"r\":0.01},"
    "{\"L\":0.1,\"R\":0.03,\"r\":0},{\"L\":0.1,\"R\":0.03},{\"L\":0.2,\"R\":0.03,\"r\":0}]},"
    "\"disks\":{\"disk1\":{\"node\":3,\"m\":15,\"Id\":0.03,\"Ip\":0.06,\"e\":1e-5,\"phase\":0.5,"
    "\"rub\":{\"delta\":3e-5,\"k_o\":5e7,\"mu\":0.01,\"stator\":{\"x\":1e-6,\"y\":-2e-6}}},"
    "\"disk2\":{\"rub\":{\"stator\":\"axis\"}}},"
    "\"bearings\":{\"bearing2\":{\"type\":\"linear\",\"kxx\":1e8,\"kyy\":2e8,\"cxx\":100,"
    "\"cyy\":200,\"kxy\":5,\"kyx\":-5,\"cxy\":1,\"cyx\":-1},"
    "\"bearing1\":{\"Nb\":9,\"Kb\":5e9,\"delta0\":-1e-6,\"r_i\":0.03,\"R_o\":0.05,"
    "\"ring\":{\"m\":3,\"k\":1e7,\"c\":1e3}}},"
    "\"damping\":{\"alpha\":2,\"beta\":1e-5},\"g\":9.81,\"shaft_gravity\":true},"
    "\"solver\":{\"steps_per_rev\":128,\"transient\":\"auto\",\"transient_revs\":50,"
    "\"record_revs\":32,\"beta\":0.3,"
    "\"gamma\":0.6,\"tol\":1e-9,\"max_iter\":20,\"bound\":0.005},"
    "\"output\":{\"nodes\":[\"disk1\",\"ring1\",\"node3\",\"bearing2\",\"bearing1.ring\"],"
    "\"max_points\":1000,\"spectrum_max_order\":5},"
    "\"sweep\":{\"param\":\"rub.k_o\",\"from\":1e7,\"to\":5e7,\"step\":1e7,"
    "\"continuation\":true,\"dof\":\"ring1.x\"}}";

static void test_every_field_round_trips(void **state)
{
    (void)state;
    json_t *n = normalised(FULL_REQUEST);
    assert_string_equal(str_at(n, "analysis"), "bifurcation");
    assert_near(num_at(n, "speed"), 1800, 0);
    assert_string_equal(str_at(n, "attitude"), "custom");
    assert_near(num_at(n, "G"), 3.5, 0);
    assert_true(json_is_true(at(n, "rub/disk1")));
    assert_true(json_is_false(at(n, "rub/disk2")));
    assert_near(num_at(n, "maneuver/v"), 150, 0);
    assert_int_equal(json_integer_value(at(n, "maneuver/sense")), -1);
    assert_near(num_at(n, "maneuver/custom/omega/2"), 0.3, 0);
    assert_near(num_at(n, "maneuver/custom/alpha/1"), 0.5, 0);
    assert_near(num_at(n, "maneuver/custom/accel/0"), 1, 0);
    /* self-contained: the complete model on no preset */
    assert_string_equal(str_at(n, "preset"), "none");
    assert_near(num_at(n, "model/shaft/E"), 2e11, 0);
    assert_near(num_at(n, "model/shaft/rho"), 7800, 0);
    assert_near(num_at(n, "model/shaft/elements/0/r"), 0.01, 0);
    assert_near(num_at(n, "model/shaft/elements/2/r"), 0, 0);
    assert_near(num_at(n, "model/shaft/elements/3/L"), 0.2, 0);
    assert_int_equal(json_integer_value(at(n, "model/disks/disk1/node")), 3);
    assert_near(num_at(n, "model/disks/disk1/m"), 15, 0);
    assert_near(num_at(n, "model/disks/disk1/Id"), 0.03, 0);
    assert_near(num_at(n, "model/disks/disk1/Ip"), 0.06, 0);
    assert_near(num_at(n, "model/disks/disk1/e"), 1e-5, 0);
    assert_near(num_at(n, "model/disks/disk1/phase"), 0.5, 0);
    assert_near(num_at(n, "model/disks/disk1/rub/delta"), 3e-5, 0);
    assert_near(num_at(n, "model/disks/disk1/rub/k_o"), 5e7, 0);
    assert_near(num_at(n, "model/disks/disk1/rub/mu"), 0.01, 0);
    assert_near(num_at(n, "model/disks/disk1/rub/stator/x"), 1e-6, 0);
    assert_near(num_at(n, "model/disks/disk1/rub/stator/y"), -2e-6, 0);
    assert_string_equal(str_at(n, "model/disks/disk2/rub/stator"), "axis");
    assert_string_equal(str_at(n, "model/bearings/bearing2/type"), "linear");
    assert_near(num_at(n, "model/bearings/bearing2/kxx"), 1e8, 0);
    assert_near(num_at(n, "model/bearings/bearing2/kyy"), 2e8, 0);
    assert_near(num_at(n, "model/bearings/bearing2/cxx"), 100, 0);
    assert_near(num_at(n, "model/bearings/bearing2/cyy"), 200, 0);
    assert_near(num_at(n, "model/bearings/bearing2/kxy"), 5, 0);
    assert_near(num_at(n, "model/bearings/bearing2/kyx"), -5, 0);
    assert_near(num_at(n, "model/bearings/bearing2/cxy"), 1, 0);
    assert_near(num_at(n, "model/bearings/bearing2/cyx"), -1, 0);
    /* the preset's ball members are dropped from a linear bearing */
    assert_null(at(n, "model/bearings/bearing2/Nb"));
    assert_null(at(n, "model/bearings/bearing2/ring"));
    assert_int_equal(json_integer_value(at(n, "model/bearings/bearing1/Nb")), 9);
    assert_near(num_at(n, "model/bearings/bearing1/Kb"), 5e9, 0);
    assert_near(num_at(n, "model/bearings/bearing1/delta0"), -1e-6, 0);
    assert_near(num_at(n, "model/bearings/bearing1/r_i"), 0.03, 0);
    assert_near(num_at(n, "model/bearings/bearing1/R_o"), 0.05, 0);
    assert_near(num_at(n, "model/bearings/bearing1/ring/m"), 3, 0);
    assert_near(num_at(n, "model/bearings/bearing1/ring/k"), 1e7, 0);
    assert_near(num_at(n, "model/bearings/bearing1/ring/c"), 1e3, 0);
    /* alpha and beta replace the zeta pair */
    assert_near(num_at(n, "model/damping/alpha"), 2, 0);
    assert_near(num_at(n, "model/damping/beta"), 1e-5, 0);
    assert_null(at(n, "model/damping/zeta1"));
    assert_near(num_at(n, "model/g"), 9.81, 0);
    assert_true(json_is_true(at(n, "model/shaft_gravity")));
    assert_int_equal(json_integer_value(at(n, "solver/steps_per_rev")), 128);
    assert_string_equal(str_at(n, "solver/transient"), "auto");
    assert_int_equal(json_integer_value(at(n, "solver/transient_revs")), 50);
    assert_int_equal(json_integer_value(at(n, "solver/record_revs")), 32);
    assert_near(num_at(n, "solver/beta"), 0.3, 0);
    assert_near(num_at(n, "solver/gamma"), 0.6, 0);
    assert_near(num_at(n, "solver/tol"), 1e-9, 0);
    assert_int_equal(json_integer_value(at(n, "solver/max_iter")), 20);
    assert_near(num_at(n, "solver/bound"), 0.005, 0);
    assert_int_equal(json_array_size(at(n, "output/nodes")), 5);
    assert_string_equal(str_at(n, "output/nodes/1"), "ring1");
    assert_string_equal(str_at(n, "output/nodes/4"), "bearing1.ring");
    assert_int_equal(json_integer_value(at(n, "output/max_points")), 1000);
    assert_near(num_at(n, "output/spectrum_max_order"), 5, 0);
    assert_string_equal(str_at(n, "sweep/param"), "rub.k_o");
    assert_near(num_at(n, "sweep/from"), 1e7, 0);
    assert_near(num_at(n, "sweep/to"), 5e7, 0);
    assert_near(num_at(n, "sweep/step"), 1e7, 0);
    assert_true(json_is_true(at(n, "sweep/continuation")));
    assert_string_equal(str_at(n, "sweep/dof"), "ring1.x");

    /* the normalised request is a fixed point */
    char *text = json_dumps(n, JSON_COMPACT | JSON_REAL_PRECISION(17));
    json_t *again = normalised(text);
    assert_true(json_equal(n, again));
    free(text);
    json_decref(again);
    json_decref(n);
}

/* Normalising the normalised request changes nothing, also when the
 * model removes preset members (rotord re-creates unfinished jobs from the
 * stored normalised text: it must run the same case) or changes a bearing's
 * type or the damping form. */
static void test_normalisation_is_a_fixed_point(void **state)
{
    (void)state;
    static const char *const cases[] = {
        "{\"analysis\":\"response\",\"model\":{\"disks\":{\"disk2\":null}}}",
        "{\"analysis\":\"response\",\"model\":{\"bearings\":{\"bearing2\":null,"
        "\"b3\":{\"node\":3,\"type\":\"linear\",\"kxx\":1e7,\"kyy\":1e7,\"cxx\":0,\"cyy\":0}}}}",
        "{\"analysis\":\"response\",\"model\":{\"bearings\":{\"bearing1\":{\"type\":\"linear\","
        "\"kxx\":2e7,\"kyy\":2e7,\"cxx\":0,\"cyy\":0}},\"damping\":{\"alpha\":1,\"beta\":1e-5}}}",
    };
    for (size_t k = 0; k < sizeof cases / sizeof cases[0]; k++) {
        json_t *n = normalised(cases[k]);
        char *text = json_dumps(n, JSON_COMPACT | JSON_SORT_KEYS | JSON_REAL_PRECISION(17));
        json_t *again = normalised(text);
        if (!json_equal(n, again))
            fail_msg("case %zu is not a fixed point", k);
        char *h1 = hash_of(cases[k]), *h2 = hash_of(text);
        assert_string_equal(h1, h2);
        free(h1);
        free(h2);
        free(text);
        json_decref(again);
        json_decref(n);
    }
    /* and the removed disk stays removed, without a null left behind */
    json_t *n = normalised(cases[0]);
    assert_null(json_object_get(at(n, "rub"), "disk2"));
    assert_null(json_object_get(at(n, "model/disks"), "disk2"));
    assert_non_null(json_object_get(at(n, "model/disks"), "disk1"));
    json_decref(n);
}

static void test_defaults_filled_per_analysis(void **state)
{
    (void)state;
    json_t *n = normalised("{\"analysis\":\"response\"}");
    assert_near(num_at(n, "speed"), 2400, 0);
    assert_true(json_is_real(at(n, "speed")));
    assert_string_equal(str_at(n, "attitude"), "none");
    assert_near(num_at(n, "G"), 0, 0);
    assert_true(json_is_false(at(n, "rub/disk1")));
    assert_true(json_is_false(at(n, "rub/disk2")));
    assert_near(num_at(n, "maneuver/v"), 200, 0);
    assert_int_equal(json_integer_value(at(n, "maneuver/sense")), 1);
    assert_null(at(n, "maneuver/custom"));   /* only for attitude custom */
    assert_int_equal(json_integer_value(at(n, "solver/steps_per_rev")), 256);
    assert_string_equal(str_at(n, "solver/transient"), "fixed");
    assert_int_equal(json_integer_value(at(n, "solver/transient_revs")), 300);
    assert_int_equal(json_integer_value(at(n, "solver/record_revs")), 128);
    assert_near(num_at(n, "solver/tol"), 1e-10, 0);
    assert_near(num_at(n, "solver/bound"), 1e-2, 0);
    assert_string_equal(str_at(n, "output/nodes/0"), "disk1");
    assert_int_equal(json_integer_value(at(n, "output/max_points")), 4096);
    assert_near(num_at(n, "output/spectrum_max_order"), 10, 0);
    assert_null(at(n, "sweep"));
    assert_near(num_at(n, "model/damping/zeta1"), 0.02, 0);
    json_decref(n);

    n = normalised("{\"analysis\":\"bifurcation\"}");
    assert_string_equal(str_at(n, "sweep/param"), "speed");
    assert_near(num_at(n, "sweep/from"), 500, 0);
    assert_near(num_at(n, "sweep/to"), 3000, 0);
    assert_near(num_at(n, "sweep/step"), 10, 0);
    assert_true(json_is_false(at(n, "sweep/continuation")));
    assert_string_equal(str_at(n, "sweep/dof"), "disk1.y");
    json_decref(n);

    n = normalised("{\"analysis\":\"waterfall\"}");
    assert_string_equal(str_at(n, "sweep/param"), "G");
    assert_int_equal(json_array_size(at(n, "sweep/values")), 4);
    assert_near(num_at(n, "sweep/values/3"), 10, 0);
    json_decref(n);

    n = normalised("{\"analysis\":\"campbell\"}");
    assert_near(num_at(n, "sweep/from"), 0, 0);
    assert_near(num_at(n, "sweep/step"), 50, 0);
    assert_null(at(n, "sweep/max_zeta"));   /* the default 0.5: left out, hash unchanged */
    json_decref(n);
    n = normalised("{\"analysis\":\"campbell\",\"sweep\":{\"max_zeta\":0.9}}");
    assert_near(num_at(n, "sweep/max_zeta"), 0.9, 0);
    json_decref(n);

    n = normalised("{\"analysis\":\"unbalance_response\"}");
    assert_string_equal(str_at(n, "sweep/param"), "speed");
    assert_near(num_at(n, "sweep/from"), 0, 0);
    assert_near(num_at(n, "sweep/to"), 3000, 0);
    assert_near(num_at(n, "sweep/step"), 10, 0);
    json_decref(n);
}

static void test_sweep_task_counts(void **state)
{
    (void)state;
    static const struct {
        const char *req;
        int tasks;
        int sequential;
    } cases[] = {
        {"{\"analysis\":\"bifurcation\"}", 251, 0},
        /* from > to sweeps down */
        {"{\"analysis\":\"bifurcation\",\"sweep\":{\"from\":3000,\"to\":500,\"step\":10,"
         "\"continuation\":true}}", 251, 1},
        {"{\"analysis\":\"bifurcation\",\"sweep\":{\"from\":500,\"to\":505,\"step\":10}}", 1, 0},
        {"{\"analysis\":\"waterfall\"}", 4, 0},
        {"{\"analysis\":\"campbell\"}", 61, 0},
        {"{\"analysis\":\"response\"}", 1, 0},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        api_job *job = NULL;
        char *problem = NULL;
        assert_int_equal(api_job_create(cases[i].req, strlen(cases[i].req), &job, &problem),
                         API_OK);
        assert_int_equal(api_job_task_count(job), cases[i].tasks);
        assert_int_equal(api_job_is_sequential(job), cases[i].sequential);
        api_job_free(job);
    }
    api_job_free(NULL);   /* a no-op */
}

/* ---- hashing --------------------------------------------------------------------- */

static void test_hash_ignores_defaults_order_and_number_form(void **state)
{
    (void)state;
    static const char *const same[] = {
        "{\"analysis\":\"response\"}",
        "{\"solver\":{\"steps_per_rev\":256},\"speed\":2400,\"analysis\":\"response\"}",
        "{\"analysis\":\"response\",\"speed\":2400.0,\"G\":0,\"rub\":{\"disk1\":false}}",
        ("{\"model\":{\"g\":10.0,\"bearings\":{\"bearing1\":{\"Nb\":13.0}}},"
         "\"analysis\":\"response\",\"output\":{\"nodes\":[\"disk1\"]},\"preset\":\"paper\"}"),
        "{\"analysis\":\"response\",\"maneuver\":{\"custom\":{\"omega\":[1,2,3]}}}",
    };
    static const char *const differ[] = {
        "{\"analysis\":\"response\",\"speed\":2401}",
        "{\"analysis\":\"response\",\"rub\":{\"disk1\":true}}",
        "{\"analysis\":\"response\",\"model\":{\"disks\":{\"disk1\":{\"e\":3e-5}}}}",
        "{\"analysis\":\"response\",\"solver\":{\"steps_per_rev\":128}}",
        "{\"analysis\":\"response\",\"output\":{\"nodes\":[\"disk2\"]}}",
    };
    char *ref = hash_of(same[0]);
    assert_int_equal(strlen(ref), 64);
    assert_int_equal(strspn(ref, "0123456789abcdef"), 64);
    for (size_t i = 1; i < sizeof same / sizeof same[0]; i++) {
        char *h = hash_of(same[i]);
        if (strcmp(h, ref) != 0)
            fail_msg("hash differs for %s", same[i]);
        free(h);
    }
    for (size_t i = 0; i < sizeof differ / sizeof differ[0]; i++) {
        char *h = hash_of(differ[i]);
        if (strcmp(h, ref) == 0)
            fail_msg("hash equal for %s", differ[i]);
        free(h);
    }
    free(ref);
}

static void test_hash_is_sha256_of_canonical(void **state)
{
    (void)state;
    char hex[65];
    /* FIPS 180-2 test vector */
    assert_int_equal(api_sha256_hex("abc", 3, hex), 0);
    assert_string_equal(hex, "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
    api_job *job = NULL;
    char *problem = NULL;
    const char *req = "{\"analysis\":\"response\"}";
    assert_int_equal(api_job_create(req, strlen(req), &job, &problem), API_OK);
    const char *c = api_job_canonical(job);
    assert_int_equal(api_sha256_hex(c, strlen(c), hex), 0);
    assert_string_equal(hex, api_job_hash(job));
    /* canonical = sorted keys, compact */
    const char *head = "{\"G\":0.0,\"analysis\":\"response\",";
    assert_true(strncmp(c, head, strlen(head)) == 0);
    api_job_free(job);
}

/* ---- bad requests --------------------------------------------------------------- */

typedef struct bad_case {
    const char *req;
    const char *pointer;
    const char *message;   /* a substring of the message */
} bad_case;

#define R(x) "{\"analysis\":\"response\"," x "}"
#define B(x) "{\"analysis\":\"bifurcation\"," x "}"
#define M(x) R("\"model\":" x)
#define F(x) "{\"analysis\":\"response\",\"preset\":\"friswell-coaxial\",\"model\":{" x "}}"

static const bad_case BAD[] = {
    {"{}", "/analysis", "required"},
    {"{\"analysis\":\"foo\"}", "/analysis", "must be one of: response, bifurcation"},
    {R("\"speed\":0"), "/speed", "must be a number in (0, 20000]"},
    {R("\"speed\":20001"), "/speed", "must be a number in (0, 20000]"},
    {R("\"speed\":\"fast\""), "/speed", "must be a number"},
    {R("\"sped\":2400"), "/sped", "unknown field"},
    {R("\"attitude\":\"loop\""), "/attitude", "must be one of: none, pitch, yaw, roll, custom"},
    {R("\"G\":-1"), "/G", "must be a number in [0, 50]"},
    {R("\"G\":51"), "/G", "must be a number in [0, 50]"},
    {R("\"rub\":{\"disk3\":true}"), "/rub/disk3", "not a disk of the model"},
    {R("\"rub\":{\"disk1\":1}"), "/rub/disk1", "must be true or false"},
    {R("\"rub\":[true]"), "/rub", "must be an object"},
    {R("\"maneuver\":{\"v\":0}"), "/maneuver/v", "must be a number > 0"},
    {R("\"maneuver\":{\"sense\":0}"), "/maneuver/sense", "must be 1 or -1"},
    {R("\"maneuver\":{\"sense\":2}"), "/maneuver/sense", "must be 1 or -1"},
    {R("\"maneuver\":{\"custom\":{\"omega\":[1,2]}}"), "/maneuver/custom/omega",
     "must be an array of 3 numbers"},
    {R("\"maneuver\":{\"custom\":{\"alpha\":[1,\"x\",3]}}"), "/maneuver/custom/alpha/1",
     "must be a finite number"},
    {R("\"maneuver\":{\"speed\":1}"), "/maneuver/speed", "unknown field"},
    {R("\"preset\":\"other\""), "/preset", "must be one of: paper"},
    {M("[]"), "/model", "must be an object"},
    {M("{\"shaft\":{\"E\":-1}}"), "/model/shaft/E", "must be a number > 0"},
    {M("{\"shaft\":{\"elements\":[]}}"), "/model/shaft/elements", "1..256"},
    {M("{\"shaft\":{\"elements\":[{\"L\":0,\"R\":0.025}]}}"), "/model/shaft/elements/0/L",
     "must be a number > 0"},
    {M("{\"shaft\":{\"elements\":[{\"L\":0.1,\"R\":0.02,\"r\":0.03},{\"L\":0.1,\"R\":0.02},"
       "{\"L\":0.1,\"R\":0.02},{\"L\":0.1,\"R\":0.02}]}}"),
     "/model/shaft/elements/0/r", "must be < R"},
    {M("{\"shaft\":{\"rho\":null}}"), "/model/shaft/rho", "required"},
    {M("{\"disks\":{\"disk1\":{\"node\":9}}}"), "/model/disks/disk1/node",
     "must be an integer in 1..5"},
    {M("{\"disks\":{\"disk1\":{\"m\":-1}}}"), "/model/disks/disk1/m", "must be a number >= 0"},
    {M("{\"disks\":{\"disk1\":{\"rub\":{\"stator\":\"moon\"}}}}"),
     "/model/disks/disk1/rub/stator", "must be \"rest\", \"axis\" or an object"},
    {M("{\"disks\":{\"disk1\":{\"rub\":{\"mu\":-0.1}}}}"), "/model/disks/disk1/rub/mu",
     ">= 0"},
    {M("{\"disks\":{\"disk1\":{\"color\":\"red\"}}}"), "/model/disks/disk1/color",
     "unknown field"},
    {M("{\"disks\":{\"d.1\":{\"node\":3,\"m\":1,\"Id\":0,\"Ip\":0}}}"), "/model/disks/d.1",
     "name must be"},
    {M("{\"disks\":{\"a/b~c\":{\"node\":3,\"m\":1,\"Id\":0,\"Ip\":0,\"x\":1}}}"),
     "/model/disks/a~1b~0c/x", "unknown field"},
    {M("{\"disks\":{\"disk3\":{\"node\":3}}}"), "/model/disks/disk3/m", "required"},
    {M("{\"bearings\":{\"bearing1\":{\"Nb\":65}}}"), "/model/bearings/bearing1/Nb",
     "must be an integer in 1..64"},
    {M("{\"bearings\":{\"bearing1\":{\"Kb\":0}}}"), "/model/bearings/bearing1/Kb",
     "must be a number > 0"},
    {M("{\"bearings\":{\"bearing1\":{\"delta0\":-1e-3}}}"), "/model/bearings/bearing1/delta0",
     "must be a number >= -0.0001"},
    {M("{\"bearings\":{\"bearing1\":{\"type\":\"magnetic\"}}}"), "/model/bearings/bearing1/type",
     "must be one of: ball, linear"},
    {M("{\"bearings\":{\"bearing1\":{\"type\":\"linear\",\"kxx\":1,\"kyy\":1,\"cxx\":1,"
       "\"cyy\":1,\"Nb\":13}}}"),
     "/model/bearings/bearing1/Nb", "only for ball bearings"},
    {M("{\"bearings\":{\"bearing1\":{\"type\":\"linear\"}}}"), "/model/bearings/bearing1/kxx",
     "required"},
    {M("{\"bearings\":{\"bearing1\":{\"ring\":{\"m\":0}}}}"), "/model/bearings/bearing1/ring/m",
     "must be a number > 0"},
    {M("{\"bearings\":{\"bearing1\":{\"R_o\":0.01}}}"), "/model/bearings/bearing1/R_o",
     "must be > r_i"},
    {M("{\"bearings\":{\"bearing1\":null,\"bearing2\":null}}"), "/model/bearings",
     "must have 1..16 bearings"},
    {M("{\"bearings\":{\"disk1\":{\"node\":3,\"type\":\"linear\",\"kxx\":1,\"kyy\":1,\"cxx\":1,"
       "\"cyy\":1}}}"),
     "/model/bearings/disk1", "name already used by a disk"},
    {M("{\"damping\":{\"alpha\":1}}"), "/model/damping/beta", "required with alpha"},
    {M("{\"damping\":{\"zeta1\":-0.1}}"), "/model/damping/zeta1", "must be a number in [0, 1)"},
    {M("{\"g\":-10}"), "/model/g", "must be a number >= 0"},
    {M("{\"shaft_gravity\":1}"), "/model/shaft_gravity", "must be true or false"},
    {M("{\"mass\":1}"), "/model/mass", "unknown field"},
    {M("{\"disks\":{\"disk1\":{\"node\":\"two\"}}}"), "/model/disks/disk1/node",
     "must be an integer in 1..5"},
    {R("\"solver\":{\"steps_per_rev\":15}"), "/solver/steps_per_rev",
     "must be an integer in 16..4096"},
    {R("\"solver\":{\"steps_per_rev\":256.5}"), "/solver/steps_per_rev",
     "must be an integer in 16..4096"},
    {R("\"solver\":{\"transient_revs\":-1}"), "/solver/transient_revs",
     "must be an integer in 0..100000"},
    {R("\"solver\":{\"record_revs\":4}"), "/solver/record_revs", "must be an integer in 8..4096"},
    {R("\"solver\":{\"beta\":0.6}"), "/solver/beta", "must be a number in (0, 0.5]"},
    {R("\"solver\":{\"gamma\":0.4}"), "/solver/gamma", "must be a number in [0.5, 1]"},
    {R("\"solver\":{\"tol\":0}"), "/solver/tol", "must be a number in [1e-15, 0.001]"},
    {R("\"solver\":{\"max_iter\":0}"), "/solver/max_iter", "must be an integer in 1..1000"},
    {R("\"solver\":{\"bound\":2}"), "/solver/bound", "must be a number in (0, 1]"},
    {R("\"output\":{\"nodes\":[]}"), "/output/nodes", "must be an array of 1..16 node names"},
    {R("\"output\":{\"nodes\":[\"disk9\"]}"), "/output/nodes/0", "not a node of the model"},
    {R("\"output\":{\"nodes\":[\"node6\"]}"), "/output/nodes/0", "not a node of the model"},
    {R("\"output\":{\"nodes\":[\"disk1\",\"disk1\"]}"), "/output/nodes/1", "duplicate node"},
    {R("\"output\":{\"max_points\":10}"), "/output/max_points",
     "must be an integer in 16..1000000"},
    {R("\"output\":{\"spectrum_max_order\":0}"), "/output/spectrum_max_order",
     "must be a number in (0, 1000]"},
    {R("\"sweep\":{}"), "/sweep", "not allowed for analysis response"},
    {B("\"sweep\":{\"from\":500,\"to\":600,\"step\":0}"), "/sweep/step", "must be a number > 0"},
    {B("\"sweep\":{\"from\":500,\"to\":600}"), "/sweep/step", "required"},
    {B("\"sweep\":{\"from\":500,\"values\":[1]}"), "/sweep/values", "not allowed with from"},
    {B("\"sweep\":{\"from\":1,\"to\":3000,\"step\":1}"), "/sweep",
     "3000 points exceed the limit of 2000"},
    {B("\"sweep\":{\"param\":\"foo\"}"), "/sweep/param", "not speed, G, maneuver.v"},
    {B("\"sweep\":{\"param\":\"G\"}"), "/sweep", "from, to and step, or values, required"},
    {"{\"analysis\":\"campbell\",\"sweep\":{\"param\":\"G\",\"values\":[1]}}", "/sweep/param",
     "must be speed for campbell"},
    {B("\"sweep\":{\"max_zeta\":0.9}"), "/sweep/max_zeta", "only for analysis campbell"},
    {"{\"analysis\":\"campbell\",\"sweep\":{\"max_zeta\":1.5}}", "/sweep/max_zeta",
     "must be a number in (0, 1]"},
    {"{\"analysis\":\"unbalance_response\",\"sweep\":{\"param\":\"G\",\"values\":[1]}}",
     "/sweep/param", "must be speed for unbalance_response"},
    {"{\"analysis\":\"unbalance_response\",\"sweep\":{\"continuation\":true}}",
     "/sweep/continuation", "not for unbalance_response"},
    {"{\"analysis\":\"unbalance_response\",\"model\":{\"disks\":{\"disk1\":{\"e\":0},"
     "\"disk2\":{\"e\":0}}}}", "/model/disks", "needs an unbalanced disk"},
    {"{\"analysis\":\"unbalance_response\",\"output\":{\"lyapunov\":2}}", "/output/lyapunov",
     "only for analysis response, bifurcation or regime_map"},
    {B("\"sweep\":{\"dof\":\"disk1.z\"}"), "/sweep/dof", "must be <node>.x or <node>.y"},
    {B("\"sweep\":{\"dof\":\"disk7.y\"}"), "/sweep/dof", "not a node of the model"},
    {B("\"sweep\":{\"values\":[100,\"a\"]}"), "/sweep/values/1", "must be a finite number"},
    {B("\"sweep\":{\"values\":[]}"), "/sweep/values", "must be an array of 1..2000 numbers"},
    {B("\"sweep\":{\"from\":0,\"to\":100,\"step\":10}"), "/sweep/from",
     "must be a number in (0, 20000] for param speed"},
    {B("\"sweep\":{\"param\":\"rub.k_o\",\"values\":[1e7,-1]}"), "/sweep/values/1",
     "must be a number >= 0"},
    {B("\"sweep\":{\"param\":\"disks.disk1.node\",\"values\":[1]}"), "/sweep/param",
     "not a parameter that can be swept"},
    {B("\"sweep\":{\"param\":\"shaft.elements.0.r\",\"values\":[0.03]}"), "/sweep",
     "at value 0.03"},
    {B("\"sweep\":{\"continuation\":\"yes\"}"), "/sweep/continuation", "must be true or false"},
    {B("\"solver\":{\"transient_revs\":100000,\"steps_per_rev\":4096}"), "/sweep",
     "exceed the cap of 1000000000 time steps per job"},
    {R("\"solver\":{\"record_revs\":4096,\"steps_per_rev\":4096},"
       "\"output\":{\"nodes\":[\"disk1\",\"disk2\"]}"),
     "/solver", "recorded samples"},
    /* several shafts (docs/model.md s12) */
    {F("\"bearings\":{\"b1\":{\"node\":12}}"), "/model/bearings/b1/node",
     "must be an integer in 1..8"},
    {F("\"bearings\":{\"b3\":{\"between\":[{\"shaft\":\"inner\",\"node\":6},"
       "{\"shaft\":\"inner\",\"node\":8}]}}"),
     "/model/bearings/b3/between", "two different shafts"},
    {F("\"bearings\":{\"b2\":null,\"b3\":null}"), "/model/shafts/outer",
     "not supported"},
    {F("\"shafts\":{\"outer\":{\"speed_ratio\":0}}"), "/model/shafts/outer/speed_ratio",
     "must not be 0"},
    {F("\"disks\":{\"d9\":{\"node\":2,\"m\":1,\"Id\":0,\"Ip\":0}}"),
     "/model/disks/d9/shaft", "required: the model has 2 shafts"},
    {F("\"disks\":{\"d9\":{\"shaft\":\"middle\",\"node\":2,\"m\":1,\"Id\":0,"
       "\"Ip\":0}}"),
     "/model/disks/d9/shaft", "not a shaft of the model"},
    {"{\"analysis\":\"response\",\"preset\":\"friswell-coaxial\",\"output\":"
     "{\"nodes\":[\"node3\"]}}", "/output/nodes/0", "name the node <shaft>.nodeN"},
    {M("{\"shafts\":{\"x\":{\"E\":1,\"rho\":1,\"elements\":[{\"L\":1,\"R\":1}]}}}"),
     "/model/shafts", "not both"},
    {R("\"rub\":{\"disk1\":true},\"model\":{\"disks\":{\"disk1\":{\"rub\":null}}}"),
     "/rub/disk1", "has no rub parameters"},
    {R("\"model\":{\"bearings\":{\"bearing1\":{\"ring\":{\"k\":0}}}}"),
     "/model/bearings/bearing1/ring/k", "without support"},
    {R("\"preset\":\"none\""), "/model/shafts", "required"},
    {R("\"model\":{\"bearings\":{\"bearing1\":{\"type\":\"roller\"}}}"),
     "/model/bearings/bearing1/type", "must be one of: ball, linear"},
    {R("\"model\":{\"bearings\":{\"bearing2\":null}}"), "/model/shaft",
     "not supported in x: a shaft needs bearings at two or more distinct nodes"},
    {R("\"model\":{\"disks\":{\"disk1\":{\"rub\":{\"delta\":null}}}}"),
     "/model/disks/disk1/rub/delta", "required"},
    {R("\"model\":{\"disks\":{\"disk1\":{\"rub\":{\"k_o\":null}}}}"),
     "/model/disks/disk1/rub/k_o", "required"},
    /* regime maps */
    {"{\"analysis\":\"regime_map\"}", "/sweep/x", "required"},
    {"{\"analysis\":\"regime_map\",\"sweep\":{\"x\":{\"param\":\"speed\",\"values\":[1]},"
     "\"y\":{\"values\":[1]}}}", "/sweep/y/param", "required"},
    {"{\"analysis\":\"regime_map\",\"sweep\":{\"x\":{\"param\":\"speed\",\"from\":1,"
     "\"to\":2000,\"step\":1},\"y\":{\"param\":\"G\",\"from\":0,\"to\":3,\"step\":1}}}",
     "/sweep", "cells exceed the limit of 4096"},
    {"{\"analysis\":\"regime_map\",\"sweep\":{\"x\":{\"param\":\"G\",\"values\":[1]},"
     "\"y\":{\"param\":\"G\",\"values\":[2]}}}", "/sweep/y/param", "must differ"},
    {"{\"analysis\":\"regime_map\",\"sweep\":{\"param\":\"speed\"}}", "/sweep/param",
     "unknown field"},
    {R("\"solver\":{\"transient\":\"quick\"}"), "/solver/transient",
     "must be one of: fixed, auto"},
    {"[]", "", "must be an object"},
    {"{\"analysis\":\"response\",\"analysis\":\"response\"}", "", "duplicate"},
    {"{\"analysis\":", "", "line 1 column"},
};

static void test_bad_requests_name_the_field(void **state)
{
    (void)state;
    size_t n = sizeof BAD / sizeof BAD[0];
    assert_true(n >= 30);
    for (size_t i = 0; i < n; i++) {
        api_job *job = NULL;
        char *problem = NULL;
        api_status st = api_job_create(BAD[i].req, strlen(BAD[i].req), &job, &problem);
        if (st != API_EINVALID)
            fail_msg("case %zu accepted: %s", i, BAD[i].req);
        assert_null(job);
        json_error_t jerr;
        json_t *doc = json_loads(problem, 0, &jerr);
        assert_non_null(doc);
        assert_string_equal(str_at(doc, "type"), "urn:rotord:invalid-request");
        assert_string_equal(str_at(doc, "title"), "Invalid request");
        assert_int_equal(json_integer_value(at(doc, "status")), 400);
        int found = 0;
        json_t *errors = json_object_get(doc, "errors"), *item;
        size_t k;
        json_array_foreach(errors, k, item) {
            const char *p = json_string_value(json_object_get(item, "pointer"));
            const char *msg = json_string_value(json_object_get(item, "message"));
            if (p && msg && strcmp(p, BAD[i].pointer) == 0 && strstr(msg, BAD[i].message) &&
                msg[0])
                found = 1;
        }
        if (!found)
            fail_msg("case %zu: %s\nwant %s: %s\ngot %s", i, BAD[i].req, BAD[i].pointer,
                     BAD[i].message, problem);
        json_decref(doc);
        free(problem);
    }
}

/* A request api_job_create refuses (400): its problem document, parsed
 * (the text in *problem); the caller frees both. */
static json_t *refused(const char *req, char **problem)
{
    api_job *job = NULL;
    assert_int_equal(api_job_create(req, strlen(req), &job, problem), API_EINVALID);
    json_error_t jerr;
    return json_loads(*problem, 0, &jerr);
}

static void test_every_bad_field_is_reported(void **state)
{
    (void)state;
    const char *req = "{\"analysis\":\"response\",\"speed\":-1,\"G\":99,"
                      "\"solver\":{\"steps_per_rev\":1,\"tol\":1},"
                      "\"model\":{\"disks\":{\"disk1\":{\"m\":-1}}},\"extra\":0}";
    static const char *const want[] = {"/speed", "/G", "/solver/steps_per_rev", "/solver/tol",
                                       "/model/disks/disk1/m", "/extra"};
    char *problem = NULL;
    json_t *doc = refused(req, &problem);
    json_t *errors = json_object_get(doc, "errors");
    assert_int_equal(json_array_size(errors), 6);
    for (size_t i = 0; i < 6; i++) {
        int found = 0;
        size_t k;
        json_t *item;
        json_array_foreach(errors, k, item) found |=
            strcmp(json_string_value(json_object_get(item, "pointer")), want[i]) == 0;
        if (!found)
            fail_msg("%s not reported: %s", want[i], problem);
    }
    json_decref(doc);
    free(problem);
}

/* A wrong bearing type is one error: the members that only a type would
 * need are not reported on top of it. */
static void test_wrong_bearing_type_is_one_error(void **state)
{
    (void)state;
    const char *req = "{\"analysis\":\"response\",\"model\":{\"bearings\":{\"bearing1\":"
                      "{\"type\":\"roller\"}}}}";
    char *problem = NULL;
    json_t *doc = refused(req, &problem);
    json_t *errors = json_object_get(doc, "errors");
    if (json_array_size(errors) != 1)
        fail_msg("want one error: %s", problem);
    assert_string_equal(json_string_value(json_object_get(json_array_get(errors, 0), "pointer")),
                        "/model/bearings/bearing1/type");
    json_decref(doc);
    free(problem);
}

/* model.shaft.beam reaches the core: the paper rotor's modes at rest are
 * lower on Timoshenko elements (shear adds flexibility), each of them, and
 * the summary says which element the shaft has. */
static json_t *run_all(api_job *job);
static void test_timoshenko_through_the_request(void **state)
{
    (void)state;
    double f[2][4];
    for (int b = 0; b < 2; b++) {
        char req[256];
        snprintf(req, sizeof req,
                 "{\"analysis\":\"campbell\",\"sweep\":{\"values\":[0]},"
                 "\"model\":{\"shaft\":{\"beam\":\"%s\",\"nu\":0.3}}}",
                 b ? "timoshenko" : "rayleigh");
        api_job *job = NULL;
        char *problem = NULL;
        assert_int_equal(api_job_create(req, strlen(req), &job, &problem), API_OK);
        char *sum = api_job_summary(job);
        assert_true((strstr(sum, "Timoshenko") != NULL) == b);
        free(sum);
        json_t *doc = run_all(job);
        json_t *modes = at(doc, "campbell/modes");
        assert_true(json_array_size(modes) >= 4);
        for (int k = 0; k < 4; k++)
            f[b][k] = json_real_value(json_array_get(
                json_object_get(json_array_get(modes, (size_t)k), "freq"), 0));
        json_decref(doc);
        api_job_free(job);
    }
    print_message("measured: modes at rest [rad/s] Rayleigh %.2f %.2f %.2f %.2f, "
                  "Timoshenko %.2f %.2f %.2f %.2f\n",
                  f[0][0], f[0][1], f[0][2], f[0][3], f[1][0], f[1][1], f[1][2], f[1][3]);
    for (int k = 0; k < 4; k++)
        assert_true(f[1][k] < f[0][k] * (1 - 1e-5));
}

static void test_bad_analysis_reports_only_itself(void **state)
{
    (void)state;
    /* the sweep is neither allowed nor refused until the analysis is known */
    const char *req = "{\"analysis\":\"bifurcaton\",\"sweep\":{\"param\":\"G\",\"values\":[1]}}";
    char *problem = NULL;
    json_t *doc = refused(req, &problem);
    assert_int_equal(json_array_size(json_object_get(doc, "errors")), 1);
    assert_string_equal(str_at(doc, "errors/0/pointer"), "/analysis");
    json_decref(doc);
    free(problem);
}

static void test_pointer_escapes_tilde_and_slash(void **state)
{
    (void)state;
    char p[API_PTR_LEN];
    api_ptr_key(p, "/rub", "a/b~c");
    assert_string_equal(p, "/rub/a~1b~0c");
    api_ptr_key(p, "", "x");
    assert_string_equal(p, "/x");
    api_ptr_index(p, "/output/nodes", 3);
    assert_string_equal(p, "/output/nodes/3");
}

/* ---- runs ----------------------------------------------------------------------- */

static void test_response_result_document(void **state)
{
    (void)state;
    const char *req = "{\"analysis\":\"response\",\"rub\":{\"disk1\":true},"
                      "\"solver\":{\"steps_per_rev\":64,\"transient_revs\":10,\"record_revs\":16},"
                      "\"output\":{\"nodes\":[\"disk1\",\"ring1\"],\"max_points\":100,"
                      "\"spectrum_max_order\":3}}";
    api_job *job = NULL;
    char *problem = NULL, *result = NULL;
    assert_int_equal(api_job_create(req, strlen(req), &job, &problem), API_OK);
    assert_int_equal(api_job_run_task(job, 0, NULL, NULL, NULL), API_OK);
    assert_int_equal(api_job_result(job, 0.5, &result, &problem), API_OK);
    json_error_t jerr;
    json_t *doc = json_loads(result, 0, &jerr);
    assert_non_null(doc);
    assert_string_equal(str_at(doc, "schema"), "rotor-result/1");
    assert_string_equal(str_at(doc, "request_hash"), api_job_hash(job));
    assert_int_equal(json_integer_value(at(doc, "model/dof")), 24);
    assert_non_null(at(doc, "model/static/bearing1.ring/y"));
    /* 1024 samples, max 100 points: every 11th, 94 points */
    assert_int_equal(json_array_size(at(doc, "orbit/0/t")), 94);
    assert_int_equal(json_array_size(at(doc, "orbit/1/x")), 94);
    assert_string_equal(str_at(doc, "orbit/1/node"), "ring1");
    double p2p = num_at(doc, "orbit/0/stats/y/p2p");
    assert_near(p2p, num_at(doc, "orbit/0/stats/y/max") - num_at(doc, "orbit/0/stats/y/min"),
                        1e-18);
    /* orders up to 3 at 1/16 order spacing: 49 bins */
    json_t *order = at(doc, "spectrum/0/order");
    assert_int_equal(json_array_size(order), 49);
    assert_true(num_at(doc, "spectrum/0/order/48") <= 3 + 1e-9);
    assert_int_equal(json_array_size(at(doc, "poincare/0/x")), 16);
    assert_non_null(at(doc, "rub/disk1/contact_fraction"));
    assert_null(at(doc, "rub/disk2"));
    assert_near(num_at(doc, "stats/wall_s"), 0.5, 0);
    assert_true(num_at(doc, "stats/steps") >= 26 * 64);
    assert_null(at(doc, "bifurcation"));
    json_decref(doc);
    free(result);
    api_job_free(job);
}

static void test_diverging_run_fails_with_problem(void **state)
{
    (void)state;
    /* mu = 0.1 is past the dry-friction backward-whirl threshold
     * (docs/model.md s5): the run must end failed, saying so */
    const char *req = "{\"analysis\":\"response\",\"rub\":{\"disk1\":true,\"disk2\":true},"
                      "\"model\":{\"disks\":{\"disk1\":{\"rub\":{\"mu\":0.1}},"
                      "\"disk2\":{\"rub\":{\"mu\":0.1}}}},"
                      "\"solver\":{\"steps_per_rev\":64,\"transient_revs\":200}}";
    api_job *job = NULL;
    char *problem = NULL, *result = NULL;
    assert_int_equal(api_job_create(req, strlen(req), &job, &problem), API_OK);
    assert_int_equal(api_job_run_task(job, 0, NULL, NULL, NULL), API_EFAILED);
    assert_int_equal(api_job_result(job, 0, &result, &problem), API_EFAILED);
    assert_null(result);
    json_error_t jerr;
    json_t *doc = json_loads(problem, 0, &jerr);
    assert_string_equal(str_at(doc, "type"), "urn:rotord:run-failed");
    assert_int_equal(json_integer_value(at(doc, "status")), 422);
    assert_string_equal(str_at(doc, "cause"), "diverged");
    assert_true(num_at(doc, "t") > 0);
    assert_near(num_at(doc, "speed"), 2400, 0);
    assert_string_equal(str_at(doc, "whirl"), "backward");
    json_decref(doc);
    free(problem);
    api_job_free(job);
}

/* A rotor its bearings do not hold (zero stiffness) is refused when it is
 * validated, with a problem that names the unsupported shaft and says why,
 * not with a Newton failure after the job ran; and a sweep has no result
 * before its tasks ran. */
static void test_unsupported_rotor_is_a_bad_request(void **state)
{
    (void)state;
    const char *req = "{\"analysis\":\"bifurcation\",\"sweep\":{\"values\":[1000,2000]},"
                      "\"model\":{\"bearings\":{\"bearing1\":{\"type\":\"linear\",\"kxx\":0,"
                      "\"kyy\":0,\"cxx\":0,\"cyy\":0},\"bearing2\":{\"type\":\"linear\","
                      "\"kxx\":0,\"kyy\":0,\"cxx\":0,\"cyy\":0}}}}";
    api_job *job = NULL;
    char *problem = NULL, *result = NULL;
    assert_int_equal(api_job_create(req, strlen(req), &job, &problem), API_EINVALID);
    assert_non_null(strstr(problem, "\"/model/shaft\""));
    assert_non_null(strstr(problem, "not supported"));
    free(problem);
    problem = NULL;
    const char *ok = "{\"analysis\":\"bifurcation\",\"sweep\":{\"values\":[1000,2000]}}";
    assert_int_equal(api_job_create(ok, strlen(ok), &job, &problem), API_OK);
    assert_int_equal(api_job_task_count(job), 2);
    assert_int_equal(api_job_result(job, 0, &result, &problem), API_EFAILED);
    assert_null(result);
    free(problem);
    api_job_free(job);
}

static void test_waterfall_sweep_result(void **state)
{
    (void)state;
    const char *req = "{\"analysis\":\"waterfall\",\"sweep\":{\"dof\":\"disk2.x\"},"
                      "\"solver\":{\"steps_per_rev\":32,\"transient_revs\":5,\"record_revs\":8}}";
    api_job *job = NULL;
    char *problem = NULL, *result = NULL;
    assert_int_equal(api_job_create(req, strlen(req), &job, &problem), API_OK);
    for (int i = api_job_task_count(job) - 1; i >= 0; i--)   /* any order */
        assert_int_equal(api_job_run_task(job, i, NULL, NULL, NULL), API_OK);
    assert_int_equal(api_job_result(job, 0, &result, &problem), API_OK);
    json_error_t jerr;
    json_t *doc = json_loads(result, 0, &jerr);
    assert_string_equal(str_at(doc, "waterfall/param"), "G");
    assert_int_equal(json_array_size(at(doc, "waterfall/values")), 4);
    assert_int_equal(json_array_size(at(doc, "waterfall/amp_x")), 4);
    assert_null(at(doc, "waterfall/amp_y"));
    assert_int_equal(json_array_size(at(doc, "waterfall/failures")), 0);
    assert_int_equal(json_array_size(at(doc, "waterfall/order")),
                     json_array_size(at(doc, "waterfall/amp_x/0")));
    json_decref(doc);
    free(result);
    api_job_free(job);
}

/* Runs every task of job in order and returns its result document. */
static json_t *run_all(api_job *job)
{
    for (int i = 0; i < api_job_task_count(job); i++)
        assert_int_equal(api_job_run_task(job, i, NULL, NULL, NULL), API_OK);
    char *result = NULL, *problem = NULL;
    assert_int_equal(api_job_result(job, 0, &result, &problem), API_OK);
    json_error_t jerr;
    json_t *doc = json_loads(result, 0, &jerr);
    free(result);
    assert_non_null(doc);
    return doc;
}

/* The unbalance response's conventions, on the paper rotor on isotropic
 * linear bearings: the forward unbalance (F_x = m e w^2 cos(wt + phi),
 * F_y = m e w^2 sin(wt + phi)) drives a circular forward orbit: x and y of
 * equal amplitude, y a quarter turn behind x, major = minor, whirl index
 * +1 (tests/e2e/test_reference_codes.py checks the amplitudes against
 * another code). */
static void test_unbalance_response_orbit_conventions(void **state)
{
    (void)state;
    const char *req = "{\"analysis\":\"unbalance_response\",\"model\":{\"bearings\":{"
                      "\"bearing1\":{\"type\":\"linear\",\"kxx\":2e7,\"kyy\":2e7,\"cxx\":300,"
                      "\"cyy\":300},\"bearing2\":{\"type\":\"linear\",\"kxx\":2e7,\"kyy\":2e7,"
                      "\"cxx\":300,\"cyy\":300}}},\"sweep\":{\"values\":[200,700,2400]},"
                      "\"output\":{\"nodes\":[\"disk1\",\"bearing2\"]}}";
    api_job *job = NULL;
    char *problem = NULL;
    assert_int_equal(api_job_create(req, strlen(req), &job, &problem), API_OK);
    assert_int_equal(api_job_task_count(job), 3);
    json_t *doc = run_all(job);
    assert_int_equal(json_array_size(at(doc, "unbalance_response/lines")), 1);
    assert_string_equal(str_at(doc, "unbalance_response/lines/0/label"), "1x");
    assert_string_equal(str_at(doc, "unbalance_response/lines/0/nodes/1/node"), "bearing2");
    for (int k = 0; k < 2; k++)
        for (int i = 0; i < 3; i++) {
            char p[128];
#define U(key) (snprintf(p, sizeof p, "unbalance_response/lines/0/nodes/%d/%s/%d", k, key, i), \
                num_at(doc, p))
            double xa = U("x_amp"), ya = U("y_amp"), xp = U("x_phase"), yp = U("y_phase");
            double dp = remainder(xp - yp - M_PI / 2, 2 * M_PI);
            if (fabs(xa - ya) > 1e-9 * xa || fabs(dp) > 1e-9 || fabs(U("major") - xa) > 1e-9 * xa ||
                fabs(U("minor") - xa) > 1e-9 * xa || fabs(U("whirl_index") - 1) > 1e-9)
                fail_msg("node %d speed %d: x %.6g %.6g, y %.6g %.6g, major %.6g minor %.6g "
                         "whirl %.9g", k, i, xa, xp, ya, yp, U("major"), U("minor"),
                         U("whirl_index"));
#undef U
        }
    json_decref(doc);
    api_job_free(job);
}


/* A regime map (issue 14): cells are tasks, x fastest; each cell is the
 * same run as the one-point bifurcation at its (x, y), bitwise (its label
 * and p2p); with continuation the tasks are the rows, independent of each
 * other; the normalised request is a fixed point. */
static void test_regime_map_cells_are_the_bifurcation_points(void **state)
{
    (void)state;
    const char *map = "{\"analysis\":\"regime_map\",\"attitude\":\"pitch\","
                      "\"rub\":{\"disk1\":true,\"disk2\":true},"
                      "\"solver\":{\"transient_revs\":20,\"record_revs\":16},"
                      "\"sweep\":{\"x\":{\"param\":\"speed\",\"values\":[1200,2400,1800]},"
                      "\"y\":{\"param\":\"G\",\"from\":0,\"to\":4,\"step\":4}}}";
    api_job *job = NULL;
    char *problem = NULL;
    assert_int_equal(api_job_create(map, strlen(map), &job, &problem), API_OK);
    assert_int_equal(api_job_task_count(job), 6);
    assert_false(api_job_is_sequential(job));
    json_t *doc = run_all(job);
    json_t *reg = at(doc, "regime_map/regime"), *p2p = at(doc, "regime_map/p2p");
    assert_int_equal(json_array_size(reg), 2);
    assert_int_equal(json_array_size(json_array_get(reg, 0)), 3);
    static const double xs[3] = {1200, 2400, 1800}, ys[2] = {0, 4};
    for (int iy = 0; iy < 2; iy++)
        for (int ix = 0; ix < 3; ix++) {
            char one[512];
            snprintf(one, sizeof one,
                     "{\"analysis\":\"bifurcation\",\"attitude\":\"pitch\",\"G\":%g,"
                     "\"rub\":{\"disk1\":true,\"disk2\":true},"
                     "\"solver\":{\"transient_revs\":20,\"record_revs\":16},"
                     "\"sweep\":{\"values\":[%g]}}",
                     ys[iy], xs[ix]);
            api_job *bj = NULL;
            assert_int_equal(api_job_create(one, strlen(one), &bj, &problem), API_OK);
            json_t *bd = run_all(bj);
            const char *want = json_string_value(json_array_get(at(bd, "bifurcation/regime"), 0));
            double want_p2p = json_real_value(json_array_get(at(bd, "bifurcation/p2p"), 0));
            const char *got = json_string_value(json_array_get(json_array_get(reg, iy), ix));
            double got_p2p = json_real_value(json_array_get(json_array_get(p2p, iy), ix));
            assert_string_equal(got, want);
            assert_true(got_p2p == want_p2p);
            json_decref(bd);
            api_job_free(bj);
        }
    json_decref(doc);
    api_job_free(job);
    /* continuation: rows are the tasks */
    const char *rows = "{\"analysis\":\"regime_map\",\"solver\":{\"transient_revs\":10,"
                       "\"record_revs\":8},\"sweep\":{\"continuation\":true,"
                       "\"x\":{\"param\":\"speed\",\"values\":[1000,1100,1200]},"
                       "\"y\":{\"param\":\"G\",\"values\":[0,1]}}}";
    assert_int_equal(api_job_create(rows, strlen(rows), &job, &problem), API_OK);
    assert_int_equal(api_job_task_count(job), 2);
    assert_false(api_job_is_sequential(job));
    api_job_free(job);
    json_t *n = normalised(rows);
    char *text = json_dumps(n, JSON_COMPACT | JSON_SORT_KEYS | JSON_REAL_PRECISION(17));
    json_t *again = normalised(text);
    assert_true(json_equal(n, again));
    assert_string_equal(str_at(n, "sweep/y/param"), "G");
    free(text);
    json_decref(again);
    json_decref(n);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_preset_parses_back_to_paper_model),
        cmocka_unit_test(test_merge_patch_rfc7386_examples),
        cmocka_unit_test(test_merge_patch_nested_keeps_siblings),
        cmocka_unit_test(test_every_field_round_trips),
        cmocka_unit_test(test_normalisation_is_a_fixed_point),
        cmocka_unit_test(test_defaults_filled_per_analysis),
        cmocka_unit_test(test_sweep_task_counts),
        cmocka_unit_test(test_hash_ignores_defaults_order_and_number_form),
        cmocka_unit_test(test_hash_is_sha256_of_canonical),
        cmocka_unit_test(test_bad_requests_name_the_field),
        cmocka_unit_test(test_every_bad_field_is_reported),
        cmocka_unit_test(test_bad_analysis_reports_only_itself),
        cmocka_unit_test(test_wrong_bearing_type_is_one_error),
        cmocka_unit_test(test_timoshenko_through_the_request),
        cmocka_unit_test(test_pointer_escapes_tilde_and_slash),
        cmocka_unit_test(test_response_result_document),
        cmocka_unit_test(test_diverging_run_fails_with_problem),
        cmocka_unit_test(test_unsupported_rotor_is_a_bad_request),
        cmocka_unit_test(test_waterfall_sweep_result),
        cmocka_unit_test(test_unbalance_response_orbit_conventions),
        cmocka_unit_test(test_regime_map_cells_are_the_bifurcation_points),
    };
    int rc = cmocka_run_group_tests(tests, NULL, NULL);
    rotor_spectrum_cleanup();
    return rc;
}
