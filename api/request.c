/* api/request.c - validation and normalisation of a request document.
 *
 * One pass collects every bad field (with its JSON pointer) and fills the
 * core structs; the normalised request is then written from those structs,
 * not copied from the input, so that two requests meaning the same run give
 * the same canonical text and hash whatever they stated or left out.
 * Checks that depend on the model (rub keys, node names, model sweep paths)
 * are skipped while the model itself has errors, so that one mistake is
 * reported once.
 */
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "api/internal.h"

static const char *const TOP_KEYS[] = {"analysis", "speed", "attitude", "G",      "rub",   "maneuver",
                                       "preset",   "model", "solver",   "output", "sweep", "name",
                                       "tags",     "linearisation", NULL};
/* ANALYSES: api_analysis_names (api/analyses.c), in the order of
 * rotor_analysis; ATTITUDES in the order of rotor_attitude */
#define ANALYSES api_analysis_names
static const char *const ATTITUDES[] = {"none", "pitch", "yaw", "roll", "custom", NULL};
/* linearisation, in the order of rotor_linearise */
static const char *const LINEARISATIONS[] = {"rest", "loaded", NULL};
/* solver.transient, in the order of rotor_transient */
static const char *const TRANSIENTS[] = {"fixed", "auto", NULL};
static const char *const MANEUVER_KEYS[] = {"v", "sense", "custom", NULL};
static const char *const CUSTOM_KEYS[] = {"omega", "alpha", "accel", NULL};
static const char *const SOLVER_KEYS[] = {"steps_per_rev", "transient", "transient_revs",
                                          "record_revs",   "beta",      "gamma",
                                          "tol",           "max_iter",  "bound",
                                          "period_revs",   NULL};
static const char *const OUTPUT_KEYS[] = {"nodes", "max_points", "spectrum_max_order",
                                          "lyapunov", "operating_speeds", NULL};
static const char *const SWEEP_KEYS[] = {"param", "from", "to", "step", "values",
                                         "continuation", "dof", "max_zeta", NULL};
/* a frequency response's: the excitation frequency and the force's DOF */
static const char *const FRF_SWEEP_KEYS[] = {"param", "from", "to", "step", "values", "input",
                                             NULL};
static const api_range FREQUENCY_RANGE = {0.0, 1e6, 0, 0};
static const char *const MAP_SWEEP_KEYS[] = {"x", "y", "continuation", "dof", NULL};
static const char *const AXIS_KEYS[] = {"param", "from", "to", "step", "values", NULL};
/* a critical speed map's: the support stiffness (log-spaced or listed),
 * the Campbell speeds at each, the bearings it sets */
static const char *const CS_SWEEP_KEYS[] = {"param", "from", "to", "points", "values",
                                            "speeds", "bearings", "synchronous", NULL};
static const char *const CS_SPEED_KEYS[] = {"from", "to", "step", "values", NULL};
/* a continuation's sweep: a range walked by arclength, no list of values */
static const char *const CONT_SWEEP_KEYS[] = {"param", "from", "to", "step", "max_points",
                                              "doubled", "dof", NULL};

#define R_ANY {-INFINITY, INFINITY, 0, 0}
#define R_NONNEG {0.0, INFINITY, 0, 0}
#define R_POS {0.0, INFINITY, 1, 0}

static const api_range SPEED_RANGE = {0.0, 20000.0, 1, 0};
static const api_range CAMPBELL_SPEED_RANGE = {0.0, 20000.0, 0, 0};
static const api_range G_RANGE = {0.0, 50.0, 0, 0};

/* ---- node names ------------------------------------------------------- */

static int all_digits(const char *s)
{
    size_t n = strlen(s);
    return n > 0 && n <= 6 && strspn(s, "0123456789") == n;
}

static int dof_in_layout(const rotor_layout *l, api_node_ref ref)
{
    if (ref.casing)
        return rotor_layout_casing(l, ref.index);
    return ref.ring ? rotor_layout_ring(l, ref.index) : rotor_layout_node(l, ref.shaft, ref.index);
}

int api_dof_of(const rotor_model *m, api_node_ref ref)
{
    rotor_layout l;
    rotor_layout_of(m, &l);
    return dof_in_layout(&l, ref);
}

int api_dof_in(const rotor_system *sys, api_node_ref ref)
{
    return dof_in_layout(rotor_system_layout(sys), ref);
}

/* "nodeN" -> N (1..nodes of shaft s), else -1. */
static int node_number(const rotor_model *m, int s, const char *name)
{
    if (strncmp(name, "node", 4) != 0 || !all_digits(name + 4))
        return -1;
    long k = strtol(name + 4, NULL, 10);
    return k >= 1 && k <= rotor_model_shaft_nodes(m, s) ? (int)k : -1;
}

/* disk name, bearing name (its inner race's node), "<bearing>.ring",
 * "ringN" (= "bearingN.ring"), casing name (docs/supports.md), "nodeN"
 * (one shaft), "<shaft>.nodeN", "<shaft>.<disk or bearing>".  0 on
 * success; otherwise why to *why. */
static int resolve_node(const rotor_model *m, const char *name, api_node_ref *ref,
                        const char **why)
{
    char bname[API_NAME_LEN];
    const char *bearing = NULL;
    size_t n = strlen(name);
    *why = "not a node of the model (disk, bearing, <bearing>.ring, ringN, casing, nodeN or "
           "<shaft>.nodeN)";
    int i = rotor_model_casing(m, name);
    if (i >= 0) {
        *ref = (api_node_ref){0, 0, i, 1};
        return 0;
    }
    i = api_model_disk(m, name);
    if (i >= 0) {
        *ref = (api_node_ref){0, m->disks[i].shaft, m->disks[i].node, 0};
        return 0;
    }
    i = api_model_bearing(m, name);
    if (i >= 0) {
        *ref = (api_node_ref){0, m->bearings[i].shaft, m->bearings[i].node, 0};
        return 0;
    }
    if (n > 5 && n < sizeof bname && strcmp(name + n - 5, ".ring") == 0) {
        memcpy(bname, name, n - 5);
        bname[n - 5] = '\0';
        bearing = bname;
    } else if (strncmp(name, "ring", 4) == 0 && all_digits(name + 4)) {
        snprintf(bname, sizeof bname, "bearing%s", name + 4);
        bearing = bname;
    }
    if (bearing) {
        i = api_model_bearing(m, bearing);
        if (i < 0 || m->bearings[i].type != ROTOR_BEARING_BALL || m->bearings[i].outer_shaft >= 0)
            return -1;
        *ref = (api_node_ref){1, 0, i, 0};
        return 0;
    }
    const char *dot = strchr(name, '.');
    if (dot && (size_t)(dot - name) < sizeof bname) {
        memcpy(bname, name, (size_t)(dot - name));
        bname[dot - name] = '\0';
        int s = rotor_model_shaft(m, bname);
        if (s < 0)
            return -1;
        int k = node_number(m, s, dot + 1);
        if (k > 0) {
            *ref = (api_node_ref){0, s, k, 0};
            return 0;
        }
        int d = api_model_disk(m, dot + 1), b = api_model_bearing(m, dot + 1);
        if (d >= 0 && m->disks[d].shaft == s) {
            *ref = (api_node_ref){0, s, m->disks[d].node, 0};
            return 0;
        }
        if (b >= 0 && m->bearings[b].shaft == s) {
            *ref = (api_node_ref){0, s, m->bearings[b].node, 0};
            return 0;
        }
        if (b >= 0 && m->bearings[b].outer_shaft == s) {
            *ref = (api_node_ref){0, s, m->bearings[b].outer_node, 0};
            return 0;
        }
        return -1;
    }
    if (strncmp(name, "node", 4) == 0 && all_digits(name + 4)) {
        if (m->n_shafts != 1) {
            *why = "ambiguous: the model has several shafts; name the node <shaft>.nodeN";
            return -1;
        }
        int k = node_number(m, 0, name);
        if (k > 0) {
            *ref = (api_node_ref){0, 0, k, 0};
            return 0;
        }
    }
    return -1;
}

/* The default output node: disk1, else the first disk, else node 1 of the
 * first shaft (as core's rotor_run_defaults). */
static void default_node(const rotor_model *m, char *out, size_t n)
{
    if (api_model_disk(m, "disk1") >= 0)
        snprintf(out, n, "disk1");
    else if (m->n_disks > 0)
        snprintf(out, n, "%s", m->disks[0].name);
    else if (m->n_shafts == 1)
        snprintf(out, n, "node1");
    else
        snprintf(out, n, "%s.node1", m->n_shafts > 0 ? m->shafts[0].name : "shaft");
}

/* ---- sweep parameters ----------------------------------------------------- */

typedef struct api_field {
    const char *path;
    size_t offset;
    api_range range;
} api_field;

static const api_field DISK_FIELDS[] = {
    {"m", offsetof(rotor_disk, m), R_NONNEG},
    {"Id", offsetof(rotor_disk, Id), R_NONNEG},
    {"Ip", offsetof(rotor_disk, Ip), R_NONNEG},
    {"e", offsetof(rotor_disk, e), R_NONNEG},
    {"phase", offsetof(rotor_disk, phase), R_ANY},
    {"rub.delta", offsetof(rotor_disk, rub_delta), R_NONNEG},
    {"rub.k_o", offsetof(rotor_disk, rub_k_o), R_NONNEG},
    {"rub.mu", offsetof(rotor_disk, rub_mu), R_NONNEG},
    {"rub.stator.x", offsetof(rotor_disk, stator_x), R_ANY},
    {"rub.stator.y", offsetof(rotor_disk, stator_y), R_ANY},
    {NULL, 0, R_ANY}};
