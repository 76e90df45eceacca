/* api/csv.c - one table of a result document as CSV (docs/api.md, "CSV").
 *
 * The one conversion that build/rotor (run --csv, csv) and rotord
 * (GET /v1/jobs/{id}/result with Accept: text/csv or ?format=csv) share.
 * It reads the result document TEXT, not core structs, so that it follows
 * whatever the result builder writes and works on stored results.
 *
 * Tables are "long": one row per sample, point or bin, with the node (or
 * parameter value) in a column of its own, so that several nodes, shafts or
 * sweep points need no change of layout.  Headers carry SI units in
 * brackets ("t [s]"); reals are written in the shortest form that reads
 * back to the same double; null (no value, e.g. a Campbell branch without
 * a mode at that speed) is an empty field; lines end in LF; fields with a
 * comma, quote or line break are quoted (RFC 4180).
 *
 * Any JSON may come in (a stored file, a user's file through rotor csv):
 * members of the wrong type are treated as missing, never trusted.
 * Thread-safe: no shared state.
 */
#include <jansson.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "api/job.h"

typedef struct csv_out {
    FILE *f;
    char *text;
    size_t len;
} csv_out;

/* ---- fields ---------------------------------------------------------------- */

static void put_text(FILE *f, const char *s)
{
    if (s == NULL)
        return;
    if (strpbrk(s, ",\"\r\n") == NULL) {
        fputs(s, f);
        return;
    }
    fputc('"', f);
    for (const char *p = s; *p; p++) {
        if (*p == '"')
            fputc('"', f);
        fputc(*p, f);
    }
    fputc('"', f);
}

/* The shortest of %.15g, %.16g, %.17g that reads back to v. */
static void put_real(FILE *f, double v)
{
    char buf[40];
    for (int prec = 15; prec <= 17; prec++) {
        snprintf(buf, sizeof buf, "%.*g", prec, v);
        if (strtod(buf, NULL) == v)
            break;
    }
    fputs(buf, f);
}

/* A JSON value as a field: numbers, strings, booleans; anything else
 * (null, missing, arrays) is empty. */
static void put_json(FILE *f, const json_t *v)
{
    if (json_is_integer(v))
        fprintf(f, "%lld", (long long)json_integer_value(v));
    else if (json_is_real(v))
        put_real(f, json_real_value(v));
    else if (json_is_string(v))
        put_text(f, json_string_value(v));
    else if (json_is_true(v))
        fputs("true", f);
    else if (json_is_false(v))
        fputs("false", f);
}

static void sep(FILE *f) { fputc(',', f); }
static void eol(FILE *f) { fputc('\n', f); }

/* The members keys[0..n-1] of object o (may be NULL: empty fields), each
 * after a separator. */
static void put_members(FILE *f, const json_t *o, const char *const *keys, size_t n)
{
    for (size_t k = 0; k < n; k++) {
        sep(f);
        put_json(f, json_object_get(o, keys[k]));
    }
}

static const char *str_member(const json_t *o, const char *key)
{
    const char *s = json_string_value(json_object_get(o, key));
    return s ? s : "";
}

static const json_t *array_member(const json_t *o, const char *key)
{
    const json_t *a = json_object_get(o, key);
    return json_is_array(a) ? a : NULL;
}

/* ---- units ----------------------------------------------------------------- */

/* The SI unit of a sweep parameter or model member by its last path
 * component (docs/api.md, the model table), "" when dimensionless or
 * unknown. */
static const char *param_unit(const char *param)
{
    static const struct {
        const char *name, *unit;
    } units[] = {
        {"speed", "rad/s"}, {"frequency", "rad/s"}, {"maneuver.v", "m/s"}, {"v", "m/s"}, {"m", "kg"},
        {"Id", "kg m^2"}, {"Ip", "kg m^2"}, {"e", "m"}, {"phase", "rad"}, {"delta", "m"},
        {"k_o", "N/m"}, {"Kb", "N/m^1.5"}, {"delta0", "m"}, {"r_i", "m"}, {"R_o", "m"},
        {"k", "N/m"}, {"c", "N s/m"}, {"kxx", "N/m"}, {"kyy", "N/m"}, {"kxy", "N/m"},
        {"kyx", "N/m"}, {"cxx", "N s/m"}, {"cyy", "N s/m"}, {"cxy", "N s/m"},
        {"cyx", "N s/m"}, {"L", "m"}, {"R", "m"}, {"r", "m"}, {"E", "Pa"},
        {"rho", "kg/m^3"}, {"g", "m/s^2"}, {"x", "m"}, {"y", "m"}, {"z0", "m"},
        {"alpha", "1/s"}, {"beta", "s"}, {"kx", "N/m"}, {"ky", "N/m"}, {"cx", "N s/m"},
        {"cy", "N s/m"}, {"z", "m"}, {"p_cav", "Pa"},
    };
    if (strcmp(param, "G") == 0)
        return "";
    const char *dot = strrchr(param, '.');
    const char *last = strcmp(param, "maneuver.v") == 0 ? param : dot ? dot + 1 : param;
    /* a squeeze-film damper's c is its clearance, mu its oil's viscosity
     * (docs/supports.md) */
    if (strstr(param, "sfd.") && strcmp(last, "c") == 0)
        return "m";
    if (strstr(param, "sfd.") && strcmp(last, "mu") == 0)
        return "Pa s";
    /* a ring's m/k/c are the ring's: same units as the names say */
    for (size_t i = 0; i < sizeof units / sizeof units[0]; i++)
        if (strcmp(units[i].name, last) == 0)
            return units[i].unit;
    return "";
}

/* "name [unit]", or the name alone when dimensionless. */
static void put_header_unit(FILE *f, const char *name, const char *unit)
{
    char buf[320];
    if (unit[0])
        snprintf(buf, sizeof buf, "%s [%s]", name, unit);
    else
        snprintf(buf, sizeof buf, "%s", name);
    put_text(f, buf);
}

/* A parameter's column header: "speed [rad/s]", "G". */
static void put_param_header(FILE *f, const char *param)
{
    put_header_unit(f, param, param_unit(param));
}

/* ---- tables ---------------------------------------------------------------- */

/* Each table writer checks that the document has its section first;
 * called with f == NULL it only answers that. */
typedef enum table_status { TABLE_OK = 0, TABLE_ABSENT } table_status;

/* The rows of a per-node section (orbit, spectrum, poincare): for each
 * entry, one row per element of its array member `len`: the entry's node,
 * with `index` the element's number, then element i of each member of
 * cols (at most 8). */