static const api_field BALL_FIELDS[] = {
    {"Kb", offsetof(rotor_bearing, Kb), R_POS},
    {"delta0", offsetof(rotor_bearing, delta0), {-1e-4, INFINITY, 0, 0}},
    {"r_i", offsetof(rotor_bearing, r_i), R_POS},
    {"R_o", offsetof(rotor_bearing, R_o), R_POS},
    {"ring.m", offsetof(rotor_bearing, ring_m), R_POS},
    {"ring.k", offsetof(rotor_bearing, ring_k), R_NONNEG},
    {"ring.c", offsetof(rotor_bearing, ring_c), R_NONNEG},
    {"ring.sfd.R", offsetof(rotor_bearing, sfd.R), R_POS},
    {"ring.sfd.L", offsetof(rotor_bearing, sfd.L), R_POS},
    {"ring.sfd.c", offsetof(rotor_bearing, sfd.c), R_POS},
    {"ring.sfd.mu", offsetof(rotor_bearing, sfd.mu), R_POS},
    {"ring.sfd.k", offsetof(rotor_bearing, sfd.k), R_NONNEG},
    {"ring.sfd.p_cav", offsetof(rotor_bearing, sfd.p_cav), R_NONNEG},
    {NULL, 0, R_ANY}};
static const api_field CASING_FIELDS[] = {
    {"m", offsetof(rotor_casing, m), R_POS},   {"kx", offsetof(rotor_casing, kx), R_POS},
    {"ky", offsetof(rotor_casing, ky), R_POS}, {"cx", offsetof(rotor_casing, cx), R_NONNEG},
    {"cy", offsetof(rotor_casing, cy), R_NONNEG}, {"z", offsetof(rotor_casing, z), R_ANY},
    {NULL, 0, R_ANY}};
static const api_field LINEAR_FIELDS[] = {
    {"kxx", offsetof(rotor_bearing, kxx), R_NONNEG}, {"kyy", offsetof(rotor_bearing, kyy), R_NONNEG},
    {"cxx", offsetof(rotor_bearing, cxx), R_NONNEG}, {"cyy", offsetof(rotor_bearing, cyy), R_NONNEG},
    {"kxy", offsetof(rotor_bearing, kxy), R_ANY},    {"kyx", offsetof(rotor_bearing, kyx), R_ANY},
    {"cxy", offsetof(rotor_bearing, cxy), R_ANY},    {"cyx", offsetof(rotor_bearing, cyx), R_ANY},
    {NULL, 0, R_ANY}};
static const api_field ELEMENT_FIELDS[] = {{"L", offsetof(rotor_element, L), R_POS},
                                           {"R", offsetof(rotor_element, R), R_POS},
                                           {"r", offsetof(rotor_element, r), R_NONNEG},
                                           {"E", offsetof(rotor_element, E), R_POS},
                                           {"rho", offsetof(rotor_element, rho), R_POS},
                                           {NULL, 0, R_ANY}};
static const api_field SHAFT_FIELDS[] = {{"E", offsetof(rotor_shaft, E), R_POS},
                                         {"rho", offsetof(rotor_shaft, rho), R_POS},
                                         {"z0", offsetof(rotor_shaft, z0), R_ANY},
                                         {"speed_ratio", offsetof(rotor_shaft, speed_ratio),
                                          {-100.0, 100.0, 0, 0}},
                                         {"nu", offsetof(rotor_shaft, nu), {-1.0, 0.5, 1, 1}},
                                         {"internal_damping",
                                          offsetof(rotor_shaft, internal_damping),
                                          {0.0, 1.0, 0, 0}},
                                         {NULL, 0, R_ANY}};
static const api_field MODEL_FIELDS[] = {
    {"damping.zeta1", offsetof(rotor_model, zeta1), {0.0, 1.0, 0, 1}},
    {"damping.zeta2", offsetof(rotor_model, zeta2), {0.0, 1.0, 0, 1}},
    {"damping.alpha", offsetof(rotor_model, alpha), R_NONNEG},
    {"damping.beta", offsetof(rotor_model, beta), R_NONNEG},
    {"g", offsetof(rotor_model, g), R_NONNEG},
    {NULL, 0, R_ANY}};

static const api_field *find_field(const api_field *t, const char *path)
{
    for (; t->path; t++)
        if (strcmp(t->path, path) == 0)
            return t;
    return NULL;
}

/* Walks a dotted path ("disks.disk1.rub.k_o", "shaft.elements.0.L") in the
 * normalised model document; the number there, or NULL. */
static const json_t *model_path_number(const json_t *mj, const char *path)
{
    char buf[API_NAME_LEN * 2];
    snprintf(buf, sizeof buf, "%s", path);
    const json_t *at = mj;
    for (char *save = NULL, *tok = strtok_r(buf, ".", &save); tok && at;
         tok = strtok_r(NULL, ".", &save)) {
        if (json_is_array(at))
            at = all_digits(tok) ? json_array_get(at, strtoul(tok, NULL, 10)) : NULL;
        else
            at = json_object_get(at, tok);
    }
    return json_is_number(at) ? at : NULL;
}

/* Resolves a sweep parameter name to a setter; NULL or the reason it is not
 * one (for "/sweep/param"). */
static const char *resolve_param(const char *name, const rotor_model *m, const json_t *mj,
                                 rotor_analysis analysis, api_param *p)
{
    const api_field *f;
    memset(p, 0, sizeof *p);
    p->kind = API_PARAM_MODEL;
    p->index = -1;
    if (analysis == ROTOR_ANALYSIS_FREQUENCY_RESPONSE) {
        if (strcmp(name, "frequency") != 0)
            return "must be frequency (the excitation's, rad/s) for frequency_response";
        p->kind = API_PARAM_FREQUENCY;
        p->range = FREQUENCY_RANGE;
        return NULL;
    }
    if (strcmp(name, "speed") == 0) {
        p->kind = API_PARAM_SPEED;
        p->range = analysis == ROTOR_ANALYSIS_CAMPBELL || analysis == ROTOR_ANALYSIS_UNBALANCE
                       ? CAMPBELL_SPEED_RANGE
                       : SPEED_RANGE;
        return NULL;
    }
    if (analysis == ROTOR_ANALYSIS_CAMPBELL)
        return "must be speed for campbell";
    if (analysis == ROTOR_ANALYSIS_UNBALANCE)
        return "must be speed for unbalance_response";
    if (strcmp(name, "G") == 0) {
        p->kind = API_PARAM_G;
        p->range = G_RANGE;
        return NULL;
    }
    if (strcmp(name, "maneuver.v") == 0) {
        p->kind = API_PARAM_V;
        p->range = API_POS;
        return NULL;
    }
    /* shorthands: every disk / every bearing of the type */
    if ((f = find_field(DISK_FIELDS, name)) && strncmp(name, "rub.stator", 10) != 0) {
        if (m->n_disks == 0)
            return "the model has no disks";
        p->target = API_TARGET_DISK;
        p->offset = f->offset;
        p->range = f->range;
        return NULL;
    }
    int ball = find_field(BALL_FIELDS, name) != NULL;
    if (ball || find_field(LINEAR_FIELDS, name)) {
        rotor_bearing_type type = ball ? ROTOR_BEARING_BALL : ROTOR_BEARING_LINEAR;
        int n = 0, sfd = strncmp(name, "ring.sfd.", 9) == 0;
        for (int b = 0; b < m->n_bearings; b++)
            n += m->bearings[b].type == type && (!sfd || m->bearings[b].sfd.on);
        if (n == 0)
            return sfd ? "the model has no squeeze-film dampers"
                       : ball ? "the model has no ball bearings" : "the model has no linear bearings";
        for (int b = 0; !ball && b < m->n_bearings; b++)
            if (m->bearings[b].type == ROTOR_BEARING_LINEAR && m->bearings[b].n_table > 0)
                return "a bearing tabulated over speed takes its coefficients from its table";
        f = find_field(ball ? BALL_FIELDS : LINEAR_FIELDS, name);
        p->target = API_TARGET_BEARING;
        p->bearing_type = type;
        p->offset = f->offset;
        p->range = f->range;
        return NULL;
    }
    /* full paths into the model */
    if (!model_path_number(mj, name))
        return "not speed, G, maneuver.v, a shorthand, or a number in the model";
    char head[API_NAME_LEN * 2];
    snprintf(head, sizeof head, "%s", name);
    char *dot1 = strchr(head, '.');
    char *dot2 = dot1 ? strchr(dot1 + 1, '.') : NULL;
    if ((f = find_field(MODEL_FIELDS, name))) {
        p->target = API_TARGET_MODEL;
    } else if (dot2 && strncmp(head, "disks.", 6) == 0) {
        *dot2 = '\0';
        p->target = API_TARGET_DISK;
        p->index = api_model_disk(m, dot1 + 1);
        f = find_field(DISK_FIELDS, dot2 + 1);
    } else if (dot2 && strncmp(head, "casings.", 8) == 0) {
        *dot2 = '\0';
        p->target = API_TARGET_CASING;
        p->index = rotor_model_casing(m, dot1 + 1);
        f = find_field(CASING_FIELDS, dot2 + 1);
    } else if (dot2 && strncmp(head, "bearings.", 9) == 0) {
        *dot2 = '\0';
        p->target = API_TARGET_BEARING;
        p->index = api_model_bearing(m, dot1 + 1);
        if (p->index >= 0)
            f = find_field(m->bearings[p->index].type == ROTOR_BEARING_BALL ? BALL_FIELDS
                                                                             : LINEAR_FIELDS,
                           dot2 + 1);
    } else if (strncmp(head, "shaft.", 6) == 0 || (dot2 && strncmp(head, "shafts.", 7) == 0)) {
        /* "shaft.<member>" (one-shaft form) or "shafts.<name>.<member>";
         * member: E, rho, z0, speed_ratio, nu, internal_damping or
         * elements.<i>.<L, R, r, E, rho> */
        int sh = 0;
        char *rest = dot1 + 1;
        if (head[5] == 's') {
            *dot2 = '\0';
            sh = rotor_model_shaft(m, dot1 + 1);
            rest = dot2 + 1;
        }
        if (sh >= 0 && strncmp(rest, "elements.", 9) == 0) {
            char *dot3 = strchr(rest + 9, '.');
            int i = (int)strtol(rest + 9, NULL, 10);
            if (dot3 && i >= 0 && i < m->shafts[sh].n_elements) {
                p->target = API_TARGET_ELEMENT;
                p->index = m->shafts[sh].first + i;
                f = find_field(ELEMENT_FIELDS, dot3 + 1);
            }
        } else if (sh >= 0) {
            p->target = API_TARGET_SHAFT;
            p->index = sh;
            f = find_field(SHAFT_FIELDS, rest);
        }
    }
    if (!f || p->index < -1)
        return "not a parameter that can be swept (a real number of the model)";
    p->offset = f->offset;
    p->range = f->range;
    return NULL;
}