static void node_rows(FILE *f, const json_t *entries, const char *len, int index,
                      const char *const *cols, int n_cols)
{
    size_t k;
    const json_t *e;
    json_array_foreach(entries, k, e) {
        const json_t *col[8];
        for (int c = 0; c < n_cols && c < 8; c++)
            col[c] = array_member(e, cols[c]);
        size_t n = json_array_size(array_member(e, len));
        for (size_t i = 0; i < n; i++) {
            put_text(f, str_member(e, "node"));
            if (index)
                fprintf(f, ",%zu", i);
            for (int c = 0; c < n_cols && c < 8; c++) {
                sep(f);
                put_json(f, json_array_get(col[c], i));
            }
            eol(f);
        }
    }
}

/* orbit: node, t [s], x [m], y [m] */
static table_status table_orbit(FILE *f, const json_t *doc)
{
    const json_t *orbit = array_member(doc, "orbit");
    if (!orbit)
        return TABLE_ABSENT;
    if (!f)
        return TABLE_OK;
    fputs("node,t [s],x [m],y [m]\n", f);
    static const char *const cols[] = {"t", "x", "y"};
    node_rows(f, orbit, "x", 0, cols, 3);
    return TABLE_OK;
}

/* spectrum: node, order, freq [Hz], amp_x [m], amp_y [m] */
static table_status table_spectrum(FILE *f, const json_t *doc)
{
    const json_t *spec = array_member(doc, "spectrum");
    if (!spec)
        return TABLE_ABSENT;
    if (!f)
        return TABLE_OK;
    fputs("node,order,freq [Hz],amp_x [m],amp_y [m]\n", f);
    static const char *const cols[] = {"order", "freq_hz", "amp_x", "amp_y"};
    node_rows(f, spec, "order", 0, cols, 4);
    return TABLE_OK;
}

/* peaks: node, component, order, freq [Hz], amp [m], label (the forcing
 * combination a peak matches, when the result names one) */
static table_status table_peaks(FILE *f, const json_t *doc)
{
    const json_t *spec = array_member(doc, "spectrum");
    if (!spec)
        return TABLE_ABSENT;
    if (!f)
        return TABLE_OK;
    fputs("node,component,order,freq [Hz],amp [m],label\n", f);
    size_t k;
    const json_t *s;
    json_array_foreach(spec, k, s) {
        static const char *const comp[2] = {"x", "y"};
        for (int c = 0; c < 2; c++) {
            char key[16];
            snprintf(key, sizeof key, "peaks_%s", comp[c]);
            size_t i;
            const json_t *p;
            static const char *const cols[] = {"order", "freq_hz", "amp", "label"};
            json_array_foreach(array_member(s, key), i, p) {
                put_text(f, str_member(s, "node"));
                sep(f);
                fputs(comp[c], f);
                put_members(f, p, cols, 4);
                eol(f);
            }
        }
    }
    return TABLE_OK;
}

/* poincare: node, revolution (0-based), x [m], y [m]: a response's
 * section, or a periodic orbit's points at each revolution of its period. */
static table_status table_poincare(FILE *f, const json_t *doc)
{
    const json_t *pc = array_member(doc, "poincare");
    if (!pc)
        pc = array_member(json_object_get(doc, "periodic"), "poincare");
    if (!pc)
        return TABLE_ABSENT;
    if (!f)
        return TABLE_OK;
    fputs("node,revolution,x [m],y [m]\n", f);
    static const char *const cols[] = {"x", "y"};
    node_rows(f, pc, "x", 1, cols, 2);
    return TABLE_OK;
}

/* rub: disk, contact_fraction, max_normal_force [N] */
static table_status table_rub(FILE *f, const json_t *doc)
{
    const json_t *rub = json_object_get(doc, "rub");
    if (!json_is_object(rub))
        return TABLE_ABSENT;
    if (!f)
        return TABLE_OK;
    fputs("disk,contact_fraction,max_normal_force [N]\n", f);
    static const char *const cols[] = {"contact_fraction", "max_normal_force"};
    const char *disk;
    const json_t *r;
    json_object_foreach((json_t *)rub, disk, r) {
        put_text(f, disk);
        put_members(f, r, cols, 2);
        eol(f);
    }
    return TABLE_OK;
}

/* bearings (a response): bearing, its load at rest (model.bearing_loads)
 * and over the record: static_x, static_y, mean_x, mean_y, max [N] */
static table_status table_bearings(FILE *f, const json_t *doc)
{
    const json_t *bs = json_object_get(doc, "bearings");
    if (!json_is_object(bs))
        return TABLE_ABSENT;
    if (!f)
        return TABLE_OK;
    const json_t *rest = json_object_get(json_object_get(doc, "model"), "bearing_loads");
    fputs("bearing,static_x [N],static_y [N],mean_x [N],mean_y [N],max [N]\n", f);
    static const char *const at_rest[] = {"x", "y"}, *const over[] = {"mean_x", "mean_y", "max"};
    const char *name;
    const json_t *b;
    json_object_foreach((json_t *)bs, name, b) {
        put_text(f, name);
        put_members(f, json_object_get(rest, name), at_rest, 2);
        put_members(f, b, over, 3);
        eol(f);
    }
    return TABLE_OK;
}

/* The sweep section (bifurcation, waterfall, campbell, regime map,
 * unbalance response) of the document. */
static const json_t *sweep_section(const json_t *doc)
{
    static const char *const names[] = {"bifurcation", "waterfall", "campbell", "regime_map",
                                        "unbalance_response", "critical_speed_map",
                                        "frequency_response"};
    for (size_t i = 0; i < sizeof names / sizeof names[0]; i++) {
        const json_t *s = json_object_get(doc, names[i]);
        if (json_is_object(s))
            return s;
    }
    return NULL;
}

/* The sweep parameter's name: the section's "param" (a regime map's x
 * axis), else the request's (campbell has none of its own), else speed. */
static const char *sweep_param(const json_t *doc, const json_t *sec)
{
    const char *p = json_string_value(json_object_get(sec, "param"));
    if (!p)
        p = json_string_value(json_object_get(json_object_get(sec, "x"), "param"));
    if (!p)
        p = json_string_value(json_object_get(
            json_object_get(json_object_get(doc, "request"), "sweep"), "param"));
    return p ? p : "speed";
}