rotor_status api_param_apply(void *ctx, double v, rotor_point *p, rotor_error *err)
{
    const api_param *a = ctx;
    (void)err;   /* values were range-checked when the job was created */
    switch (a->kind) {
    case API_PARAM_SPEED: p->run.speed = v; return ROTOR_OK;
    case API_PARAM_G: p->run.maneuver.G = v; return ROTOR_OK;
    case API_PARAM_V: p->run.maneuver.v = v; return ROTOR_OK;
    case API_PARAM_MODEL: break;
    case API_PARAM_SUPPORT: return rotor_model_support(&p->model, v, (unsigned)a->index, err);
    case API_PARAM_FREQUENCY: p->run.excitation = v; return ROTOR_OK;
    }
    rotor_model *m = &p->model;
    switch (a->target) {
    case API_TARGET_MODEL: *(double *)((char *)m + a->offset) = v; break;
    case API_TARGET_DISK:
        for (int d = 0; d < m->n_disks; d++)
            if (a->index < 0 || a->index == d)
                *(double *)((char *)&m->disks[d] + a->offset) = v;
        break;
    case API_TARGET_BEARING:
        for (int b = 0; b < m->n_bearings; b++)
            if (a->index == b || (a->index < 0 && (int)m->bearings[b].type == a->bearing_type))
                *(double *)((char *)&m->bearings[b] + a->offset) = v;
        break;
    case API_TARGET_ELEMENT:
        for (int i = 0; i < m->n_elements; i++)
            if (a->index < 0 || a->index == i)
                *(double *)((char *)&m->elements[i] + a->offset) = v;
        break;
    case API_TARGET_SHAFT:
        for (int i = 0; i < m->n_shafts; i++)
            if (a->index < 0 || a->index == i)
                *(double *)((char *)&m->shafts[i] + a->offset) = v;
        break;
    case API_TARGET_CASING:
        for (int i = 0; i < m->n_casings; i++)
            if (a->index < 0 || a->index == i)
                *(double *)((char *)&m->casings[i] + a->offset) = v;
        break;
    }
    return ROTOR_OK;
}

/* ---- the request ----------------------------------------------------------- */

/* An array of 3 finite numbers, zeros when absent. */
static void get_vec3(const json_t *obj, const char *key, const char *base, double out[3],
                     api_errors *e)
{
    char ptr[API_PTR_LEN];
    const json_t *v = json_object_get(obj, key);
    out[0] = out[1] = out[2] = 0;
    if (!v)
        return;
    api_ptr_key(ptr, base, key);
    if (!json_is_array(v) || json_array_size(v) != 3) {
        api_errors_add(e, ptr, "must be an array of 3 numbers");
        return;
    }
    for (size_t i = 0; i < 3; i++) {
        const json_t *x = json_array_get(v, i);
        if (!json_is_number(x)) {
            char ip[API_PTR_LEN];
            api_ptr_index(ip, ptr, i);
            api_errors_add(e, ip, "must be a finite number");
            continue;
        }
        out[i] = json_number_value(x);
    }
}

static void parse_maneuver(const json_t *doc, rotor_maneuver *mv, api_errors *e)
{
    const json_t *mj = api_get_object(doc, "maneuver", "", 0, e);
    api_check_members(mj, "/maneuver", MANEUVER_KEYS, e);
    api_get_real(mj, "v", "/maneuver", 0, 200.0, API_POS, &mv->v, e);
    api_get_int(mj, "sense", "/maneuver", 0, 1, -1, 1, &mv->sense, e);
    if (mv->sense == 0) {
        api_errors_add(e, "/maneuver/sense", "must be 1 or -1");
        mv->sense = 1;
    }
    const json_t *cj = api_get_object(mj, "custom", "/maneuver", 0, e);
    api_check_members(cj, "/maneuver/custom", CUSTOM_KEYS, e);
    get_vec3(cj, "omega", "/maneuver/custom", mv->omega, e);
    get_vec3(cj, "alpha", "/maneuver/custom", mv->alpha, e);
    get_vec3(cj, "accel", "/maneuver/custom", mv->accel, e);
}

static void parse_solver(const json_t *doc, rotor_solver *s, api_errors *e)
{
    static const api_range beta_r = {0.0, 0.5, 1, 0}, gamma_r = {0.5, 1.0, 0, 0},
                           tol_r = {1e-15, 1e-3, 0, 0}, bound_r = {0.0, 1.0, 1, 0};
    const json_t *sj = api_get_object(doc, "solver", "", 0, e);
    api_check_members(sj, "/solver", SOLVER_KEYS, e);
    api_get_int(sj, "steps_per_rev", "/solver", 0, 256, 16, 4096, &s->steps_per_rev, e);
    int transient = ROTOR_TRANSIENT_FIXED;
    api_get_enum(sj, "transient", "/solver", 0, ROTOR_TRANSIENT_FIXED, TRANSIENTS, &transient, e);
    s->transient = (rotor_transient)transient;
    api_get_int(sj, "transient_revs", "/solver", 0, 300, 0, 100000, &s->transient_revs, e);
    api_get_int(sj, "record_revs", "/solver", 0, 128, 8, 4096, &s->record_revs, e);
    api_get_real(sj, "beta", "/solver", 0, 0.25, beta_r, &s->beta, e);
    api_get_real(sj, "gamma", "/solver", 0, 0.5, gamma_r, &s->gamma, e);
    api_get_real(sj, "tol", "/solver", 0, 1e-10, tol_r, &s->tol, e);
    api_get_int(sj, "max_iter", "/solver", 0, 50, 1, 1000, &s->max_iter, e);
    api_get_real(sj, "bound", "/solver", 0, 1e-2, bound_r, &s->bound, e);
}

static void parse_rub_flags(const json_t *doc, rotor_model *m, int model_ok, api_errors *e)
{
    const json_t *rj = api_get_object(doc, "rub", "", 0, e);
    size_t n;
    const char **keys = api_sorted_keys(rj, &n);
    if (n && !keys) {
        e->oom = 1;
        return;
    }
    for (size_t i = 0; i < n; i++) {
        char ptr[API_PTR_LEN];
        const json_t *v = json_object_get(rj, keys[i]);
        api_ptr_key(ptr, "/rub", keys[i]);
        int d = api_model_disk(m, keys[i]);
        if (!json_is_boolean(v))
            api_errors_add(e, ptr, "must be true or false");
        else if (model_ok && d < 0)
            api_errors_add(e, ptr, "not a disk of the model");
        else if (d >= 0 && json_is_true(v) && !(m->disks[d].rub_k_o > 0))
            api_errors_add(e, ptr,
                           "disk %s has no rub parameters: give model.disks.%s.rub "
                           "{delta, k_o > 0, mu} to switch its rub on",
                           keys[i], keys[i]);
        else if (d >= 0)
            m->disks[d].rub_on = json_is_true(v);
    }
    free(keys);
}

static void parse_output(const json_t *doc, api_request *req, int model_ok, api_errors *e)
{
    static const api_range order_r = {0.0, 1000.0, 1, 0};
    const json_t *oj = api_get_object(doc, "output", "", 0, e);
    const rotor_model *m = &req->base.model;
    api_check_members(oj, "/output", OUTPUT_KEYS, e);
    api_get_int(oj, "max_points", "/output", 0, 4096, 16, 1000000, &req->max_points, e);
    api_get_real(oj, "spectrum_max_order", "/output", 0, 10.0, order_r, &req->max_order, e);
    const json_t *nodes = json_object_get(oj, "nodes");
    if (!nodes) {
        req->n_out = 1;
        const char *why;
        default_node(m, req->out_name[0], API_NAME_LEN);
        if (model_ok && resolve_node(m, req->out_name[0], &req->out_ref[0], &why) != 0)
            api_errors_add(e, "/output/nodes", "the model has no default node");
        return;
    }
    if (!json_is_array(nodes) || json_array_size(nodes) < 1 ||
        json_array_size(nodes) > ROTOR_MAX_OUTPUT_NODES) {
        api_errors_add(e, "/output/nodes", "must be an array of 1..%d node names",
                       ROTOR_MAX_OUTPUT_NODES);
        return;
    }
    for (size_t i = 0; i < json_array_size(nodes); i++) {
        char ptr[API_PTR_LEN];
        const json_t *v = json_array_get(nodes, i);
        api_ptr_index(ptr, "/output/nodes", i);
        if (!json_is_string(v) || json_string_length(v) >= API_NAME_LEN) {
            api_errors_add(e, ptr, "must be a node name");
            continue;
        }
        const char *name = json_string_value(v);
        int dup = 0;
        for (int k = 0; k < req->n_out; k++)
            dup |= strcmp(req->out_name[k], name) == 0;
        if (dup) {
            api_errors_add(e, ptr, "duplicate node");
            continue;
        }
        api_node_ref ref = {0, 0, 1, 0};
        const char *why;
        if (model_ok && resolve_node(m, name, &ref, &why) != 0) {
            api_errors_add(e, ptr, "%s", why);
            continue;
        }
        snprintf(req->out_name[req->n_out], API_NAME_LEN, "%s", name);
        req->out_ref[req->n_out++] = ref;
    }
}