/* The failure of sweep point i in the section, or NULL. */
static const json_t *failure_of(const json_t *sec, size_t i)
{
    size_t k;
    const json_t *fl;
    json_array_foreach(array_member(sec, "failures"), k, fl) {
        const json_t *idx = json_object_get(fl, "index");
        if (json_is_integer(idx) && json_integer_value(idx) >= 0 &&
            (size_t)json_integer_value(idx) == i)
            return fl;
    }
    return NULL;
}

static void put_failure_detail(FILE *f, const json_t *fl)
{
    put_json(f, json_object_get(json_object_get(fl, "problem"), "detail"));
}

/* bifurcation: index, <param> [unit], regime, period, p2p [m], point,
 * <dof> [m], problem.  One row per Poincare point; a failed point (or one
 * with no points) has one row with empty point and value and, when it
 * failed, the problem's detail. */
static table_status table_bifurcation(FILE *f, const json_t *doc)
{
    const json_t *b = json_object_get(doc, "bifurcation");
    if (!json_is_object(b))
        return TABLE_ABSENT;
    if (!f)
        return TABLE_OK;
    const char *param = sweep_param(doc, b), *dof = str_member(b, "dof");
    fputs("index,", f);
    put_param_header(f, param);
    fputs(",regime,period,p2p [m],point,", f);
    put_header_unit(f, dof[0] ? dof : "value", "m");
    fputs(",problem\n", f);
    const json_t *vals = array_member(b, "values"), *pts = array_member(b, "points"),
                 *reg = array_member(b, "regime"), *per = array_member(b, "period"),
                 *p2p = array_member(b, "p2p");
    for (size_t i = 0; i < json_array_size(vals); i++) {
        const json_t *row = json_array_get(pts, i), *fl = failure_of(b, i);
        size_t n = json_array_size(row);
        for (size_t k = 0; k < (n ? n : 1); k++) {
            fprintf(f, "%zu,", i);
            put_json(f, json_array_get(vals, i));
            sep(f);
            put_json(f, json_array_get(reg, i));
            sep(f);
            put_json(f, json_array_get(per, i));
            sep(f);
            if (!fl)
                put_json(f, json_array_get(p2p, i));
            sep(f);
            if (n)
                fprintf(f, "%zu", k);
            sep(f);
            put_json(f, json_array_get(row, k));
            sep(f);
            if (fl)
                put_failure_detail(f, fl);
            eol(f);
        }
    }
    return TABLE_OK;
}

/* sfd: bearing, t [s], eps: each squeeze-film damper's eccentricity ratio
 * over the record (docs/supports.md). */
static table_status table_sfd(FILE *f, const json_t *doc)
{
    const json_t *sfd = json_object_get(doc, "sfd");
    if (!json_is_object(sfd) || json_object_size(sfd) == 0)
        return TABLE_ABSENT;
    if (!f)
        return TABLE_OK;
    fputs("bearing,t [s],eps\n", f);
    const char *name;
    const json_t *o;
    json_object_foreach((json_t *)sfd, name, o) {
        const json_t *t = array_member(o, "t"), *eps = array_member(o, "eps");
        for (size_t i = 0; i < json_array_size(eps); i++) {
            put_text(f, name);
            sep(f);
            put_json(f, json_array_get(t, i));
            sep(f);
            put_json(f, json_array_get(eps, i));
            eol(f);
        }
    }
    return TABLE_OK;
}

/* regime_map: index, <x param> [unit], <y param> [unit], regime, period,
 * p2p [m], contact_fraction, max_normal_force [N], section_revs, problem;
 * with output.lyapunov also lambda1 [1/s], lambda1_error [1/s] and
 * regime_heuristic before problem.  One row per cell, x fastest. */
static table_status table_regime_map(FILE *f, const json_t *doc)
{
    const json_t *mp = json_object_get(doc, "regime_map");
    if (!json_is_object(mp))
        return TABLE_ABSENT;
    if (!f)
        return TABLE_OK;
    const json_t *ax = json_object_get(mp, "x"), *ay = json_object_get(mp, "y");
    const char *px = str_member(ax, "param"), *py = str_member(ay, "param");
    const json_t *xs = array_member(ax, "values"), *ys = array_member(ay, "values");
    fputs("index,", f);
    put_param_header(f, px);
    sep(f);
    put_param_header(f, py);
    int lyap = array_member(mp, "lambda1") != NULL;
    fputs(",regime,period,p2p [m],contact_fraction,max_normal_force [N],section_revs", f);
    fputs(lyap ? ",lambda1 [1/s],lambda1_error [1/s],regime_heuristic,problem\n" : ",problem\n",
          f);
    static const char *const cols[] = {"regime",       "period",        "p2p",
                                       "contact_fraction", "max_normal_force", "section_revs",
                                       "lambda1",      "lambda1_error", "regime_heuristic"};
    size_t ncols = lyap ? 9 : 6;
    size_t nx = json_array_size(xs), ny = json_array_size(ys);
    for (size_t iy = 0; iy < ny; iy++)
        for (size_t ix = 0; ix < nx; ix++) {
            size_t c = iy * nx + ix;
            fprintf(f, "%zu,", c);
            put_json(f, json_array_get(xs, ix));
            sep(f);
            put_json(f, json_array_get(ys, iy));
            for (size_t k = 0; k < ncols; k++) {
                sep(f);
                put_json(f, json_array_get(json_array_get(json_object_get(mp, cols[k]), iy), ix));
            }
            sep(f);
            const json_t *fl = failure_of(mp, c);
            if (fl)
                put_failure_detail(f, fl);
            eol(f);
        }
    return TABLE_OK;
}

/* waterfall: index, <param> [unit], order, <amp_y|amp_x> [m], problem.
 * One row per (point, order bin); a failed point has one row with empty
 * order and amplitude and the problem's detail. */
static table_status table_waterfall(FILE *f, const json_t *doc)
{
    const json_t *w = json_object_get(doc, "waterfall");
    if (!json_is_object(w))
        return TABLE_ABSENT;
    if (!f)
        return TABLE_OK;
    const char *param = sweep_param(doc, w);
    const char *amp_key = array_member(w, "amp_y") ? "amp_y" : "amp_x";
    const json_t *vals = array_member(w, "values"), *ord = array_member(w, "order"),
                 *amp = array_member(w, amp_key);
    fputs("index,", f);
    put_param_header(f, param);
    fputs(",order,", f);
    put_header_unit(f, amp_key, "m");
    fputs(",problem\n", f);
    for (size_t i = 0; i < json_array_size(vals); i++) {
        const json_t *row = json_array_get(amp, i), *fl = failure_of(w, i);
        size_t n = json_array_size(row);
        for (size_t k = 0; k < (n ? n : 1); k++) {
            fprintf(f, "%zu,", i);
            put_json(f, json_array_get(vals, i));
            sep(f);
            if (n)
                put_json(f, json_array_get(ord, k));
            sep(f);
            put_json(f, json_array_get(row, k));
            sep(f);
            if (fl)
                put_failure_detail(f, fl);
            eol(f);
        }
    }
    return TABLE_OK;
}