/* One sweep axis being read: where its parts go. */
typedef struct axis_out {
    char *param_name;            /* API_NAME_LEN * 2 */
    api_param *param;
    double **values;
    int *n_values;
    api_sweep_form *form;
} axis_out;

static int set_values(axis_out *a, int n, api_errors *e)
{
    *a->values = malloc((size_t)n * sizeof **a->values);
    if (!*a->values) {
        e->oom = 1;
        return -1;
    }
    *a->n_values = n;
    return 0;
}

/* A DOF member sj[key]: "<node>.x" or "<node>.y" (absent: the default
 * node's, component def_comp) into name (API_NAME_LEN + 2), *ref and
 * *comp (0 x, 1 y); errors at ptr. */
static void parse_node_dof(const json_t *sj, const char *key, const char *ptr, int def_comp,
                           api_request *req, int model_ok, char *name, api_node_ref *ref,
                           int *comp, api_errors *e)
{
    rotor_model *m = &req->base.model;
    const json_t *dj = json_object_get(sj, key);
    if (dj && (!json_is_string(dj) || json_string_length(dj) >= API_NAME_LEN)) {
        api_errors_add(e, ptr, "must be <node>.x or <node>.y");
        return;
    }
    if (dj) {
        snprintf(name, API_NAME_LEN + 2, "%s", json_string_value(dj));
    } else {
        char node0[API_NAME_LEN];
        default_node(m, node0, sizeof node0);
        snprintf(name, API_NAME_LEN + 2, "%s.%c", node0, def_comp ? 'y' : 'x');
    }
    char node[API_NAME_LEN + 2];
    snprintf(node, sizeof node, "%s", name);
    char *dot = strrchr(node, '.');
    if (!dot || (strcmp(dot, ".x") != 0 && strcmp(dot, ".y") != 0)) {
        api_errors_add(e, ptr, "must be <node>.x or <node>.y");
        return;
    }
    *comp = dot[1] == 'y';
    *dot = '\0';
    const char *why;
    if (model_ok && resolve_node(m, node, ref, &why) != 0)
        api_errors_add(e, ptr, "%s: %s", node, why);
}

/* sweep.dof: the kept DOF (default the default node's y). */
static void parse_sweep_dof(const json_t *sj, api_request *req, int model_ok, api_errors *e)
{
    parse_node_dof(sj, "dof", "/sweep/dof", 1, req, model_ok, req->dof_name, &req->dof_ref,
                   &req->dof_comp, e);
}

/* sweep.input of a frequency response: the DOF of the unit force
 * (default the default node's x). */
static void parse_frf_input(const json_t *sj, api_request *req, int model_ok, api_errors *e)
{
    parse_node_dof(sj, "input", "/sweep/input", 0, req, model_ok, req->input_name,
                   &req->input_ref, &req->input_comp, e);
}

/* Checks that model parameter values v[0..n-1] make models core accepts. */
static void check_model_values(api_request *req, const double *v, int n, api_errors *e)
{
    if (req->param.kind != API_PARAM_MODEL)
        return;
    rotor_point *p = malloc(sizeof *p);
    if (!p) {
        e->oom = 1;
        return;
    }
    for (int i = 0; i < n; i++) {
        rotor_error err;
        memset(&err, 0, sizeof err);
        p->model = req->base.model;
        api_param_apply(&req->param, v[i], p, &err);
        if (rotor_model_check(&p->model, &err) != ROTOR_OK) {
            api_errors_add(e, "/sweep", "at value %g: %s", v[i], err.msg);
            break;
        }
    }
    free(p);
}

/* The sweep of a continuation (docs/api.md): param, from, to, step (the
 * first arclength step), max_points, doubled, dof. */
static void parse_cont_sweep(const json_t *doc, api_request *req, const json_t *model_json,
                             int model_ok, api_sweep_form *form, api_errors *e)
{
    rotor_model *m = &req->base.model;
    const json_t *sj = api_get_object(doc, "sweep", "", 0, e);
    if (!sj && json_object_get(doc, "sweep"))
        return;
    api_check_members(sj, "/sweep", CONT_SWEEP_KEYS, e);
    api_get_bool(sj, "doubled", "/sweep", 0, &req->cont_doubled, e);
    api_get_int(sj, "max_points", "/sweep", 0, 200, 2, API_MAX_CONT_POINTS, &req->cont_max_points,
                e);
    const json_t *pj = json_object_get(sj, "param");
    int param_ok = 1;
    if (pj && (!json_is_string(pj) || json_string_length(pj) >= sizeof req->param_name)) {
        api_errors_add(e, "/sweep/param", "must be a parameter name");
        param_ok = 0;
    } else {
        snprintf(req->param_name, sizeof req->param_name, "%s", pj ? json_string_value(pj) : "speed");
        const char *why = NULL;
        if (model_ok || strcmp(req->param_name, "speed") == 0 ||
            strcmp(req->param_name, "G") == 0 || strcmp(req->param_name, "maneuver.v") == 0)
            why = resolve_param(req->param_name, m, model_json, req->analysis, &req->param);
        else
            param_ok = 0;
        if (why) {
            api_errors_add(e, "/sweep/param", "%s", why);
            param_ok = 0;
        }
    }
    int is_speed = strcmp(req->param_name, "speed") == 0;
    int need = !is_speed && (!json_object_get(sj, "from") || !json_object_get(sj, "to"));
    if (need)
        api_errors_add(e, "/sweep", "from and to required for param %s", req->param_name);
    form->range = 1;
    int ok = api_get_real(sj, "from", "/sweep", 0, 500, API_ANY, &form->from, e);
    ok = api_get_real(sj, "to", "/sweep", 0, 3000, API_ANY, &form->to, e) && ok;
    ok = api_get_real(sj, "step", "/sweep", 0, is_speed ? 50 : fabs(form->to - form->from) / 50,
                      API_ANY, &form->step, e) && ok;
    if (ok && !(form->step > 0)) {
        api_errors_add(e, "/sweep/step", "must be > 0");
        ok = 0;
    }
    if (ok && form->from == form->to) {
        api_errors_add(e, "/sweep/to", "must differ from from");
        ok = 0;
    }
    req->cont_from = form->from;
    req->cont_to = form->to;
    req->cont_step = form->step;
    if (ok && param_ok && !need) {
        char text[96];
        api_range_text(req->param.range, text, sizeof text);
        const double ends[2] = {form->from, form->to};
        for (int i = 0; i < 2; i++)
            if (!api_range_ok(req->param.range, ends[i])) {
                api_errors_add(e, i == 0 ? "/sweep/from" : "/sweep/to", "must be %s for param %s",
                               text, req->param_name);
                ok = 0;
            }
        if (ok)
            check_model_values(req, ends, 2, e);
    }
    parse_sweep_dof(sj, req, model_ok, e);
}

/* output.operating_speeds (unbalance_response, campbell): [min, max], 0 <
 * min <= max <= the speed range's top. */
static void parse_operating(const json_t *doc, api_request *req, api_errors *e)
{
    const json_t *oj = json_object_get(doc, "output");
    const json_t *v = json_is_object(oj) ? json_object_get(oj, "operating_speeds") : NULL;
    if (!v)
        return;
    if (req->analysis != ROTOR_ANALYSIS_UNBALANCE && req->analysis != ROTOR_ANALYSIS_CAMPBELL) {
        api_errors_add(e, "/output/operating_speeds",
                       "only for analysis unbalance_response or campbell");
        return;
    }
    if (!json_is_array(v) || json_array_size(v) != 2) {
        api_errors_add(e, "/output/operating_speeds",
                       "must be [min, max]: the operating speed range [rad/s]");
        return;
    }
    int bad = 0;
    for (size_t i = 0; i < 2; i++) {
        char ptr[API_PTR_LEN];
        api_ptr_index(ptr, "/output/operating_speeds", i);
        const json_t *x = json_array_get(v, i);
        double d = json_is_number(x) ? json_number_value(x) : NAN;
        if (!(d > 0 && d <= SPEED_RANGE.hi)) {
            api_errors_add(e, ptr, "must be a speed > 0 and <= %g rad/s", SPEED_RANGE.hi);
            bad = 1;
        }
        req->operating[i] = d;
    }
    if (!bad && req->operating[1] < req->operating[0]) {
        api_errors_add(e, "/output/operating_speeds/1", "must be >= the minimum, %g rad/s",
                       req->operating[0]);
        bad = 1;
    }
    req->has_operating = !bad;
}

/* linearisation (campbell, unbalance_response, frequency_response): what
 * the linear analysis linearises the bearings and dampers about, the
 * static equilibrium at rest or the operating point at each speed
 * (docs/model.md s6). */
static void parse_linearisation(const json_t *doc, api_request *req, api_errors *e)
{
    int at = ROTOR_LINEARISE_REST;
    if (!json_object_get(doc, "linearisation"))
        return;
    if (req->analysis != ROTOR_ANALYSIS_CAMPBELL && req->analysis != ROTOR_ANALYSIS_UNBALANCE &&
        req->analysis != ROTOR_ANALYSIS_FREQUENCY_RESPONSE) {
        api_errors_add(e, "/linearisation",
                       "only for the linear analyses campbell, unbalance_response and "
                       "frequency_response");
        return;
    }
    if (api_get_enum(doc, "linearisation", "", 0, 0, LINEARISATIONS, &at, e))
        req->base.run.linearise = (rotor_linearise)at;
}

/* solver.period_revs (periodic, continuation) and output.lyapunov
 * (response, bifurcation), docs/model.md s13. */