/* campbell: mode, whirl, speed [rad/s], freq [rad/s], zeta, log_dec,
 * whirl_index.  One row per (branch, speed); empty freq/zeta/log_dec where
 * the branch has no mode at that speed. */
static table_status table_campbell(FILE *f, const json_t *doc)
{
    const json_t *c = json_object_get(doc, "campbell");
    if (!json_is_object(c))
        return TABLE_ABSENT;
    if (!f)
        return TABLE_OK;
    const json_t *speeds = array_member(c, "speeds");
    fputs("mode,whirl,speed [rad/s],freq [rad/s],zeta,log_dec,whirl_index\n", f);
    size_t m;
    const json_t *mode;
    json_array_foreach(array_member(c, "modes"), m, mode) {
        const json_t *fr = array_member(mode, "freq"), *z = array_member(mode, "zeta"),
                     *ld = array_member(mode, "log_dec"), *wi = array_member(mode, "whirl_index");
        for (size_t i = 0; i < json_array_size(speeds); i++) {
            fprintf(f, "%zu,", m);
            put_text(f, str_member(mode, "whirl"));
            sep(f);
            put_json(f, json_array_get(speeds, i));
            sep(f);
            put_json(f, json_array_get(fr, i));
            sep(f);
            put_json(f, json_array_get(z, i));
            sep(f);
            put_json(f, json_array_get(ld, i));
            sep(f);
            put_json(f, json_array_get(wi, i));
            eol(f);
        }
    }
    return TABLE_OK;
}

/* campbell_crossings: line, ratio, crossing, speed [rad/s], mode, whirl,
 * whirl_index, zeta, log_dec, refined, amplification_factor,
 * separation_margin [%], required_separation_margin [%],
 * meets_separation_margin.  One row per crossing of each excitation line
 * (campbell.lines; a document without lines: the 1x crossings); the last
 * four empty without output.operating_speeds. */
static table_status table_campbell_crossings(FILE *f, const json_t *doc)
{
    const json_t *c = json_object_get(doc, "campbell");
    if (!json_is_object(c))
        return TABLE_ABSENT;
    if (!f)
        return TABLE_OK;
    static const char *const cols[] = {"speed", "mode", "whirl", "whirl_index", "zeta",
                                       "log_dec", "refined", "amplification_factor",
                                       "separation_margin", "required_separation_margin",
                                       "meets_separation_margin"};
    fputs("line,ratio,crossing,speed [rad/s],mode,whirl,whirl_index,zeta,log_dec,refined,"
          "amplification_factor,separation_margin [%],required_separation_margin [%],"
          "meets_separation_margin\n", f);
    const json_t *lines = array_member(c, "lines"), *line, *x;
    size_t n = json_array_size(lines), l, i;
    for (l = 0; l < (n ? n : 1); l++) {
        line = n ? json_array_get(lines, l) : NULL;
        json_array_foreach(array_member(line ? line : c, "crossings"), i, x) {
            if (line) {
                put_text(f, str_member(line, "label"));
                sep(f);
                put_json(f, json_object_get(line, "ratio"));
            } else {
                fputs("1x,1", f);
            }
            fprintf(f, ",%zu", i);
            put_members(f, x, cols, sizeof cols / sizeof cols[0]);
            eol(f);
        }
    }
    return TABLE_OK;
}

/* campbell_thresholds: threshold, speed [rad/s], mode, freq [rad/s],
 * whirl, whirl_index, onset, refined.  One row per stability threshold
 * (campbell.stability_thresholds). */
static table_status table_campbell_thresholds(FILE *f, const json_t *doc)
{
    const json_t *c = json_object_get(doc, "campbell");
    if (!json_is_object(c))
        return TABLE_ABSENT;
    if (!f)
        return TABLE_OK;
    static const char *const cols[] = {"speed", "mode", "freq", "whirl", "whirl_index",
                                       "onset", "refined"};
    fputs("threshold,speed [rad/s],mode,freq [rad/s],whirl,whirl_index,onset,refined\n", f);
    const json_t *x;
    size_t i;
    json_array_foreach(array_member(c, "stability_thresholds"), i, x) {
        fprintf(f, "%zu", i);
        put_members(f, x, cols, sizeof cols / sizeof cols[0]);
        eol(f);
    }
    return TABLE_OK;
}

/* One speed's rows of operating_points: per bearing of the model, its
 * load, its inner shaft node's position and its damper's eccentricity
 * ratio at operating point op (NULL: a point that failed, one row). */
static void operating_rows(FILE *f, const json_t *speed, const json_t *op)
{
    const json_t *loads = json_object_get(op, "bearing_loads");
    const json_t *st = json_object_get(op, "static"), *sfd = json_object_get(op, "sfd");
    static const char *const xy[] = {"x", "y"}, *const eps[] = {"eps"};
    if (!json_is_object(loads)) {
        put_json(f, speed);
        fputs(",,,,,,\n", f);
        return;
    }
    const char *name;
    const json_t *b;
    json_object_foreach((json_t *)loads, name, b) {
        put_json(f, speed);
        sep(f);
        put_text(f, name);
        put_members(f, b, xy, 2);
        put_members(f, json_object_get(st, name), xy, 2);
        put_members(f, json_object_get(sfd, name), eps, 1);
        eol(f);
    }
}

/* operating_points (campbell, unbalance_response, frequency_response with
 * linearisation "loaded"): speed [rad/s], bearing, load_x, load_y [N] (on
 * the shaft at its inner race), x, y [m] (that shaft node), sfd_eps (empty
 * without a damper).  One row per speed and bearing; a speed whose point
 * failed has one row, empty but for its speed. */
static table_status table_operating_points(FILE *f, const json_t *doc)
{
    static const char *const names[] = {"campbell", "unbalance_response", "frequency_response"};
    const json_t *sec = NULL, *ops = NULL, *one = NULL;
    for (size_t i = 0; i < sizeof names / sizeof names[0] && !ops && !one; i++) {
        sec = json_object_get(doc, names[i]);
        ops = array_member(sec, "operating_points");
        one = json_object_get(sec, "operating_point");
    }
    if (!ops && !one)   /* one may be null: the frequency response's failed */
        return TABLE_ABSENT;
    if (!f)
        return TABLE_OK;
    fputs("speed [rad/s],bearing,load_x [N],load_y [N],x [m],y [m],sfd_eps\n", f);
    if (!ops) {
        operating_rows(f, json_object_get(sec, "speed"), one);
        return TABLE_OK;
    }
    const json_t *speeds = array_member(sec, "speeds"), *op;
    size_t i;
    json_array_foreach(ops, i, op)
        operating_rows(f, json_array_get(speeds, i), op);
    return TABLE_OK;
}