static void parse_stability(const json_t *doc, api_request *req, int model_ok, api_errors *e)
{
    const json_t *sj = json_object_get(doc, "solver");
    const json_t *oj = json_object_get(doc, "output");
    int periodic = req->analysis == ROTOR_ANALYSIS_PERIODIC ||
                   req->analysis == ROTOR_ANALYSIS_CONTINUATION;
    if (json_is_object(sj) && json_object_get(sj, "period_revs") && !periodic)
        api_errors_add(e, "/solver/period_revs", "only for analysis periodic or continuation");
    else if (json_is_object(sj))
        api_get_int(sj, "period_revs", "/solver", 0, 0, 0, API_MAX_PERIOD_REVS, &req->period_revs,
                    e);
    if (!json_is_object(oj) || !json_object_get(oj, "lyapunov"))
        return;
    int lyap_ok = req->analysis == ROTOR_ANALYSIS_RESPONSE ||
                  req->analysis == ROTOR_ANALYSIS_BIFURCATION ||
                  req->analysis == ROTOR_ANALYSIS_REGIME_MAP;
    if (!lyap_ok) {
        api_errors_add(e, "/output/lyapunov",
                       "only for analysis response, bifurcation or regime_map");
        return;
    }
    rotor_layout l;
    rotor_layout_of(&req->base.model, &l);
    int max = model_ok ? 2 * l.n : 1 << 20;
    api_get_int(oj, "lyapunov", "/output", 0, 0, 0, max, &req->lyapunov, e);
    if (req->lyapunov > 0 && req->base.run.solver.record_revs < ROTOR_LYAPUNOV_BLOCKS)
        api_errors_add(e, "/solver/record_revs", "must be >= %d with output.lyapunov",
                       ROTOR_LYAPUNOV_BLOCKS);
}

/* A sweep axis {param, from, to, step | values} under base ("/sweep",
 * "/sweep/x"): the parameter resolved to a setter, the values, each value
 * in the parameter's range and a model core accepts.  def_param (may be
 * NULL: none) takes the analysis's default values when none are given. */
static void parse_axis(const json_t *sj, const char *base, rotor_analysis analysis,
                       const char *def_param, rotor_model *m, const json_t *model_json,
                       int model_ok, axis_out *out, api_errors *e)
{
    static const double waterfall_g[4] = {2.5, 5, 7.5, 10};
    char ptr[API_PTR_LEN];
    api_sweep_form *form = out->form;
    /* param */
    const json_t *pj = json_object_get(sj, "param");
    int param_ok = 1;
    api_ptr_key(ptr, base, "param");
    if (!pj && !def_param) {
        api_errors_add(e, ptr, "required");
        param_ok = 0;
        out->param_name[0] = '\0';
    } else if (pj && (!json_is_string(pj) || json_string_length(pj) >= API_NAME_LEN * 2)) {
        api_errors_add(e, ptr, "must be a parameter name");
        param_ok = 0;
    } else {
        snprintf(out->param_name, API_NAME_LEN * 2, "%s", pj ? json_string_value(pj) : def_param);
        const char *why = NULL;
        if (model_ok || strcmp(out->param_name, "speed") == 0 ||
            strcmp(out->param_name, "G") == 0 || strcmp(out->param_name, "maneuver.v") == 0 ||
            strcmp(out->param_name, "frequency") == 0)
            why = resolve_param(out->param_name, m, model_json, analysis, out->param);
        else
            param_ok = 0;   /* model has errors: cannot judge a model path */
        if (why) {
            api_errors_add(e, ptr, "%s", why);
            param_ok = 0;
        }
    }

    /* values */
    int has_range = json_object_get(sj, "from") || json_object_get(sj, "to") ||
                    json_object_get(sj, "step");
    const json_t *vj = json_object_get(sj, "values");
    int values_ok = 0;
    char vptr[API_PTR_LEN];
    api_ptr_key(vptr, base, "values");
    form->range = 0;
    if (has_range && vj) {
        api_errors_add(e, vptr, "not allowed with from, to, step");
    } else if (!has_range && !vj) {
        if (def_param && (!pj || strcmp(out->param_name, def_param) == 0)) {
            if (analysis == ROTOR_ANALYSIS_WATERFALL) {
                if (set_values(out, 4, e) == 0) {
                    memcpy(*out->values, waterfall_g, sizeof waterfall_g);
                    values_ok = 1;
                }
            } else {
                form->range = 1;
                int from0 = analysis == ROTOR_ANALYSIS_CAMPBELL ||
                            analysis == ROTOR_ANALYSIS_UNBALANCE ||
                            analysis == ROTOR_ANALYSIS_FREQUENCY_RESPONSE;
                form->from = from0 ? 0 : 500;
                form->to = 3000;
                form->step = analysis == ROTOR_ANALYSIS_CAMPBELL ? 50 : 10;
                values_ok = 2;
            }
        } else {
            api_errors_add(e, base, "from, to and step, or values, required for param %s",
                           out->param_name);
        }
    } else if (has_range) {
        form->range = 1;
        int ok = api_get_real(sj, "from", base, 1, 0, API_ANY, &form->from, e);
        ok = api_get_real(sj, "to", base, 1, 0, API_ANY, &form->to, e) && ok;
        ok = api_get_real(sj, "step", base, 1, 1, API_POS, &form->step, e) && ok;
        values_ok = ok ? 2 : 0;
    } else {
        size_t n = json_is_array(vj) ? json_array_size(vj) : 0;
        if (n < 1 || n > API_MAX_SWEEP_POINTS) {
            api_errors_add(e, vptr, "must be an array of 1..%d numbers", API_MAX_SWEEP_POINTS);
        } else if (set_values(out, (int)n, e) == 0) {
            values_ok = 1;
            for (size_t i = 0; i < n; i++) {
                const json_t *x = json_array_get(vj, i);
                if (!json_is_number(x)) {
                    char ip[API_PTR_LEN];
                    api_ptr_index(ip, vptr, i);
                    api_errors_add(e, ip, "must be a finite number");
                    values_ok = 0;
                    continue;
                }
                (*out->values)[i] = json_number_value(x);
            }
        }
    }
    if (values_ok == 2) {
        /* 1e-9 so that 500..3000 step 10 has 251 points despite rounding */
        double count = floor(fabs(form->to - form->from) / form->step + 1e-9) + 1;
        if (count > API_MAX_SWEEP_POINTS) {
            api_errors_add(e, base, "%.0f points exceed the limit of %d", count,
                           API_MAX_SWEEP_POINTS);
            values_ok = 0;
        } else if (set_values(out, (int)count, e) == 0) {
            double sign = form->to >= form->from ? 1 : -1;
            for (int i = 0; i < (int)count; i++)
                (*out->values)[i] = form->from + sign * i * form->step;
        } else {
            values_ok = 0;
        }
    }
    if (values_ok && param_ok) {
        char text[96];
        api_range_text(out->param->range, text, sizeof text);
        for (int i = 0; i < *out->n_values; i++) {
            if (api_range_ok(out->param->range, (*out->values)[i]))
                continue;
            char bp[API_PTR_LEN];
            if (form->range)
                api_ptr_key(bp, base, i == 0 ? "from" : "to");
            else
                api_ptr_index(bp, vptr, (size_t)i);
            api_errors_add(e, bp, "must be %s for param %s", text, out->param_name);
            values_ok = 0;
            break;
        }
    }
    /* a model value in range may still make a model core refuses (r >= R) */
    if (values_ok && param_ok && out->param->kind == API_PARAM_MODEL) {
        rotor_point *p = malloc(sizeof *p);
        if (!p) {
            e->oom = 1;
            return;
        }
        for (int i = 0; i < *out->n_values; i++) {
            rotor_error err;
            memset(&err, 0, sizeof err);
            p->model = *m;
            api_param_apply(out->param, (*out->values)[i], p, &err);
            if (rotor_model_check(&p->model, &err) != ROTOR_OK) {
                api_errors_add(e, base, "at value %g: %s", (*out->values)[i], err.msg);
                break;
            }
        }
        free(p);
    }
}

/* A critical speed map's sweep (docs/api.md): the support stiffness
 * [N/m] as {from, to, points} (log-spaced, default 1e5 .. 1e10, 26) or
 * {values}, param "k" (the only one), the Campbell speeds at each
 * ({from, to, step} or {values}, default 0 .. 3000 step 50) and the
 * bearings set to it (default every bearing to ground). */
static const api_range STIFFNESS_RANGE = {0.0, 1e15, 1, 0};