/* critical_speed_map: line, index, k [N/m], mode, speed [rad/s],
 * whirl_index, refined, problem.  One row per critical speed of each
 * stiffness (mode: its rank by speed), the 1x line's first, then each
 * other spool's line (critical_speed_map.lines); on the 1x line a failed
 * stiffness, or one without a critical speed in the speeds, has one row
 * with empty mode and speed (and, when it failed, the problem's detail). */
static void critical_rows(FILE *f, const json_t *c, const char *label, const json_t *crit,
                          int empty_rows)
{
    static const char *const cols[] = {"speed", "whirl_index", "refined"};
    const json_t *ks = array_member(c, "stiffness");
    for (size_t i = 0; i < json_array_size(ks); i++) {
        const json_t *row = json_array_get(crit, i);
        size_t n = json_is_array(row) ? json_array_size(row) : 0;
        for (size_t k = 0; k < (n ? n : (size_t)empty_rows); k++) {
            put_text(f, label);
            fprintf(f, ",%zu,", i);
            put_json(f, json_array_get(ks, i));
            sep(f);
            if (n) {
                fprintf(f, "%zu", k);
                put_members(f, json_array_get(row, k), cols, 3);
            } else {
                put_members(f, NULL, cols, 3);
            }
            sep(f);
            if (!n)
                put_failure_detail(f, failure_of(c, i));
            eol(f);
        }
    }
}

static table_status table_critical_map(FILE *f, const json_t *doc)
{
    const json_t *c = json_object_get(doc, "critical_speed_map");
    if (!json_is_object(c))
        return TABLE_ABSENT;
    if (!f)
        return TABLE_OK;
    fputs("line,index,k [N/m],mode,speed [rad/s],whirl_index,refined,problem\n", f);
    critical_rows(f, c, "1x", array_member(c, "critical"), 1);
    size_t l;
    const json_t *ln;
    json_array_foreach(array_member(c, "lines"), l, ln)
        critical_rows(f, c, str_member(ln, "label"), array_member(ln, "critical"), 0);
    return TABLE_OK;
}

/* frequency_response: node, frequency [rad/s], x_amp [m/N], x_phase [rad],
 * y_amp [m/N], y_phase [rad].  One row per (node, frequency); empty where
 * the frequency failed. */
static table_status table_frequency(FILE *f, const json_t *doc)
{
    const json_t *fr = json_object_get(doc, "frequency_response");
    if (!json_is_object(fr))
        return TABLE_ABSENT;
    if (!f)
        return TABLE_OK;
    static const char *const cols[] = {"x_amp", "x_phase", "y_amp", "y_phase"};
    const json_t *ws = array_member(fr, "frequencies"), *node;
    fputs("node,frequency [rad/s],x_amp [m/N],x_phase [rad],y_amp [m/N],y_phase [rad]\n", f);
    size_t k;
    json_array_foreach(array_member(fr, "nodes"), k, node) {
        for (size_t i = 0; i < json_array_size(ws); i++) {
            put_text(f, str_member(node, "node"));
            sep(f);
            put_json(f, json_array_get(ws, i));
            for (size_t c = 0; c < 4; c++) {
                sep(f);
                put_json(f, json_array_get(array_member(node, cols[c]), i));
            }
            eol(f);
        }
    }
    return TABLE_OK;
}

/* support_intersections: bearing, direction, mode, k [N/m], speed [rad/s],
 * refined.
 * One row per meeting of a mode's curve with a swept bearing's own
 * stiffness curve (critical_speed_map.intersections). */
static table_status table_support_intersections(FILE *f, const json_t *doc)
{
    const json_t *c = json_object_get(doc, "critical_speed_map");
    if (!json_is_object(c))
        return TABLE_ABSENT;
    if (!f)
        return TABLE_OK;
    fputs("bearing,direction,mode,k [N/m],speed [rad/s],refined\n", f);
    static const char *const cols[] = {"direction", "mode", "stiffness", "speed", "refined"};
    size_t i;
    const json_t *x;
    json_array_foreach(array_member(c, "intersections"), i, x) {
        put_text(f, str_member(x, "bearing"));
        put_members(f, x, cols, 5);
        eol(f);
    }
    return TABLE_OK;
}

/* The first fields of an unbalance row: line (its label), ratio, node. */
static void put_line_node(FILE *f, const json_t *line, const json_t *node)
{
    put_text(f, str_member(line, "label"));
    sep(f);
    put_json(f, json_object_get(line, "ratio"));
    sep(f);
    put_text(f, str_member(node, "node"));
}

/* unbalance_response: line, ratio, node, speed [rad/s], x_amp [m],
 * x_phase [rad], y_amp [m], y_phase [rad], major [m], minor [m],
 * whirl_index.  One row per (line, node, speed); empty where the speed
 * failed. */
static table_status table_unbalance(FILE *f, const json_t *doc)
{
    const json_t *u = json_object_get(doc, "unbalance_response");
    if (!json_is_object(u))
        return TABLE_ABSENT;
    if (!f)
        return TABLE_OK;
    static const char *const cols[] = {"x_amp", "x_phase", "y_amp", "y_phase",
                                       "major", "minor", "whirl_index"};
    const json_t *speeds = array_member(u, "speeds");
    fputs("line,ratio,node,speed [rad/s],x_amp [m],x_phase [rad],y_amp [m],y_phase [rad],"
          "major [m],minor [m],whirl_index\n", f);
    size_t l, k;
    const json_t *line, *node;
    json_array_foreach(array_member(u, "lines"), l, line) {
        json_array_foreach(array_member(line, "nodes"), k, node) {
            for (size_t i = 0; i < json_array_size(speeds); i++) {
                put_line_node(f, line, node);
                sep(f);
                put_json(f, json_array_get(speeds, i));
                for (size_t c = 0; c < sizeof cols / sizeof cols[0]; c++) {
                    sep(f);
                    put_json(f, json_array_get(array_member(node, cols[c]), i));
                }
                eol(f);
            }
        }
    }
    return TABLE_OK;
}

/* The rows of a mode-shape table: one per 1x crossing (its index in
 * campbell.crossings) with a shape and per node of c's `nodes` list: the
 * crossing, its speed and whirl, the node's members `ids` (then z), and
 * the six columns of the shape's values (the shape itself, or its member
 * `part`). */
static void shape_rows(FILE *f, const json_t *c, const char *nodes_key,
                       const char *const *ids, size_t n_ids, const char *part)
{
    static const char *const cols[] = {"x_re", "x_im", "y_re", "y_im", "major", "whirl_index"};
    const json_t *nodes = array_member(c, nodes_key), *x, *nd;
    size_t i, k;
    json_array_foreach(array_member(c, "crossings"), i, x) {
        const json_t *sh = json_object_get(x, "shape");
        if (part)
            sh = json_object_get(sh, part);
        if (!json_is_object(sh))
            continue;
        json_array_foreach(nodes, k, nd) {
            fprintf(f, "%zu", i);
            sep(f);
            put_json(f, json_object_get(x, "speed"));
            sep(f);
            put_text(f, str_member(x, "whirl"));
            put_members(f, nd, ids, n_ids);
            sep(f);
            put_json(f, json_object_get(nd, "z"));
            for (size_t q = 0; q < sizeof cols / sizeof cols[0]; q++) {
                sep(f);
                put_json(f, json_array_get(array_member(sh, cols[q]), k));
            }
            eol(f);
        }
    }
}

/* campbell_shapes: crossing, speed [rad/s], whirl, shaft, shaft_node, z [m],
 * x_re, x_im, y_re, y_im, major, whirl_index.  One row per 1x crossing
 * (its index in campbell.crossings) and shaft node of its mode shape. */
static table_status table_campbell_shapes(FILE *f, const json_t *doc)
{
    const json_t *c = json_object_get(doc, "campbell");
    if (!json_is_object(c))
        return TABLE_ABSENT;
    if (!f)
        return TABLE_OK;
    static const char *const ids[] = {"shaft", "shaft_node"};
    fputs("crossing,speed [rad/s],whirl,shaft,shaft_node,z [m],x_re,x_im,y_re,y_im,major,"
          "whirl_index\n", f);
    shape_rows(f, c, "shape_nodes", ids, 2, NULL);
    return TABLE_OK;
}

/* campbell_support_shapes: crossing, speed [rad/s], whirl, node, z [m],
 * x_re, x_im, y_re, y_im, major, whirl_index.  One row per 1x crossing and
 * ring or casing of its mode shape (campbell.support_nodes; none without
 * them). */
static table_status table_campbell_support_shapes(FILE *f, const json_t *doc)
{
    const json_t *c = json_object_get(doc, "campbell");
    if (!json_is_object(c))
        return TABLE_ABSENT;
    if (!f)
        return TABLE_OK;
    static const char *const ids[] = {"node"};
    fputs("crossing,speed [rad/s],whirl,node,z [m],x_re,x_im,y_re,y_im,major,whirl_index\n", f);
    shape_rows(f, c, "support_nodes", ids, 1, "supports");
    return TABLE_OK;
}

/* A resonance peak's columns after its node: its value (member `at`),
 * amplitude, the half-power values, amplification factor and refined; with
 * margins, its separation margin, the one required and whether it meets it
 * (empty without an operating range). */
static void put_peak(FILE *f, const json_t *pk, const char *at, int margins)
{
    const char *const cols[] = {at, "amplitude"};
    put_members(f, pk, cols, 2);
    const json_t *hp = array_member(pk, "half_power");
    sep(f);
    put_json(f, json_array_get(hp, 0));
    sep(f);
    put_json(f, json_array_get(hp, 1));
    sep(f);
    put_json(f, json_object_get(pk, "amplification_factor"));
    sep(f);
    put_json(f, json_object_get(pk, "refined"));
    static const char *const sm[] = {"separation_margin", "required_separation_margin",
                                     "meets_separation_margin"};
    for (size_t i = 0; margins && i < 3; i++) {
        sep(f);
        put_json(f, json_object_get(pk, sm[i]));
    }
    eol(f);
}

/* unbalance_peaks: line, ratio, node, speed [rad/s], amplitude [m],
 * half_power_low [rad/s], half_power_high [rad/s], amplification_factor,
 * refined, separation_margin [%], required_separation_margin [%],
 * meets_separation_margin.  One row per resonance peak of a node on a line
 * (empty where a half-power speed is outside the sweep, the margins empty
 * without output.operating_speeds). */
static table_status table_unbalance_peaks(FILE *f, const json_t *doc)
{
    const json_t *u = json_object_get(doc, "unbalance_response");
    if (!json_is_object(u))
        return TABLE_ABSENT;
    if (!f)
        return TABLE_OK;
    fputs("line,ratio,node,speed [rad/s],amplitude [m],half_power_low [rad/s],"
          "half_power_high [rad/s],amplification_factor,refined,separation_margin [%],"
          "required_separation_margin [%],meets_separation_margin\n", f);
    size_t l, k, i;
    const json_t *line, *node, *pk;
    json_array_foreach(array_member(u, "lines"), l, line) {
        json_array_foreach(array_member(line, "nodes"), k, node) {
            json_array_foreach(array_member(node, "peaks"), i, pk) {
                put_line_node(f, line, node);
                put_peak(f, pk, "speed", 1);
            }
        }
    }
    return TABLE_OK;
}

/* frequency_peaks: node, direction, frequency [rad/s], amplitude [m/N],
 * half_power_low [rad/s], half_power_high [rad/s], amplification_factor,
 * refined.  One row per resonance peak of a node's x or y receptance. */
static table_status table_frequency_peaks(FILE *f, const json_t *doc)
{
    const json_t *fr = json_object_get(doc, "frequency_response");
    if (!json_is_object(fr))
        return TABLE_ABSENT;
    if (!f)
        return TABLE_OK;
    fputs("node,direction,frequency [rad/s],amplitude [m/N],half_power_low [rad/s],"
          "half_power_high [rad/s],amplification_factor,refined\n", f);
    static const char *const dirs[2][2] = {{"x", "x_peaks"}, {"y", "y_peaks"}};
    size_t k, i;
    const json_t *node, *pk;
    json_array_foreach(array_member(fr, "nodes"), k, node) {
        for (int d = 0; d < 2; d++) {
            json_array_foreach(array_member(node, dirs[d][1]), i, pk) {
                put_text(f, str_member(node, "node"));
                sep(f);
                put_text(f, dirs[d][0]);
                put_peak(f, pk, "frequency", 0);
            }
        }
    }
    return TABLE_OK;
}