static void parse_cs_sweep(const json_t *doc, api_request *req, const json_t *model_json,
                           int model_ok, api_sweep_form *form, api_errors *e)
{
    rotor_model *m = &req->base.model;
    const json_t *sj = api_get_object(doc, "sweep", "", 0, e);
    if (!sj && json_object_get(doc, "sweep"))
        return;
    api_check_members(sj, "/sweep", CS_SWEEP_KEYS, e);
    const json_t *pj = json_object_get(sj, "param");
    if (pj && !(json_is_string(pj) && strcmp(json_string_value(pj), "k") == 0))
        api_errors_add(e, "/sweep/param", "must be k (the support stiffness) for "
                       "critical_speed_map");
    snprintf(req->param_name, sizeof req->param_name, "k");
    memset(&req->param, 0, sizeof req->param);
    req->param.kind = API_PARAM_SUPPORT;
    req->param.range = STIFFNESS_RANGE;
    /* the stiffness values */
    const json_t *vj = json_object_get(sj, "values");
    int has_range = json_object_get(sj, "from") || json_object_get(sj, "to") ||
                    json_object_get(sj, "points");
    axis_out out = {req->param_name, &req->param, &req->values, &req->n_values, form};
    char text[96];
    api_range_text(STIFFNESS_RANGE, text, sizeof text);
    if (has_range && vj) {
        api_errors_add(e, "/sweep/values", "not allowed with from, to, points");
    } else if (vj) {
        size_t n = json_is_array(vj) ? json_array_size(vj) : 0;
        if (n < 1 || n > API_MAX_SWEEP_POINTS) {
            api_errors_add(e, "/sweep/values", "must be an array of 1..%d numbers",
                           API_MAX_SWEEP_POINTS);
        } else if (set_values(&out, (int)n, e) == 0) {
            for (size_t i = 0; i < n; i++) {
                const json_t *x = json_array_get(vj, i);
                char ip[API_PTR_LEN];
                api_ptr_index(ip, "/sweep/values", i);
                if (!json_is_number(x) || !api_range_ok(STIFFNESS_RANGE, json_number_value(x)))
                    api_errors_add(e, ip, "must be %s [N/m]", text);
                else
                    req->values[i] = json_number_value(x);
            }
        }
    } else {
        form->points = 0;
        int ok = api_get_real(sj, "from", "/sweep", 0, 1e5, STIFFNESS_RANGE, &form->from, e);
        ok = api_get_real(sj, "to", "/sweep", 0, 1e10, STIFFNESS_RANGE, &form->to, e) && ok;
        ok = api_get_int(sj, "points", "/sweep", 0, 26, 2, API_MAX_SWEEP_POINTS, &form->points,
                         e) && ok;
        if (ok && set_values(&out, form->points, e) == 0) {
            form->range = 1;
            double r = log(form->to / form->from);
            for (int i = 0; i < form->points; i++)
                req->values[i] = i == form->points - 1
                                     ? form->to
                                     : form->from * exp(r * i / (form->points - 1));
        }
        if (!ok)
            form->points = 0;
    }
    /* synchronous (default): the critical speeds; else the natural
     * frequencies at rest */
    api_get_bool(sj, "synchronous", "/sweep", 1, &req->cs_synchronous, e);
    /* the Campbell speeds at each stiffness: an axis of speed */
    const json_t *spj = api_get_object(sj, "speeds", "/sweep", 0, e);
    api_check_members(spj, "/sweep/speeds", CS_SPEED_KEYS, e);
    if (!spj && json_object_get(sj, "speeds"))
        return;
    char sname[API_NAME_LEN * 2];
    api_param sp;
    axis_out so = {sname, &sp, &req->cs_speeds, &req->n_cs_speeds, &req->cs_form};
    parse_axis(spj, "/sweep/speeds", ROTOR_ANALYSIS_CAMPBELL, "speed", m, model_json, model_ok,
               &so, e);
    if (req->cs_speeds && req->n_cs_speeds < 2)
        api_errors_add(e, "/sweep/speeds", "needs two speeds or more");
    for (int i = 1; req->cs_speeds && i < req->n_cs_speeds; i++)
        if (!(req->cs_speeds[i] > req->cs_speeds[i - 1])) {
            api_errors_add(e, "/sweep/speeds", "must be ascending");
            break;
        }
    /* the bearings set to k */
    const json_t *bj = json_object_get(sj, "bearings");
    unsigned mask = 0;
    if (bj && (!json_is_array(bj) || json_array_size(bj) < 1)) {
        api_errors_add(e, "/sweep/bearings", "must be an array of bearing names");
    } else if (bj) {
        size_t i;
        const json_t *nj;
        json_array_foreach(bj, i, nj) {
            char ip[API_PTR_LEN];
            api_ptr_index(ip, "/sweep/bearings", i);
            int b = json_is_string(nj) && model_ok
                        ? rotor_model_bearing(m, json_string_value(nj))
                        : -1;
            if (!json_is_string(nj))
                api_errors_add(e, ip, "must be a bearing name");
            else if (model_ok && b < 0)
                api_errors_add(e, ip, "no bearing %s", json_string_value(nj));
            else if (b >= 0 && (mask & (1u << b)))
                api_errors_add(e, ip, "duplicate bearing");
            else if (b >= 0)
                mask |= 1u << b;
        }
    } else if (model_ok) {
        for (int b = 0; b < m->n_bearings; b++)
            if (m->bearings[b].outer_shaft < 0)
                mask |= 1u << b;
        if (!mask)
            api_errors_add(e, "/sweep/bearings", "the model has no bearing to ground: name "
                           "the bearings to set");
    }
    req->param.index = (int)mask;
    /* the undamped model must be one core accepts (a damper left as it is) */
    if (model_ok && mask && req->n_values > 0 && api_errors_count(e) == 0) {
        rotor_point *p = malloc(sizeof *p);
        if (!p) {
            e->oom = 1;
            return;
        }
        p->model = *m;
        rotor_error err;
        memset(&err, 0, sizeof err);
        if (api_param_apply(&req->param, req->values[0], p, &err) != ROTOR_OK ||
            rotor_model_check(&p->model, &err) != ROTOR_OK)
            api_errors_add(e, bj ? "/sweep/bearings" : "/sweep", "%s", err.msg);
        free(p);
    }
    parse_sweep_dof(NULL, req, model_ok, e);   /* the default DOF: none is kept */
}

static void parse_sweep(const json_t *doc, api_request *req, const json_t *model_json,
                        int model_ok, api_sweep_form *form, api_errors *e)
{
    const json_t *sj = json_object_get(doc, "sweep");
    rotor_model *m = &req->base.model;
    if (req->analysis == ROTOR_ANALYSIS_RESPONSE || req->analysis == ROTOR_ANALYSIS_PERIODIC) {
        if (sj)
            api_errors_add(e, "/sweep", "not allowed for analysis %s", ANALYSES[req->analysis]);
        return;
    }
    if (req->analysis == ROTOR_ANALYSIS_CONTINUATION) {
        parse_cont_sweep(doc, req, model_json, model_ok, form, e);
        return;
    }
    if (req->analysis == ROTOR_ANALYSIS_CRITICAL_MAP) {
        parse_cs_sweep(doc, req, model_json, model_ok, form, e);
        return;
    }
    sj = api_get_object(doc, "sweep", "", 0, e);
    if (!sj && json_object_get(doc, "sweep"))
        return;
    int map = req->analysis == ROTOR_ANALYSIS_REGIME_MAP;
    int frf = req->analysis == ROTOR_ANALYSIS_FREQUENCY_RESPONSE;
    api_check_members(sj, "/sweep", map ? MAP_SWEEP_KEYS : frf ? FRF_SWEEP_KEYS : SWEEP_KEYS, e);
    api_get_bool(sj, "continuation", "/sweep", 0, &req->continuation, e);
    /* which Campbell roots count as modes (docs/api.md) */
    static const api_range ZETA_RANGE = {0.0, 1.0, 1, 0};
    req->max_zeta = ROTOR_CAMPBELL_MAX_ZETA;
    if (json_object_get(sj, "max_zeta") && req->analysis != ROTOR_ANALYSIS_CAMPBELL)
        api_errors_add(e, "/sweep/max_zeta", "only for analysis campbell");
    else
        api_get_real(sj, "max_zeta", "/sweep", 0, ROTOR_CAMPBELL_MAX_ZETA, ZETA_RANGE,
                     &req->max_zeta, e);
    if (req->continuation && req->analysis == ROTOR_ANALYSIS_UNBALANCE)
        api_errors_add(e, "/sweep/continuation",
                       "not for unbalance_response (a steady state per speed, no time "
                       "integration)");
    if (map) {
        /* two axes {param, from, to, step | values}; cells capped */
        const char *names[2] = {"x", "y"};
        for (int k = 0; k < 2; k++) {
            char base[API_PTR_LEN];
            api_ptr_key(base, "/sweep", names[k]);
            const json_t *aj = api_get_object(sj, names[k], "/sweep", 1, e);
            if (!aj)
                continue;
            api_check_members(aj, base, AXIS_KEYS, e);
            axis_out out = k == 0 ? (axis_out){req->param_name, &req->param, &req->values,
                                                &req->n_values, form}
                                  : (axis_out){req->param_y_name, &req->param_y, &req->values_y,
                                                &req->n_values_y, &req->form_y};
            parse_axis(aj, base, req->analysis, NULL, m, model_json, model_ok, &out, e);
        }
        if (req->n_values * req->n_values_y > API_MAX_MAP_CELLS)
            api_errors_add(e, "/sweep", "%d x %d = %d cells exceed the limit of %d",
                           req->n_values, req->n_values_y, req->n_values * req->n_values_y,
                           API_MAX_MAP_CELLS);
        if (req->param_name[0] && strcmp(req->param_name, req->param_y_name) == 0)
            api_errors_add(e, "/sweep/y/param", "must differ from /sweep/x/param");
    } else {
        const char *def_param = req->analysis == ROTOR_ANALYSIS_WATERFALL ? "G"
                                : frf                                     ? "frequency"
                                                                          : "speed";
        axis_out out = {req->param_name, &req->param, &req->values, &req->n_values, form};
        parse_axis(sj, "/sweep", req->analysis, def_param, m, model_json, model_ok, &out, e);
    }
    if (frf)
        parse_frf_input(sj, req, model_ok, e);

    parse_sweep_dof(sj, req, model_ok, e);
}

/* ---- labels: name and tags (kept with the job, never hashed) -------------- */