/* ---- stability (docs/stability.md) ----------------------------------------- */

/* The continuation's branches: the primary one, then the doubled one when
 * the result has it; names[] gets "primary" / "doubled". */
static size_t branches_of(const json_t *c, const json_t *br[2], const char *names[2])
{
    size_t n = 0;
    br[n] = c;
    names[n++] = "primary";
    const json_t *d = json_object_get(c, "doubled");
    if (json_is_object(d)) {
        br[n] = d;
        names[n++] = "doubled";
    }
    return n;
}

/* The four numbers of a multiplier object, comma first. */
static void put_multiplier(FILE *f, const json_t *mu)
{
    static const char *const keys[] = {"re", "im", "modulus", "argument"};
    put_members(f, mu, keys, sizeof keys / sizeof keys[0]);
}

/* continuation: branch, index, <param> [unit], <dof> [m], norm [m], p2p [m],
 * stable, unstable_count, lambda1 [1/s], segment, iterations, residual.
 * One row per point of each branch; <dof> is the DOF at t = 0. */
static table_status table_continuation(FILE *f, const json_t *doc)
{
    const json_t *c = json_object_get(doc, "continuation");
    if (!json_is_object(c))
        return TABLE_ABSENT;
    if (!f)
        return TABLE_OK;
    const char *param = sweep_param(doc, c), *dof = str_member(c, "dof");
    fputs("branch,index,", f);
    put_param_header(f, param);
    sep(f);
    put_header_unit(f, dof[0] ? dof : "point", "m");
    fputs(",norm [m],p2p [m],stable,unstable_count,lambda1 [1/s],segment,iterations,"
          "residual\n",
          f);
    static const char *const cols[] = {"point",   "norm",    "p2p",        "stable",  "unstable_count",
                                       "lambda1", "segment", "iterations", "residual"};
    const json_t *br[2];
    const char *names[2];
    size_t nb = branches_of(c, br, names);
    for (size_t b = 0; b < nb; b++) {
        const json_t *vals = array_member(br[b], "values");
        for (size_t i = 0; i < json_array_size(vals); i++) {
            fprintf(f, "%s,%zu,", names[b], i);
            put_json(f, json_array_get(vals, i));
            for (size_t k = 0; k < sizeof cols / sizeof cols[0]; k++) {
                sep(f);
                put_json(f, json_array_get(json_object_get(br[b], cols[k]), i));
            }
            eol(f);
        }
    }
    return TABLE_OK;
}

/* bifurcation_points: branch, type, <param> [unit], between_i, between_j,
 * re, im, modulus, argument: the continuation's located bifurcations, with
 * the critical multiplier, one row each. */
static table_status table_bifurcation_points(FILE *f, const json_t *doc)
{
    const json_t *c = json_object_get(doc, "continuation");
    if (!json_is_object(c))
        return TABLE_ABSENT;
    if (!f)
        return TABLE_OK;
    const char *param = sweep_param(doc, c);
    fputs("branch,type,", f);
    put_param_header(f, param);
    fputs(",between_i,between_j,re,im,modulus,argument\n", f);
    const json_t *br[2];
    const char *names[2];
    size_t nb = branches_of(c, br, names);
    for (size_t b = 0; b < nb; b++) {
        size_t k;
        const json_t *bp;
        json_array_foreach(array_member(br[b], "bifurcations"), k, bp) {
            const json_t *between = array_member(bp, "between");
            put_text(f, names[b]);
            sep(f);
            put_json(f, json_object_get(bp, "type"));
            sep(f);
            put_json(f, json_object_get(bp, "param"));
            sep(f);
            put_json(f, json_array_get(between, 0));
            sep(f);
            put_json(f, json_array_get(between, 1));
            put_multiplier(f, json_object_get(bp, "multiplier"));
            eol(f);
        }
    }
    return TABLE_OK;
}

/* multipliers: a periodic orbit's Floquet multipliers, k, re, im, modulus,
 * argument (largest first); a continuation's, branch, index, <param>
 * [unit], k, modulus, argument (the largest few per point). */
static table_status table_multipliers(FILE *f, const json_t *doc)
{
    const json_t *per = json_object_get(doc, "periodic"),
                 *c = json_object_get(doc, "continuation");
    if (json_is_object(per)) {
        if (!f)
            return TABLE_OK;
        fputs("k,re,im,modulus,argument\n", f);
        size_t k;
        const json_t *mu;
        json_array_foreach(array_member(per, "multipliers"), k, mu) {
            fprintf(f, "%zu", k);
            put_multiplier(f, mu);
            eol(f);
        }
        return TABLE_OK;
    }
    if (!json_is_object(c))
        return TABLE_ABSENT;
    if (!f)
        return TABLE_OK;
    const char *param = sweep_param(doc, c);
    fputs("branch,index,", f);
    put_param_header(f, param);
    fputs(",k,modulus,argument\n", f);
    const json_t *br[2];
    const char *names[2];
    size_t nb = branches_of(c, br, names);
    for (size_t b = 0; b < nb; b++) {
        const json_t *vals = array_member(br[b], "values"),
                     *mus = array_member(br[b], "multipliers");
        for (size_t i = 0; i < json_array_size(vals); i++) {
            size_t k;
            const json_t *mu;
            json_array_foreach(json_array_get(mus, i), k, mu) {
                fprintf(f, "%s,%zu,", names[b], i);
                put_json(f, json_array_get(vals, i));
                fprintf(f, ",%zu,", k);
                put_json(f, json_object_get(mu, "modulus"));
                sep(f);
                put_json(f, json_object_get(mu, "argument"));
                eol(f);
            }
        }
    }
    return TABLE_OK;
}

/* lyapunov: a response's exponents, k, exponent [1/s], error [1/s]
 * (descending); a bifurcation's, index, <param> [unit], k, exponent [1/s],
 * error [1/s], one row per point and exponent (none for a failed point). */