static int label_ok(const char *s, size_t max)
{
    size_t n = strlen(s);
    if (n == 0 || n > max)
        return 0;
    for (size_t i = 0; i < n; i++) {
        char c = s[i];
        if (!((c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') ||
              c == ' ' || c == '_' || c == '.' || c == ':' || c == '-'))
            return 0;
    }
    return 1;
}

static void parse_labels(const json_t *doc, api_request *req, api_errors *e)
{
    const json_t *nj = json_object_get(doc, "name");
    if (nj && (!json_is_string(nj) || !label_ok(json_string_value(nj), API_LABEL_NAME_MAX)))
        api_errors_add(e, "/name", "must be 1..%d characters of A-Z a-z 0-9 space _ . : -",
                       API_LABEL_NAME_MAX);
    else if (nj)
        snprintf(req->label_name, sizeof req->label_name, "%s", json_string_value(nj));
    const json_t *tj = json_object_get(doc, "tags");
    if (!tj)
        return;
    if (!json_is_array(tj) || json_array_size(tj) > API_LABEL_TAGS_MAX) {
        api_errors_add(e, "/tags", "must be an array of at most %d tags", API_LABEL_TAGS_MAX);
        return;
    }
    int ok = 1;
    for (size_t i = 0; i < json_array_size(tj); i++) {
        const json_t *t = json_array_get(tj, i);
        if (!json_is_string(t) || !label_ok(json_string_value(t), API_LABEL_TAG_MAX)) {
            char ptr[API_PTR_LEN];
            api_ptr_index(ptr, "/tags", i);
            api_errors_add(e, ptr, "must be 1..%d characters of A-Z a-z 0-9 space _ . : -",
                           API_LABEL_TAG_MAX);
            ok = 0;
        }
    }
    if (ok && !(req->tags_json = json_dumps(tj, JSON_COMPACT)))
        e->oom = 1;
}

/* ---- the normalised document --------------------------------------------- */

static json_t *vec3(const double v[3], int *bad)
{
    json_t *a = json_array();
    if (!a) {
        *bad = 1;
        return NULL;
    }
    for (int i = 0; i < 3; i++)
        if (json_array_append_new(a, api_real(v[i], bad)) != 0)
            *bad = 1;
    return a;
}

static int put(json_t *o, const char *key, json_t *v, int *bad)
{
    if (!v || json_object_set_new(o, key, v) != 0) {
        *bad = 1;
        return -1;
    }
    return 0;
}

/* An axis as stated: param and from/to/step or values. */
static void put_axis(json_t *o, const char *param, const api_sweep_form *form,
                     const double *values, int n, int *bad)
{
    put(o, "param", json_string(param), bad);
    if (form->range) {
        api_set_real(o, "from", form->from, bad);
        api_set_real(o, "to", form->to, bad);
        api_set_real(o, "step", form->step, bad);
        return;
    }
    json_t *vals = json_array();
    if (put(o, "values", vals, bad) == 0)
        for (int i = 0; i < n; i++)
            if (json_array_append_new(vals, api_real(values[i], bad)) != 0)
                *bad = 1;
}

static json_t *build_normalised(const api_request *req, const api_sweep_form *form,
                                json_t *model_json)
{
    int bad = 0;
    const rotor_run *run = &req->base.run;
    const rotor_model *m = &req->base.model;
    json_t *o = json_object();
    if (!o)
        return NULL;
    put(o, "analysis", json_string(ANALYSES[req->analysis]), &bad);
    api_set_real(o, "speed", run->speed, &bad);
    put(o, "attitude", json_string(ATTITUDES[run->maneuver.attitude]), &bad);
    api_set_real(o, "G", run->maneuver.G, &bad);
    if (run->linearise != ROTOR_LINEARISE_REST)   /* the default is left out: hashes hold */
        put(o, "linearisation", json_string(LINEARISATIONS[run->linearise]), &bad);
    json_t *rub = json_object();
    if (put(o, "rub", rub, &bad) == 0)
        for (int d = 0; d < m->n_disks; d++)
            put(rub, m->disks[d].name, json_boolean(m->disks[d].rub_on), &bad);
    json_t *mv = json_object();
    if (put(o, "maneuver", mv, &bad) == 0) {
        api_set_real(mv, "v", run->maneuver.v, &bad);
        put(mv, "sense", json_integer(run->maneuver.sense), &bad);
        if (run->maneuver.attitude == ROTOR_ATTITUDE_CUSTOM) {
            json_t *c = json_object();
            if (put(mv, "custom", c, &bad) == 0) {
                put(c, "omega", vec3(run->maneuver.omega, &bad), &bad);
                put(c, "alpha", vec3(run->maneuver.alpha, &bad), &bad);
                put(c, "accel", vec3(run->maneuver.accel, &bad), &bad);
            }
        }
    }
    /* the normalised request is self-contained: the complete model, on
     * no preset, so that it runs the same case anywhere, re-normalises to
     * itself, and hashes the same whichever preset a request patched */
    put(o, "preset", json_string("none"), &bad);
    put(o, "model", json_incref(model_json), &bad);
    json_t *s = json_object();
    const rotor_solver *sv = &run->solver;
    if (put(o, "solver", s, &bad) == 0) {
        put(s, "steps_per_rev", json_integer(sv->steps_per_rev), &bad);
        put(s, "transient", json_string(TRANSIENTS[sv->transient]), &bad);
        put(s, "transient_revs", json_integer(sv->transient_revs), &bad);
        put(s, "record_revs", json_integer(sv->record_revs), &bad);
        api_set_real(s, "beta", sv->beta, &bad);
        api_set_real(s, "gamma", sv->gamma, &bad);
        api_set_real(s, "tol", sv->tol, &bad);
        put(s, "max_iter", json_integer(sv->max_iter), &bad);
        api_set_real(s, "bound", sv->bound, &bad);
        /* only where it means something, so that other requests keep
         * their canonical text (and hash) */
        if (req->analysis == ROTOR_ANALYSIS_PERIODIC ||
            req->analysis == ROTOR_ANALYSIS_CONTINUATION)
            put(s, "period_revs", json_integer(req->period_revs), &bad);
    }
    json_t *out = json_object(), *nodes = json_array();
    if (put(o, "output", out, &bad) == 0 && put(out, "nodes", nodes, &bad) == 0) {
        for (int k = 0; k < req->n_out; k++)
            if (json_array_append_new(nodes, json_string(req->out_name[k])) != 0)
                bad = 1;
        put(out, "max_points", json_integer(req->max_points), &bad);
        api_set_real(out, "spectrum_max_order", req->max_order, &bad);
        if (req->lyapunov > 0)   /* 0 (off) is left out, as before it existed */
            put(out, "lyapunov", json_integer(req->lyapunov), &bad);
        if (req->has_operating) {   /* only when given: other requests keep their hash */
            json_t *op = json_array();
            if (put(out, "operating_speeds", op, &bad) == 0)
                for (int i = 0; i < 2; i++)
                    if (json_array_append_new(op, api_real(req->operating[i], &bad)) != 0)
                        bad = 1;
        }
    }
    if (req->analysis == ROTOR_ANALYSIS_CRITICAL_MAP) {
        json_t *sw = json_object(), *sp = json_object(), *bs = json_array();
        if (put(o, "sweep", sw, &bad) == 0) {
            put(sw, "param", json_string("k"), &bad);
            if (form->points > 0) {
                api_set_real(sw, "from", form->from, &bad);
                api_set_real(sw, "to", form->to, &bad);
                put(sw, "points", json_integer(form->points), &bad);
            } else {
                json_t *vals = json_array();
                if (put(sw, "values", vals, &bad) == 0)
                    for (int i = 0; i < req->n_values; i++)
                        if (json_array_append_new(vals, api_real(req->values[i], &bad)) != 0)
                            bad = 1;
            }
            if (put(sw, "speeds", sp, &bad) == 0) {
                put_axis(sp, "speed", &req->cs_form, req->cs_speeds, req->n_cs_speeds, &bad);
                json_object_del(sp, "param");
            }
            put(sw, "synchronous", json_boolean(req->cs_synchronous), &bad);
            if (put(sw, "bearings", bs, &bad) == 0)
                for (int b = 0; b < m->n_bearings; b++)
                    if (((unsigned)req->param.index & (1u << b)) &&
                        json_array_append_new(bs, json_string(m->bearings[b].name)) != 0)
                        bad = 1;
        } else {
            json_decref(sp);
            json_decref(bs);
        }
    } else if (req->analysis == ROTOR_ANALYSIS_CONTINUATION) {
        json_t *sw = json_object();
        if (put(o, "sweep", sw, &bad) == 0) {
            put(sw, "param", json_string(req->param_name), &bad);
            api_set_real(sw, "from", req->cont_from, &bad);
            api_set_real(sw, "to", req->cont_to, &bad);
            api_set_real(sw, "step", req->cont_step, &bad);
            put(sw, "max_points", json_integer(req->cont_max_points), &bad);
            put(sw, "doubled", json_boolean(req->cont_doubled), &bad);
            put(sw, "dof", json_string(req->dof_name), &bad);
        }
    } else if (req->analysis != ROTOR_ANALYSIS_RESPONSE &&
               req->analysis != ROTOR_ANALYSIS_PERIODIC) {
        json_t *sw = json_object();
        if (put(o, "sweep", sw, &bad) == 0) {
            if (req->analysis == ROTOR_ANALYSIS_REGIME_MAP) {
                json_t *x = json_object(), *y = json_object();
                if (put(sw, "x", x, &bad) == 0)
                    put_axis(x, req->param_name, form, req->values, req->n_values, &bad);
                if (put(sw, "y", y, &bad) == 0)
                    put_axis(y, req->param_y_name, &req->form_y, req->values_y,
                             req->n_values_y, &bad);
            } else {
                put_axis(sw, req->param_name, form, req->values, req->n_values, &bad);
            }
            if (req->analysis == ROTOR_ANALYSIS_FREQUENCY_RESPONSE) {
                put(sw, "input", json_string(req->input_name), &bad);
            } else {
                put(sw, "continuation", json_boolean(req->continuation), &bad);
                put(sw, "dof", json_string(req->dof_name), &bad);
            }
            /* the default is left out, so that Campbell requests keep the
             * canonical text (and hash) they had before it existed */
            if (req->max_zeta != ROTOR_CAMPBELL_MAX_ZETA)
                api_set_real(sw, "max_zeta", req->max_zeta, &bad);
        }
    }
    if (bad) {
        json_decref(o);
        return NULL;
    }
    return o;
}

/* "preset": one of rotor_preset_names (default "paper") or "none" (then
 * "model" is the whole model).  The preset's name, or NULL for "none";
 * *bad set (and reported) for anything else. */
static const char *parse_preset(const json_t *doc, int *bad, api_errors *e)
{
    const json_t *v = json_object_get(doc, "preset");
    *bad = 0;
    if (!v)
        return rotor_preset_names[0];
    const char *name = json_is_string(v) ? json_string_value(v) : "";
    if (strcmp(name, "none") == 0)
        return NULL;
    int i = api_preset_index(name);
    if (i >= 0)
        return rotor_preset_names[i];
    char list[256] = "";
    for (int k = 0; rotor_preset_names[k]; k++) {
        strncat(list, rotor_preset_names[k], sizeof list - strlen(list) - 1);
        strncat(list, ", ", sizeof list - strlen(list) - 1);
    }
    api_errors_add(e, "/preset", "must be one of: %snone", list);
    *bad = 1;
    return NULL;
}

json_t *api_request_normalise(const json_t *doc, api_request *req, api_errors *e)
{
    json_t *preset = NULL, *merged = NULL, *model_json = NULL, *norm = NULL;
    rotor_run *run = &req->base.run;
    api_sweep_form form = {0, 0, 0, 0, 0};
    memset(req, 0, sizeof *req);
    if (!json_is_object(doc)) {
        api_errors_add(e, "", "must be an object");
        return NULL;
    }
    api_check_members(doc, "", TOP_KEYS, e);
    int analysis = 0, attitude = 0;
    int analysis_ok = api_get_enum(doc, "analysis", "", 1, 0, ANALYSES, &analysis, e);
    req->analysis = (rotor_analysis)analysis;
    /* a frequency response may be at rest (an impact test) */
    api_get_real(doc, "speed", "", 0, 2400.0,
                 analysis_ok && req->analysis == ROTOR_ANALYSIS_FREQUENCY_RESPONSE
                     ? CAMPBELL_SPEED_RANGE
                     : SPEED_RANGE,
                 &run->speed, e);
    api_get_enum(doc, "attitude", "", 0, 0, ATTITUDES, &attitude, e);
    run->maneuver.attitude = (rotor_attitude)attitude;
    api_get_real(doc, "G", "", 0, 0.0, G_RANGE, &run->maneuver.G, e);
    parse_maneuver(doc, &run->maneuver, e);
    if (run->maneuver.attitude != ROTOR_ATTITUDE_CUSTOM) {
        /* custom frame motion means nothing for the other attitudes */
        memset(run->maneuver.omega, 0, sizeof run->maneuver.omega);
        memset(run->maneuver.alpha, 0, sizeof run->maneuver.alpha);
        memset(run->maneuver.accel, 0, sizeof run->maneuver.accel);
    }
    int preset_bad;
    const char *preset_name = parse_preset(doc, &preset_bad, e);
    snprintf(req->preset, sizeof req->preset, "%s", preset_name ? preset_name : "none");
    parse_solver(doc, &run->solver, e);
    run->unbalance = 1;

    /* the model: merge patch onto the preset ("none": onto nothing), then
     * parse with checks */
    const json_t *patch = api_get_object(doc, "model", "", 0, e);
    preset = preset_name ? api_preset_model(preset_name) : json_object();
    if (!preset)
        goto oom;
    merged = patch ? api_merge_patch(preset, patch) : json_deep_copy(preset);
    if (!merged)
        goto oom;
    /* "model" present but not an object was reported by api_get_object */
    int model_type_bad = json_object_get(doc, "model") && !patch;
    /* with an unknown preset the model's own errors would only follow from it */
    int model_ok = !preset_bad && !model_type_bad &&
                   api_model_from_json(merged, patch, &req->base.model, e) == 0;
    model_json = model_ok ? api_model_to_json(&req->base.model) : NULL;
    if (model_ok && !model_json)
        goto oom;
    /* bearings tabulated over speed: the model at the request's speed (a
     * sweep's points take theirs, core/sweep.c); the normalised model above
     * keeps the tables */
    int tabulated = model_ok ? rotor_model_at_speed(&req->base.model, run->speed) : 0;

    parse_labels(doc, req, e);   /* not in the normalised request: never hashed */
    parse_rub_flags(doc, &req->base.model, model_ok, e);
    double ratios[ROTOR_MAX_SHAFTS];
    if (model_ok && analysis_ok && req->analysis == ROTOR_ANALYSIS_UNBALANCE &&
        rotor_unbalance_ratios(&req->base.model, ratios) == 0)
        api_errors_add(e, "/model/disks",
                       "unbalance_response needs an unbalanced disk (m > 0 and e > 0)");
    parse_output(doc, req, model_ok, e);
    parse_stability(doc, req, model_ok, e);
    if (analysis_ok) {
        parse_operating(doc, req, e);
        parse_linearisation(doc, req, e);
    }
    if (analysis_ok)   /* whether a sweep is allowed depends on the analysis */
        parse_sweep(doc, req, model_json, model_ok, &form, e);
    if (tabulated && req->analysis == ROTOR_ANALYSIS_CONTINUATION &&
        req->param.kind == API_PARAM_SPEED)
        api_errors_add(e, "/sweep/param",
                       "a continuation in speed keeps one model: not with bearings tabulated "
                       "over speed (run a bifurcation, or tabulate nothing)");

    /* the work cap, so that no request can hold a worker for ever */
    const rotor_solver *sv = &run->solver;
    double steps = (double)(sv->transient_revs + sv->record_revs) * sv->steps_per_rev;
    if (req->analysis == ROTOR_ANALYSIS_RESPONSE && steps > API_MAX_JOB_STEPS)
        api_errors_add(e, "/solver", "%.0f time steps exceed the cap of %.0f per job", steps,
                       API_MAX_JOB_STEPS);
    /* shooting: the transient, then up to API_SHOOTING_ITER + 1 periods
     * (the forcing's period, if not given, is checked when the job runs);
     * a continuation: about 8 integrations of a period per point */
    double period = (double)(req->period_revs > 0 ? req->period_revs : 1) * sv->steps_per_rev;
    if (req->analysis == ROTOR_ANALYSIS_PERIODIC &&
        (double)sv->transient_revs * sv->steps_per_rev + (API_SHOOTING_ITER + 1) * period >
            API_MAX_JOB_STEPS)
        api_errors_add(e, "/solver", "the shooting's time steps exceed the cap of %.0f per job",
                       API_MAX_JOB_STEPS);
    if (req->analysis == ROTOR_ANALYSIS_CONTINUATION &&
        8.0 * req->cont_max_points * period > API_MAX_JOB_STEPS)
        api_errors_add(e, "/sweep/max_points",
                       "%d points x 8 periods of %.0f steps exceed the cap of %.0f time steps",
                       req->cont_max_points, period, API_MAX_JOB_STEPS);
    if ((req->analysis == ROTOR_ANALYSIS_BIFURCATION ||
         req->analysis == ROTOR_ANALYSIS_WATERFALL) &&
        steps * req->n_values > API_MAX_JOB_STEPS)
        api_errors_add(e, "/sweep", "%d points x %.0f steps exceed the cap of %.0f time steps "
                       "per job", req->n_values, steps, API_MAX_JOB_STEPS);
    if (req->analysis == ROTOR_ANALYSIS_REGIME_MAP &&
        steps * req->n_values * req->n_values_y > API_MAX_JOB_STEPS)
        api_errors_add(e, "/sweep", "%d cells x %.0f steps exceed the cap of %.0f time steps "
                       "per job", req->n_values * req->n_values_y, steps, API_MAX_JOB_STEPS);
    /* recorded samples are held in memory: cap them too */
    double samples = (double)sv->record_revs * sv->steps_per_rev *
                     (req->analysis == ROTOR_ANALYSIS_RESPONSE ? req->n_out : 1);
    if (samples > API_MAX_SAMPLES)
        api_errors_add(e, "/solver", "%.0f recorded samples (record_revs x steps_per_rev x "
                       "output nodes) exceed the cap of %.0f", samples, API_MAX_SAMPLES);
    if (api_errors_count(e) == 0)
        api_budget_check(req, e);   /* CPU time, result size, memory (budget.c) */
    if (api_errors_count(e) > 0)
        goto done;

    /* outputs as core DOF (the layout of docs/model.md s1) */
    run->n_out = req->n_out;
    for (int k = 0; k < req->n_out; k++)
        run->out_dof[k] = api_dof_of(&req->base.model, req->out_ref[k]);
    if (req->analysis != ROTOR_ANALYSIS_RESPONSE && req->analysis != ROTOR_ANALYSIS_PERIODIC) {
        int x = api_dof_of(&req->base.model, req->dof_ref);
        req->dof = x + req->dof_comp;
        if (req->analysis == ROTOR_ANALYSIS_FREQUENCY_RESPONSE)
            run->input_dof = api_dof_of(&req->base.model, req->input_ref) + req->input_comp;
        /* a sweep records the node of its kept DOF; an unbalance or a
         * frequency response keeps the phasors of every output node */
        if (req->analysis != ROTOR_ANALYSIS_UNBALANCE &&
            req->analysis != ROTOR_ANALYSIS_FREQUENCY_RESPONSE) {
            run->n_out = 1;
            run->out_dof[0] = x;
        }
    }
    norm = build_normalised(req, &form, model_json);
    if (!norm)
        goto oom;
    goto done;
oom:
    e->oom = 1;
done:
    json_decref(preset);
    json_decref(merged);
    json_decref(model_json);
    if (!norm)
        api_request_release(req);
    return norm;
}

void api_request_release(api_request *req)
{
    if (!req)
        return;
    free(req->values);
    req->values = NULL;
    req->n_values = 0;
    free(req->values_y);
    req->values_y = NULL;
    req->n_values_y = 0;
    free(req->cs_speeds);
    req->cs_speeds = NULL;
    req->n_cs_speeds = 0;
    free(req->tags_json);
    req->tags_json = NULL;
}