static table_status table_lyapunov(FILE *f, const json_t *doc)
{
    const json_t *ly = json_object_get(doc, "lyapunov"), *b = json_object_get(doc, "bifurcation");
    const json_t *bly = json_object_get(b, "lyapunov");
    if (json_is_object(ly)) {
        if (!f)
            return TABLE_OK;
        fputs("k,exponent [1/s],error [1/s]\n", f);
        const json_t *ex = array_member(ly, "exponents"), *er = array_member(ly, "errors");
        for (size_t k = 0; k < json_array_size(ex); k++) {
            fprintf(f, "%zu,", k);
            put_json(f, json_array_get(ex, k));
            sep(f);
            put_json(f, json_array_get(er, k));
            eol(f);
        }
        return TABLE_OK;
    }
    if (!json_is_object(bly))
        return TABLE_ABSENT;
    if (!f)
        return TABLE_OK;
    const char *param = sweep_param(doc, b);
    fputs("index,", f);
    put_param_header(f, param);
    fputs(",k,exponent [1/s],error [1/s]\n", f);
    const json_t *vals = array_member(b, "values"), *ex = array_member(bly, "exponents"),
                 *er = array_member(bly, "errors");
    for (size_t i = 0; i < json_array_size(vals); i++) {
        const json_t *e = json_array_get(ex, i), *r = json_array_get(er, i);
        for (size_t k = 0; k < json_array_size(e); k++) {
            fprintf(f, "%zu,", i);
            put_json(f, json_array_get(vals, i));
            fprintf(f, ",%zu,", k);
            put_json(f, json_array_get(e, k));
            sep(f);
            put_json(f, json_array_get(r, k));
            eol(f);
        }
    }
    return TABLE_OK;
}

/* failures: index, <param> [unit], cause, where, t [s], speed [rad/s],
 * whirl, detail: the failed points of a sweep, one row each. */
static table_status table_failures(FILE *f, const json_t *doc)
{
    const json_t *sec = sweep_section(doc);
    if (!sec)
        return TABLE_ABSENT;
    if (!f)
        return TABLE_OK;
    const char *param = sweep_param(doc, sec);
    fputs("index,", f);
    put_param_header(f, param);
    fputs(",cause,where,at t [s],at speed [rad/s],whirl,detail\n", f);
    size_t k;
    const json_t *fl;
    json_array_foreach(array_member(sec, "failures"), k, fl) {
        const json_t *p = json_object_get(fl, "problem");
        put_json(f, json_object_get(fl, "index"));
        sep(f);
        put_json(f, json_object_get(fl, "value"));
        static const char *const keys[] = {"cause", "where", "t", "speed", "whirl", "detail"};
        put_members(f, p, keys, sizeof keys / sizeof keys[0]);
        eol(f);
    }
    return TABLE_OK;
}

static const struct {
    const char *name;
    table_status (*write)(FILE *f, const json_t *doc);
} tables[] = {
    {"orbit", table_orbit},       {"spectrum", table_spectrum},
    {"peaks", table_peaks},       {"poincare", table_poincare},
    {"rub", table_rub},           {"bearings", table_bearings},
    {"bifurcation", table_bifurcation},
    {"waterfall", table_waterfall}, {"campbell", table_campbell},
    {"regime_map", table_regime_map}, {"sfd", table_sfd},
    {"failures", table_failures}, {"continuation", table_continuation},
    {"bifurcation_points", table_bifurcation_points}, {"multipliers", table_multipliers},
    {"lyapunov", table_lyapunov}, {"unbalance_response", table_unbalance},
    {"unbalance_peaks", table_unbalance_peaks}, {"campbell_shapes", table_campbell_shapes},
    {"campbell_crossings", table_campbell_crossings},
    {"campbell_thresholds", table_campbell_thresholds},
    {"campbell_support_shapes", table_campbell_support_shapes},
    {"critical_speed_map", table_critical_map},
    {"support_intersections", table_support_intersections},
    {"frequency_response", table_frequency},
    {"frequency_peaks", table_frequency_peaks},
    {"operating_points", table_operating_points},
};
#define N_TABLES (sizeof tables / sizeof tables[0])

/* The analysis's main table: the sweep's own (a continuation's branch), a
 * periodic orbit's multipliers, else the orbit. */
static const char *default_table(const json_t *doc)
{
    static const char *const order[] = {"bifurcation", "waterfall", "campbell", "regime_map",
                                        "continuation", "unbalance_response",
                                        "critical_speed_map", "frequency_response", "orbit"};
    for (size_t i = 0; i < sizeof order / sizeof order[0]; i++)
        if (json_object_get(doc, order[i]))
            return order[i];
    if (json_object_get(doc, "periodic"))
        return "multipliers";
    return "orbit";
}

/* ---- the entry point --------------------------------------------------------- */

static char *bad_table(const json_t *doc, const char *table)
{
    char have[256] = "", detail[400];
    size_t n = 0;
    for (size_t i = 0; i < N_TABLES; i++) {
        int ok = tables[i].write(NULL, doc) == TABLE_OK;
        if (ok && n + strlen(tables[i].name) + 3 < sizeof have)
            n += (size_t)snprintf(have + n, sizeof have - n, "%s%s", n ? ", " : "",
                                  tables[i].name);
    }
    snprintf(detail, sizeof detail, "the result has no table '%s' (it has: %s)", table,
             n ? have : "none");
    return api_problem(400, "Invalid request", detail);
}

char *api_result_csv(const char *result_json, size_t len, const char *table, char **problem)
{
    json_error_t jerr;
    char *text = NULL;
    size_t text_len = 0;
    *problem = NULL;
    json_t *doc = json_loadb(result_json, len, 0, &jerr);
    const char *schema = json_string_value(json_object_get(doc, "schema"));
    if (!json_is_object(doc) || !schema || strncmp(schema, "rotor-result/", 13) != 0) {
        char detail[300];
        if (!doc)
            snprintf(detail, sizeof detail, "not a result document: %s (line %d, column %d)",
                     jerr.text, jerr.line, jerr.column);
        else
            snprintf(detail, sizeof detail,
                     "not a result document (no \"schema\": \"rotor-result/...\")");
        *problem = api_problem(400, "Invalid request", detail);
        json_decref(doc);
        return NULL;
    }
    if (table == NULL || table[0] == '\0')
        table = default_table(doc);
    size_t i = 0;
    while (i < N_TABLES && strcmp(tables[i].name, table) != 0)
        i++;
    FILE *f = i < N_TABLES ? open_memstream(&text, &text_len) : NULL;
    if (i < N_TABLES && !f)
        goto fail;   /* out of memory */
    if (i == N_TABLES || tables[i].write(f, doc) != TABLE_OK) {
        if (f)
            fclose(f);
        free(text);
        *problem = bad_table(doc, table);
        json_decref(doc);
        return NULL;
    }
    int bad = ferror(f);
    bad |= fclose(f) != 0;
    if (bad)
        goto fail;
    json_decref(doc);
    return text;
fail:
    free(text);
    json_decref(doc);
    return NULL;
}
