/* api/model_json.c - rotor_model <-> its JSON form (docs/api.md "model").
 *
 * The preset documents are generated from core's rotor_model_preset(), so
 * core stays the single source of the default numbers; a request's merged
 * model comes back through api_model_from_json() with every range check.
 * The normalised request holds api_model_to_json() of the parsed model,
 * which makes stated defaults, member order and 2400 vs 2400.0 hash the
 * same.
 *
 * Two forms: one shaft as "shaft": {...} (the paper's, kept so that its
 * short requests stay valid), several as "shafts": {name: {...}} with
 * disks and bearings naming their shaft.  Shafts, disks, bearings and
 * casings come out sorted by name, which fixes the DOF layout of a
 * document.  Squeeze-film dampers ("ring": {"sfd": ...}) and casings
 * (docs/supports.md) are written only when a model has them, so that a
 * model without them normalises and hashes as before.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "api/internal.h"

static const char *const MODEL_KEYS[] = {"shaft", "shafts", "disks", "bearings", "damping",
                                         "g", "shaft_gravity", "casings", NULL};
static const char *const SHAFT_KEYS[] = {"E", "rho", "z0", "speed_ratio", "beam", "nu",
                                         "internal_damping", "elements", NULL};
static const char *const BEAM_THEORIES[] = {"rayleigh", "timoshenko", NULL};
static const char *const ELEMENT_KEYS[] = {"L", "R", "r", "E", "rho", "R_end", "r_end", NULL};
static const char *const DISK_KEYS[] = {"shaft", "node", "m", "Id", "Ip", "e", "phase", "rub",
                                        NULL};
static const char *const RUB_KEYS[] = {"delta", "k_o", "mu", "stator", "casing", NULL};
static const char *const STATOR_KEYS[] = {"x", "y", NULL};
static const char *const PLACE_KEYS[] = {"shaft", "node", "between", NULL};
static const char *const BALL_KEYS[] = {"type", "Nb", "Kb", "delta0", "r_i", "R_o", "ring", NULL};
static const char *const LINEAR_KEYS[] = {"type", "kxx", "kxy", "kyx", "kyy",
                                          "cxx", "cxy", "cyx", "cyy", "speeds", "interpolation",
                                          "speeds_of", NULL};
static const char *const INTERP_NAMES[] = {"linear", "pchip", NULL};
/* core's table order (rotor_bearing.table) */
static const char *const COEF_NAMES[8] = {"kxx", "kxy", "kyx", "kyy", "cxx", "cxy", "cyx", "cyy"};
static const char *const END_KEYS[] = {"shaft", "node", NULL};
static const char *const RING_KEYS[] = {"m", "k", "c", "sfd", NULL};
static const char *const SFD_KEYS[] = {"R", "L", "c", "mu", "cavitation", "k", "housing",
                                       "centre", "p_cav", NULL};
static const char *const CAVITATION_NAMES[] = {"pi", "full", NULL};
static const char *const CENTRE_NAMES[] = {"rest", "axis", NULL};
static const char *const CASING_KEYS[] = {"m", "kx", "ky", "cx", "cy", "z", NULL};
#define GROUND_NAME "ground"
#define P_CAV_DEFAULT 101325.0
static const char *const DAMPING_KEYS[] = {"zeta1", "zeta2", "alpha", "beta", NULL};
static const char *const BEARING_TYPES[] = {"ball", "linear", NULL};

/* A preload is a negative clearance; beyond 0.1 mm it is no bearing. */
static const api_range DELTA0_RANGE = {-1e-4, INFINITY, 0, 0};
static const api_range ZETA_RANGE = {0.0, 1.0, 0, 1};
static const api_range RATIO_RANGE = {-100.0, 100.0, 0, 0};

#define SINGLE_NAME "shaft"

int api_model_single_form(const rotor_model *m)
{
    return m->n_shafts == 1 && strcmp(m->shafts[0].name, SINGLE_NAME) == 0;
}

/* ---- to JSON ------------------------------------------------------------- */

static void put_new(json_t *o, const char *key, json_t *v, int *bad)
{
    if (!v || json_object_set_new(o, key, v) != 0)
        *bad = 1;
}

static void put_shaft_name(json_t *o, const rotor_model *m, int s, int *bad)
{
    if (!api_model_single_form(m))
        put_new(o, "shaft", json_string(m->shafts[s].name), bad);
}

static json_t *disk_to_json(const rotor_model *m, const rotor_disk *k, int *bad)
{
    json_t *o = json_object(), *rub = json_object(), *stator;
    if (!o || !rub) {
        json_decref(o);
        json_decref(rub);
        *bad = 1;
        return NULL;
    }
    put_shaft_name(o, m, k->shaft, bad);
    put_new(o, "node", json_integer(k->node), bad);
    api_set_real(o, "m", k->m, bad);
    api_set_real(o, "Id", k->Id, bad);
    api_set_real(o, "Ip", k->Ip, bad);
    api_set_real(o, "e", k->e, bad);
    api_set_real(o, "phase", k->phase, bad);
    api_set_real(rub, "delta", k->rub_delta, bad);
    api_set_real(rub, "k_o", k->rub_k_o, bad);
    api_set_real(rub, "mu", k->rub_mu, bad);
    if (k->stator == ROTOR_STATOR_OFFSET) {
        stator = json_object();
        if (stator) {
            api_set_real(stator, "x", k->stator_x, bad);
            api_set_real(stator, "y", k->stator_y, bad);
        }
    } else {
        stator = json_string(k->stator == ROTOR_STATOR_AXIS ? "axis" : "rest");
    }
    put_new(rub, "stator", stator, bad);
    if (k->stator_casing[0])
        put_new(rub, "casing", json_string(k->stator_casing), bad);
    put_new(o, "rub", rub, bad);
    return o;
}

static json_t *sfd_to_json(const rotor_sfd *d, int *bad)
{
    json_t *o = json_object();
    if (!o) {
        *bad = 1;
        return NULL;
    }
    api_set_real(o, "R", d->R, bad);
    api_set_real(o, "L", d->L, bad);
    api_set_real(o, "c", d->c, bad);
    api_set_real(o, "mu", d->mu, bad);
    put_new(o, "cavitation", json_string(CAVITATION_NAMES[d->cavitation == ROTOR_CAVITATION_FULL]),
            bad);
    api_set_real(o, "k", d->k, bad);
    put_new(o, "housing", json_string(d->housing[0] ? d->housing : GROUND_NAME), bad);
    put_new(o, "centre", json_string(CENTRE_NAMES[d->centre == ROTOR_SFD_CENTRE_AXIS]), bad);
    api_set_real(o, "p_cav", d->p_cav, bad);
    return o;
}

static json_t *casing_to_json(const rotor_casing *k, int *bad)
{
    json_t *o = json_object();
    if (!o) {
        *bad = 1;
        return NULL;
    }
    api_set_real(o, "m", k->m, bad);
    api_set_real(o, "kx", k->kx, bad);
    api_set_real(o, "ky", k->ky, bad);
    api_set_real(o, "cx", k->cx, bad);
    api_set_real(o, "cy", k->cy, bad);
    api_set_real(o, "z", k->z, bad);
    return o;
}

static json_t *end_to_json(const rotor_model *m, int s, int node, int *bad)
{
    json_t *o = json_object();
    if (!o) {
        *bad = 1;
        return NULL;
    }
    put_new(o, "shaft", json_string(m->shafts[s].name), bad);
    put_new(o, "node", json_integer(node), bad);
    return o;
}

static json_t *bearing_to_json(const rotor_model *m, const rotor_bearing *k, int *bad)
{
    json_t *o = json_object();
    if (!o) {
        *bad = 1;
        return NULL;
    }
    int inter = k->outer_shaft >= 0;
    if (inter) {
        json_t *between = json_array();
        if (!between || json_array_append_new(between, end_to_json(m, k->shaft, k->node, bad)) ||
            json_array_append_new(between, end_to_json(m, k->outer_shaft, k->outer_node, bad)))
            *bad = 1;
        put_new(o, "between", between, bad);
    } else {
        put_shaft_name(o, m, k->shaft, bad);
        put_new(o, "node", json_integer(k->node), bad);
    }
    if (k->type == ROTOR_BEARING_BALL) {
        put_new(o, "type", json_string("ball"), bad);
        put_new(o, "Nb", json_integer(k->Nb), bad);
        api_set_real(o, "Kb", k->Kb, bad);
        api_set_real(o, "delta0", k->delta0, bad);
        api_set_real(o, "r_i", k->r_i, bad);
        api_set_real(o, "R_o", k->R_o, bad);
        if (inter)
            return o;
        json_t *ring = json_object();
        if (!ring) {
            *bad = 1;
            return o;
        }
        api_set_real(ring, "m", k->ring_m, bad);
        api_set_real(ring, "k", k->ring_k, bad);
        api_set_real(ring, "c", k->ring_c, bad);
        if (k->sfd.on)
            put_new(ring, "sfd", sfd_to_json(&k->sfd, bad), bad);
        put_new(o, "ring", ring, bad);
    } else {
        put_new(o, "type", json_string("linear"), bad);
        if (k->n_table > 0) {
            /* over speed: the table, each coefficient one value per speed */
            put_new(o, "interpolation", json_string(INTERP_NAMES[k->table_interp]), bad);
            if (k->table_shaft > 0 && k->table_shaft <= m->n_shafts)
                put_new(o, "speeds_of", json_string(m->shafts[k->table_shaft - 1].name), bad);
            json_t *sp = json_array();
            put_new(o, "speeds", sp, bad);
            for (int i = 0; sp && i < k->n_table; i++)
                if (json_array_append_new(sp, api_real(k->table_speed[i], bad)) != 0)
                    *bad = 1;
            for (int c = 0; c < 8; c++) {
                json_t *a = json_array();
                put_new(o, COEF_NAMES[c], a, bad);
                for (int i = 0; a && i < k->n_table; i++)
                    if (json_array_append_new(a, api_real(k->table[c][i], bad)) != 0)
                        *bad = 1;
            }
            return o;
        }
        api_set_real(o, "kxx", k->kxx, bad);
        api_set_real(o, "kxy", k->kxy, bad);
        api_set_real(o, "kyx", k->kyx, bad);
        api_set_real(o, "kyy", k->kyy, bad);
        api_set_real(o, "cxx", k->cxx, bad);
        api_set_real(o, "cxy", k->cxy, bad);
        api_set_real(o, "cyx", k->cyx, bad);
        api_set_real(o, "cyy", k->cyy, bad);
    }
    return o;
}

static json_t *shaft_to_json(const rotor_model *m, int s, int *bad)
{
    const rotor_shaft *sh = &m->shafts[s];
    json_t *o = json_object(), *els = json_array();
    if (!o || !els) {
        json_decref(o);
        json_decref(els);
        *bad = 1;
        return NULL;
    }
    api_set_real(o, "E", sh->E, bad);
    api_set_real(o, "rho", sh->rho, bad);
    api_set_real(o, "z0", sh->z0, bad);
    api_set_real(o, "speed_ratio", sh->speed_ratio, bad);
    put_new(o, "beam", json_string(BEAM_THEORIES[sh->beam == ROTOR_BEAM_TIMOSHENKO]), bad);
    api_set_real(o, "nu", sh->nu, bad);
    if (sh->internal_damping > 0)   /* omitted at 0: the hashes of models without it hold */
        api_set_real(o, "internal_damping", sh->internal_damping, bad);
    for (int i = 0; i < sh->n_elements; i++) {
        const rotor_element *e = &m->elements[sh->first + i];
        json_t *el = json_object();
        if (!el || json_array_append_new(els, el) != 0) {
            *bad = 1;
            break;
        }
        api_set_real(el, "L", e->L, bad);
        api_set_real(el, "R", e->R, bad);
        api_set_real(el, "r", e->r, bad);
        if (e->E > 0)
            api_set_real(el, "E", e->E, bad);
        if (e->rho > 0)
            api_set_real(el, "rho", e->rho, bad);
        if (e->conical) {   /* only then: uniform elements keep their canonical text */
            api_set_real(el, "R_end", e->R_end, bad);
            api_set_real(el, "r_end", e->r_end, bad);
        }
    }
    put_new(o, "elements", els, bad);
    return o;
}

json_t *api_model_to_json(const rotor_model *m)
{
    int bad = 0;
    json_t *o = json_object(), *disks = json_object(), *bearings = json_object(),
           *damping = json_object();
    if (!o || !disks || !bearings || !damping) {
        json_decref(o);
        json_decref(disks);
        json_decref(bearings);
        json_decref(damping);
        return NULL;
    }
    if (api_model_single_form(m)) {
        put_new(o, "shaft", shaft_to_json(m, 0, &bad), &bad);
    } else {
        json_t *shafts = json_object();
        for (int s = 0; shafts && s < m->n_shafts; s++)
            put_new(shafts, m->shafts[s].name, shaft_to_json(m, s, &bad), &bad);
        put_new(o, "shafts", shafts, &bad);
    }
    for (int d = 0; d < m->n_disks; d++)
        put_new(disks, m->disks[d].name, disk_to_json(m, &m->disks[d], &bad), &bad);
    for (int b = 0; b < m->n_bearings; b++)
        put_new(bearings, m->bearings[b].name, bearing_to_json(m, &m->bearings[b], &bad), &bad);
    if (m->damping == ROTOR_DAMPING_ALPHA_BETA) {
        api_set_real(damping, "alpha", m->alpha, &bad);
        api_set_real(damping, "beta", m->beta, &bad);
    } else {
        api_set_real(damping, "zeta1", m->zeta1, &bad);
        api_set_real(damping, "zeta2", m->zeta2, &bad);
    }
    put_new(o, "disks", disks, &bad);
    put_new(o, "bearings", bearings, &bad);
    put_new(o, "damping", damping, &bad);
    api_set_real(o, "g", m->g, &bad);
    put_new(o, "shaft_gravity", json_boolean(m->shaft_gravity), &bad);
    if (m->n_casings > 0) {
        json_t *casings = json_object();
        for (int c = 0; casings && c < m->n_casings; c++)
            put_new(casings, m->casings[c].name, casing_to_json(&m->casings[c], &bad), &bad);
        put_new(o, "casings", casings, &bad);
    }
    if (bad) {
        json_decref(o);
        return NULL;
    }
    return o;
}

/* ---- presets --------------------------------------------------------------- */

static const char *const PRESET_TITLES[] = {
    "The paper's dual-disk rotor on two Hertzian ball bearings (one shaft)",
    "Friswell et al. (2010) co-axial rotor: inner shaft and outer tube at 1.5x, linear bearings",
    "Twin-spool LP/HP rotor with a Hertzian inter-shaft bearing",
};

int api_preset_index(const char *name)
{
    for (int i = 0; rotor_preset_names[i]; i++)
        if (name && strcmp(rotor_preset_names[i], name) == 0)
            return i;
    return -1;
}

json_t *api_preset_model(const char *name)
{
    rotor_model *m = malloc(sizeof *m);
    if (!m)
        return NULL;
    json_t *doc = NULL;
    if (rotor_model_preset(name, m) == ROTOR_OK)
        doc = api_model_to_json(m);
    free(m);
    return doc;
}

char *api_preset_json(const char *name)
{
    if (api_preset_index(name) < 0)
        return NULL;
    json_t *doc = api_preset_model(name);
    if (!doc)
        return NULL;
    char *text = json_dumps(doc, JSON_INDENT(2) | JSON_REAL_PRECISION(17));
    json_decref(doc);
    return text;
}

static json_t *names_of(const json_t *obj)
{
    json_t *a = json_array();
    size_t n;
    const char **keys = api_sorted_keys(obj, &n);
    if (!a || (n && !keys)) {
        free(keys);
        json_decref(a);
        return NULL;
    }
    for (size_t i = 0; i < n; i++)
        if (json_array_append_new(a, json_string(keys[i])) != 0) {
            free(keys);
            json_decref(a);
            return NULL;
        }
    free(keys);
    return a;
}

char *api_preset_list_json(void)
{
    json_t *list = json_array(), *doc = json_object();
    int bad = !list || !doc;
    for (int i = 0; !bad && rotor_preset_names[i]; i++) {
        json_t *model = api_preset_model(rotor_preset_names[i]), *p = json_object();
        if (!model || !p) {
            json_decref(model);
            json_decref(p);
            bad = 1;
            break;
        }
        const json_t *shafts = json_object_get(model, "shafts");
        put_new(p, "name", json_string(rotor_preset_names[i]), &bad);
        put_new(p, "title", json_string(PRESET_TITLES[i]), &bad);
        if (shafts) {
            put_new(p, "shafts", names_of(shafts), &bad);
        } else {
            json_t *one = json_array();
            if (!one || json_array_append_new(one, json_string(SINGLE_NAME)) != 0)
                bad = 1;
            put_new(p, "shafts", one, &bad);
        }
        put_new(p, "disks", names_of(json_object_get(model, "disks")), &bad);
        put_new(p, "bearings", names_of(json_object_get(model, "bearings")), &bad);
        char href[96];
        snprintf(href, sizeof href, "/v1/presets/%s", rotor_preset_names[i]);
        put_new(p, "href", json_string(href), &bad);
        json_decref(model);
        if (json_array_append_new(list, p) != 0)
            bad = 1;
    }
    put_new(doc, "presets", list, &bad);
    char *text = bad ? NULL : json_dumps(doc, JSON_INDENT(2));
    json_decref(doc);
    return text;
}

/* ---- from JSON ----------------------------------------------------------- */

int api_model_disk(const rotor_model *m, const char *name)
{
    return rotor_model_disk(m, name);
}

int api_model_bearing(const rotor_model *m, const char *name)
{
    return rotor_model_bearing(m, name);
}

/* Names are also node names ("disk1", "bearing1.ring", "hp.node3",
 * "disk1.y", "casing1"), so no dot, and not nodeN / ringN, which are node
 * names already. */
static int name_ok(const char *s)
{
    size_t n = strlen(s);
    if (n == 0 || n >= ROTOR_NAME_LEN)
        return 0;
    if (!((s[0] >= 'A' && s[0] <= 'Z') || (s[0] >= 'a' && s[0] <= 'z') || s[0] == '_'))
        return 0;
    for (size_t i = 1; i < n; i++) {
        char c = s[i];
        if (!((c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') ||
              c == '_' || c == '-'))
            return 0;
    }
    const char *digits = NULL;
    if (strncmp(s, "node", 4) == 0)
        digits = s + 4;
    else if (strncmp(s, "ring", 4) == 0)
        digits = s + 4;
    if (digits && *digits && strspn(digits, "0123456789") == strlen(digits))
        return 0;
    return 1;
}

#define NAME_RULE                                                                            \
    "name must be 1..31 of [A-Za-z0-9_-], start with a letter or _, and not be nodeN or ringN"

static void parse_elements(const json_t *shaft, const char *base, rotor_model *m, api_errors *e)
{
    char ptr[API_PTR_LEN];
    const json_t *els = json_object_get(shaft, "elements");
    api_ptr_key(ptr, base, "elements");
    if (!els) {
        api_errors_add(e, ptr, "required");
        return;
    }
    size_t room = (size_t)(ROTOR_MAX_ELEMENTS - m->n_elements);
    if (!json_is_array(els) || json_array_size(els) < 1 || json_array_size(els) > room) {
        api_errors_add(e, ptr, "must be an array of 1..%d elements (over all shafts)",
                       ROTOR_MAX_ELEMENTS);
        return;
    }
    for (size_t i = 0; i < json_array_size(els); i++) {
        char eb[API_PTR_LEN], rp[API_PTR_LEN];
        const json_t *el = json_array_get(els, i);
        rotor_element *x = &m->elements[m->n_elements + i];
        memset(x, 0, sizeof *x);
        api_ptr_index(eb, ptr, i);
        if (!json_is_object(el)) {
            api_errors_add(e, eb, "must be an object");
            continue;
        }
        api_check_members(el, eb, ELEMENT_KEYS, e);
        int ok = api_get_real(el, "L", eb, 1, 0, API_POS, &x->L, e);
        ok = api_get_real(el, "R", eb, 1, 0, API_POS, &x->R, e) && ok;
        int r_ok = api_get_real(el, "r", eb, 0, 0, API_NONNEG, &x->r, e);
        if (ok && r_ok && x->r >= x->R) {
            api_ptr_key(rp, eb, "r");
            api_errors_add(e, rp, "must be < R");
        }
        api_get_real(el, "E", eb, 0, 0, API_POS, &x->E, e);
        api_get_real(el, "rho", eb, 0, 0, API_POS, &x->rho, e);
        /* a conical element: the radii at its second node (each defaults
         * to the first node's; equal to them, it is a uniform one) */
        int Re_ok = api_get_real(el, "R_end", eb, 0, x->R, API_POS, &x->R_end, e);
        int re_ok = api_get_real(el, "r_end", eb, 0, x->r, API_NONNEG, &x->r_end, e);
        if (ok && r_ok && Re_ok && re_ok && x->r_end >= x->R_end) {
            api_ptr_key(rp, eb, json_object_get(el, "r_end") ? "r_end" : "R_end");
            api_errors_add(e, rp, "the inner radius at the end must be < the outer (r_end < R_end)");
        }
        x->conical = x->R_end != x->R || x->r_end != x->r;
        if (!x->conical)   /* one representation of a uniform element (the presets') */
            x->R_end = x->r_end = 0;
    }
}

static void parse_one_shaft(const json_t *sj, const char *name, const char *base, rotor_model *m,
                            api_errors *e)
{
    if (!json_is_object(sj)) {
        api_errors_add(e, base, "must be an object");
        return;
    }
    api_check_members(sj, base, SHAFT_KEYS, e);
    double E = 0, rho = 0, z0 = 0, ratio = 1, nu = 0.3, beta_i = 0;
    int beam = 0;
    static const api_range NU_RANGE = {-1.0, 0.5, 1, 1}, BETA_I_RANGE = {0.0, 1.0, 0, 0};
    api_get_enum(sj, "beam", base, 0, 0, BEAM_THEORIES, &beam, e);
    api_get_real(sj, "nu", base, 0, 0.3, NU_RANGE, &nu, e);
    api_get_real(sj, "internal_damping", base, 0, 0, BETA_I_RANGE, &beta_i, e);
    api_get_real(sj, "E", base, 1, 0, API_POS, &E, e);
    api_get_real(sj, "rho", base, 1, 0, API_POS, &rho, e);
    api_get_real(sj, "z0", base, 0, 0, API_ANY, &z0, e);
    if (api_get_real(sj, "speed_ratio", base, 0, 1, RATIO_RANGE, &ratio, e) && ratio == 0) {
        char ptr[API_PTR_LEN];
        api_ptr_key(ptr, base, "speed_ratio");
        api_errors_add(e, ptr, "must not be 0 (negative: counter-rotating)");
        ratio = 1;
    }
    int before = m->n_elements;
    parse_elements(sj, base, m, e);
    const json_t *els = json_object_get(sj, "elements");
    int n = json_is_array(els) && (size_t)(ROTOR_MAX_ELEMENTS - before) >= json_array_size(els)
                ? (int)json_array_size(els)
                : 0;
    rotor_element *tmp = n ? &m->elements[before] : NULL;
    /* rotor_model_add_shaft copies the elements onto themselves: fine */
    int s = rotor_model_add_shaft(m, name, E, rho, z0, ratio, tmp, n);
    if (s < 0) {
        api_errors_add(e, base, "at most %d shafts", ROTOR_MAX_SHAFTS);
        return;
    }
    m->shafts[s].beam = beam == 1 ? ROTOR_BEAM_TIMOSHENKO : ROTOR_BEAM_RAYLEIGH;
    m->shafts[s].nu = nu;
    m->shafts[s].internal_damping = beta_i;
}

static void parse_shafts(const json_t *mj, rotor_model *m, api_errors *e)
{
    const json_t *one = json_object_get(mj, "shaft"), *many = json_object_get(mj, "shafts");
    if (one && many) {
        api_errors_add(e, "/model/shafts",
                       "give \"shaft\" (one shaft) or \"shafts\" (keyed by name), not both; "
                       "set \"shaft\": null to replace a preset's shaft");
        return;
    }
    if (!one && !many) {
        api_errors_add(e, "/model/shafts", "required (or \"shaft\" for a one-shaft model)");
        return;
    }
    if (one) {
        parse_one_shaft(one, SINGLE_NAME, "/model/shaft", m, e);
        return;
    }
    if (!json_is_object(many) || json_object_size(many) < 1 ||
        json_object_size(many) > ROTOR_MAX_SHAFTS) {
        api_errors_add(e, "/model/shafts", "must be an object of 1..%d shafts keyed by name",
                       ROTOR_MAX_SHAFTS);
        return;
    }
    size_t n;
    const char **names = api_sorted_keys(many, &n);
    if (n && !names) {
        e->oom = 1;
        return;
    }
    for (size_t i = 0; i < n; i++) {
        char base[API_PTR_LEN];
        api_ptr_key(base, "/model/shafts", names[i]);
        if (!name_ok(names[i])) {
            api_errors_add(e, base, NAME_RULE);
            continue;
        }
        parse_one_shaft(json_object_get(many, names[i]), names[i], base, m, e);
    }
    free(names);
}

/* The shaft a disk or bearing end names ("shaft" member), which may be
 * left out when the model has one shaft.  -1 when bad (reported). */
static int get_shaft(const json_t *obj, const char *base, const rotor_model *m, api_errors *e)
{
    char ptr[API_PTR_LEN];
    const json_t *v = json_object_get(obj, "shaft");
    api_ptr_key(ptr, base, "shaft");
    if (!v) {
        if (m->n_shafts == 1)
            return 0;
        if (m->n_shafts > 1)
            api_errors_add(e, ptr, "required: the model has %d shafts", m->n_shafts);
        return -1;
    }
    if (!json_is_string(v)) {
        api_errors_add(e, ptr, "must be a shaft name");
        return -1;
    }
    int s = rotor_model_shaft(m, json_string_value(v));
    if (s < 0 && m->n_shafts > 0)
        api_errors_add(e, ptr, "not a shaft of the model: %s", json_string_value(v));
    return s;
}

/* A node of shaft s (1..nodes), reported under base/node. */
static int get_node(const json_t *obj, const char *base, const rotor_model *m, int s, int *node,
                    api_errors *e)
{
    int nodes = s >= 0 ? rotor_model_shaft_nodes(m, s) : ROTOR_MAX_ELEMENTS + 1;
    if (s >= 0 && nodes <= 1)
        nodes = ROTOR_MAX_ELEMENTS + 1;   /* the shaft's elements are bad: do not pile on */
    return api_get_int(obj, "node", base, 1, 1, 1, nodes, node, e);
}

static void parse_rub(const json_t *disk, const char *base, rotor_disk *k, api_errors *e)
{
    char rb[API_PTR_LEN], ptr[API_PTR_LEN];
    const json_t *rub = api_get_object(disk, "rub", base, 0, e);
    api_ptr_key(rb, base, "rub");
    k->stator = ROTOR_STATOR_REST;
    if (!rub)
        return;
    api_check_members(rub, rb, RUB_KEYS, e);
    /* a rub block states its clearance and stiffness: a missing one is no
     * default to run with (a zero clearance touches at rest) */
    api_get_real(rub, "delta", rb, 1, 0, API_NONNEG, &k->rub_delta, e);
    api_get_real(rub, "k_o", rb, 1, 0, API_NONNEG, &k->rub_k_o, e);
    api_get_real(rub, "mu", rb, 0, 0, API_NONNEG, &k->rub_mu, e);
    /* the casing the stator sits on: its name is checked once the
     * casings are parsed (check_casing_refs) */
    const json_t *cs = json_object_get(rub, "casing");
    api_ptr_key(ptr, rb, "casing");
    if (cs && (!json_is_string(cs) || json_string_length(cs) >= ROTOR_NAME_LEN))
        api_errors_add(e, ptr, "must be the name of a casing of the model");
    else if (cs)
        snprintf(k->stator_casing, sizeof k->stator_casing, "%s", json_string_value(cs));
    const json_t *st = json_object_get(rub, "stator");
    api_ptr_key(ptr, rb, "stator");
    if (!st)
        return;
    if (json_is_object(st)) {
        k->stator = ROTOR_STATOR_OFFSET;
        api_check_members(st, ptr, STATOR_KEYS, e);
        api_get_real(st, "x", ptr, 1, 0, API_ANY, &k->stator_x, e);
        api_get_real(st, "y", ptr, 1, 0, API_ANY, &k->stator_y, e);
        return;
    }
    const char *mode = json_is_string(st) ? json_string_value(st) : "";
    if (strcmp(mode, "rest") == 0)
        k->stator = ROTOR_STATOR_REST;
    else if (strcmp(mode, "axis") == 0)
        k->stator = ROTOR_STATOR_AXIS;
    else
        api_errors_add(e, ptr, "must be \"rest\", \"axis\" or an object {x, y}");
}

static void parse_disks(const json_t *mj, rotor_model *m, api_errors *e)
{
    const json_t *disks = api_get_object(mj, "disks", "/model", 0, e);
    if (!disks)
        return;   /* absent: a rotor without disks */
    if (json_object_size(disks) > ROTOR_MAX_DISKS) {
        api_errors_add(e, "/model/disks", "at most %d disks", ROTOR_MAX_DISKS);
        return;
    }
    size_t n;
    const char **names = api_sorted_keys(disks, &n);
    if (n && !names) {
        e->oom = 1;
        return;
    }
    for (size_t i = 0; i < n; i++) {
        char base[API_PTR_LEN];
        const json_t *dj = json_object_get(disks, names[i]);
        rotor_disk *k = &m->disks[m->n_disks++];
        memset(k, 0, sizeof *k);
        api_ptr_key(base, "/model/disks", names[i]);
        snprintf(k->name, sizeof k->name, "%s", names[i]);
        if (!name_ok(names[i]))
            api_errors_add(e, base, NAME_RULE);
        else if (rotor_model_shaft(m, names[i]) >= 0)
            api_errors_add(e, base, "name already used by a shaft");
        if (!json_is_object(dj)) {
            api_errors_add(e, base, "must be an object");
            continue;
        }
        api_check_members(dj, base, DISK_KEYS, e);
        k->shaft = get_shaft(dj, base, m, e);
        get_node(dj, base, m, k->shaft, &k->node, e);
        api_get_real(dj, "m", base, 1, 0, API_NONNEG, &k->m, e);
        api_get_real(dj, "Id", base, 1, 0, API_NONNEG, &k->Id, e);
        api_get_real(dj, "Ip", base, 1, 0, API_NONNEG, &k->Ip, e);
        api_get_real(dj, "e", base, 0, 0, API_NONNEG, &k->e, e);
        api_get_real(dj, "phase", base, 0, 0, API_ANY, &k->phase, e);
        parse_rub(dj, base, k, e);
        if (k->shaft < 0)
            k->shaft = 0;
    }
    free(names);
}

/* "ring": {"sfd": {R, L, c, mu, cavitation, k, housing, centre, p_cav}}
 * (docs/supports.md); the housing's name is checked with the casings. */
static void parse_sfd(const json_t *ring, const char *ring_base, rotor_bearing *k, api_errors *e)
{
    char base[API_PTR_LEN], ptr[API_PTR_LEN];
    const json_t *sj = api_get_object(ring, "sfd", ring_base, 0, e);
    if (!sj)
        return;
    api_ptr_key(base, ring_base, "sfd");
    api_check_members(sj, base, SFD_KEYS, e);
    rotor_sfd *d = &k->sfd;
    d->on = 1;
    api_get_real(sj, "R", base, 1, 0, API_POS, &d->R, e);
    api_get_real(sj, "L", base, 1, 0, API_POS, &d->L, e);
    int c_ok = api_get_real(sj, "c", base, 1, 0, API_POS, &d->c, e);
    api_get_real(sj, "mu", base, 1, 0, API_POS, &d->mu, e);
    if (c_ok && d->R > 0 && d->c >= d->R) {
        api_ptr_key(ptr, base, "c");
        api_errors_add(e, ptr, "must be < R (a thin film)");
    }
    int cav = 0, centre = 0;
    api_get_enum(sj, "cavitation", base, 0, 0, CAVITATION_NAMES, &cav, e);
    d->cavitation = cav == 1 ? ROTOR_CAVITATION_FULL : ROTOR_CAVITATION_PI;
    api_get_real(sj, "k", base, 0, 0, API_NONNEG, &d->k, e);
    api_get_enum(sj, "centre", base, 0, 0, CENTRE_NAMES, &centre, e);
    d->centre = centre == 1 ? ROTOR_SFD_CENTRE_AXIS : ROTOR_SFD_CENTRE_REST;
    api_get_real(sj, "p_cav", base, 0, P_CAV_DEFAULT, API_NONNEG, &d->p_cav, e);
    const json_t *h = json_object_get(sj, "housing");
    api_ptr_key(ptr, base, "housing");
    if (h && (!json_is_string(h) || json_string_length(h) >= ROTOR_NAME_LEN))
        api_errors_add(e, ptr, "must be \"ground\" or the name of a casing of the model");
    else if (h && strcmp(json_string_value(h), GROUND_NAME) != 0)
        snprintf(d->housing, sizeof d->housing, "%s", json_string_value(h));
}

/* "casings": {name: {m > 0, kx > 0, ky > 0, cx >= 0, cy >= 0, z}}
 * (docs/supports.md).  z defaults to the mean axial position of the disks
 * whose stators and the bearings whose dampers are on the casing (0 when
 * none), so that a casing around what it holds needs no z. */
static void parse_casings(const json_t *mj, rotor_model *m, api_errors *e)
{
    const json_t *casings = api_get_object(mj, "casings", "/model", 0, e);
    if (!casings)
        return;
    if (json_object_size(casings) > ROTOR_MAX_CASINGS) {
        api_errors_add(e, "/model/casings", "at most %d casings", ROTOR_MAX_CASINGS);
        return;
    }
    size_t n;
    const char **names = api_sorted_keys(casings, &n);
    if (n && !names) {
        e->oom = 1;
        return;
    }
    for (size_t i = 0; i < n; i++) {
        char base[API_PTR_LEN];
        const json_t *cj = json_object_get(casings, names[i]);
        rotor_casing *k = &m->casings[m->n_casings++];
        memset(k, 0, sizeof *k);
        api_ptr_key(base, "/model/casings", names[i]);
        snprintf(k->name, sizeof k->name, "%s", names[i]);
        if (!name_ok(names[i]) || strcmp(names[i], GROUND_NAME) == 0)
            api_errors_add(e, base, NAME_RULE ", and not ground");
        else if (rotor_model_shaft(m, names[i]) >= 0 || rotor_model_disk(m, names[i]) >= 0 ||
                 rotor_model_bearing(m, names[i]) >= 0)
            api_errors_add(e, base, "name already used by a shaft, disk or bearing");
        if (!json_is_object(cj)) {
            api_errors_add(e, base, "must be an object");
            continue;
        }
        api_check_members(cj, base, CASING_KEYS, e);
        api_get_real(cj, "m", base, 1, 0, API_POS, &k->m, e);
        api_get_real(cj, "kx", base, 1, 0, API_POS, &k->kx, e);
        api_get_real(cj, "ky", base, 1, 0, API_POS, &k->ky, e);
        api_get_real(cj, "cx", base, 0, 0, API_NONNEG, &k->cx, e);
        api_get_real(cj, "cy", base, 0, 0, API_NONNEG, &k->cy, e);
        if (json_object_get(cj, "z")) {
            api_get_real(cj, "z", base, 1, 0, API_ANY, &k->z, e);
            continue;
        }
        double sum = 0;
        int cnt = 0;
        for (int d = 0; d < m->n_disks; d++)
            if (strcmp(m->disks[d].stator_casing, k->name) == 0 &&
                m->disks[d].shaft < m->n_shafts) {
                sum += rotor_model_node_z(m, m->disks[d].shaft, m->disks[d].node);
                cnt++;
            }
        for (int b = 0; b < m->n_bearings; b++)
            if (m->bearings[b].sfd.on && strcmp(m->bearings[b].sfd.housing, k->name) == 0 &&
                m->bearings[b].shaft < m->n_shafts) {
                sum += rotor_model_node_z(m, m->bearings[b].shaft, m->bearings[b].node);
                cnt++;
            }
        k->z = cnt ? sum / cnt : 0;
    }
    free(names);
}

/* The casing names that stators and damper housings give must be casings
 * of the model. */
static void check_casing_refs(const rotor_model *m, api_errors *e)
{
    char ptr[API_PTR_LEN];
    for (int d = 0; d < m->n_disks; d++) {
        const char *c = m->disks[d].stator_casing;
        if (!c[0] || rotor_model_casing(m, c) >= 0)
            continue;
        snprintf(ptr, sizeof ptr, "/model/disks/%s/rub/casing", m->disks[d].name);
        api_errors_add(e, ptr, "not a casing of the model: %s", c);
    }
    for (int b = 0; b < m->n_bearings; b++) {
        const rotor_sfd *d = &m->bearings[b].sfd;
        if (!d->on || !d->housing[0] || rotor_model_casing(m, d->housing) >= 0)
            continue;
        snprintf(ptr, sizeof ptr, "/model/bearings/%s/ring/sfd/housing", m->bearings[b].name);
        api_errors_add(e, ptr, "not \"ground\" or a casing of the model: %s", d->housing);
    }
}

/* Members that do not belong to a bearing of this type and placement:
 * dropped when inherited from the preset (so "type": "linear" alone turns a
 * preset ball bearing linear, "between" alone makes it inter-shaft), an
 * error when the request itself gave them. */
static void check_bearing_members(const json_t *bj, const json_t *pj, const char *base,
                                  rotor_bearing_type type, int inter, api_errors *e)
{
    const char *const *own = type == ROTOR_BEARING_BALL ? BALL_KEYS : LINEAR_KEYS;
    const char *const *other = type == ROTOR_BEARING_BALL ? LINEAR_KEYS : BALL_KEYS;
    size_t n;
    const char **keys = api_sorted_keys(bj, &n);
    if (n && !keys) {
        e->oom = 1;
        return;
    }
    for (size_t i = 0; i < n; i++) {
        char ptr[API_PTR_LEN];
        const char *k = keys[i];
        int given = json_object_get(pj, k) != NULL;
        api_ptr_key(ptr, base, k);
        int placement_ok = api_name_in(k, PLACE_KEYS) >= 0 &&
                           (inter ? strcmp(k, "between") == 0 : strcmp(k, "between") != 0);
        int ring_bad = inter && strcmp(k, "ring") == 0;
        if (placement_ok || (api_name_in(k, own) >= 0 && !ring_bad))
            continue;
        if (api_name_in(k, other) < 0 && api_name_in(k, PLACE_KEYS) < 0 && !ring_bad)
            api_errors_add(e, ptr, "unknown field");
        else if (!given)
            continue;   /* inherited from the preset: dropped */
        else if (ring_bad)
            api_errors_add(e, ptr, "an inter-shaft bearing has no ring");
        else if (api_name_in(k, PLACE_KEYS) >= 0)
            api_errors_add(e, ptr, "give \"shaft\" and \"node\" (to ground) or \"between\" "
                                   "(between two shafts), not both");
        else
            api_errors_add(e, ptr, "only for %s bearings",
                           type == ROTOR_BEARING_BALL ? "linear" : "ball");
    }
    free(keys);
}

/* "between": [{"shaft", "node"} (inner race), {"shaft", "node"} (outer)]. */
static void parse_between(const json_t *bj, const char *base, const rotor_model *m,
                          rotor_bearing *k, api_errors *e)
{
    char ptr[API_PTR_LEN];
    const json_t *bw = json_object_get(bj, "between");
    api_ptr_key(ptr, base, "between");
    if (!json_is_array(bw) || json_array_size(bw) != 2) {
        api_errors_add(e, ptr, "must be [{\"shaft\", \"node\"} of the inner race, "
                               "{\"shaft\", \"node\"} of the outer race]");
        return;
    }
    for (size_t i = 0; i < 2; i++) {
        char eb[API_PTR_LEN];
        const json_t *end = json_array_get(bw, i);
        api_ptr_index(eb, ptr, i);
        if (!json_is_object(end)) {
            api_errors_add(e, eb, "must be an object {\"shaft\", \"node\"}");
            continue;
        }
        api_check_members(end, eb, END_KEYS, e);
        char sp[API_PTR_LEN];
        api_ptr_key(sp, eb, "shaft");
        const json_t *sv = json_object_get(end, "shaft");
        int s = -1;
        if (!sv)
            api_errors_add(e, sp, "required");
        else if (!json_is_string(sv) || (s = rotor_model_shaft(m, json_string_value(sv))) < 0)
            api_errors_add(e, sp, "not a shaft of the model");
        int node = 1;
        get_node(end, eb, m, s, &node, e);
        if (i == 0) {
            k->shaft = s;
            k->node = node;
        } else {
            k->outer_shaft = s;
            k->outer_node = node;
        }
    }
    if (k->shaft >= 0 && k->shaft == k->outer_shaft)
        api_errors_add(e, ptr, "an inter-shaft bearing must join two different shafts");
}

/* A linear bearing's coefficients: numbers (kxx, kyy, cxx, cyy required,
 * the cross terms 0 by default), or with "speeds" a table over speed
 * (docs/api.md): each coefficient an array with one value per speed, or a
 * number for the same value at every speed, read by "interpolation"
 * ("linear", the default, or "pchip").  The scalars are then the
 * table's first row until the request's speed is known
 * (rotor_model_at_speed). */
static void parse_linear(const json_t *bj, const char *base, const rotor_model *m,
                         rotor_bearing *k, api_errors *e)
{
    const json_t *sp = json_object_get(bj, "speeds");
    char ptr[API_PTR_LEN], item[API_PTR_LEN], text[96];
    if (!sp) {
        for (int q = 0; q < 2; q++) {
            const char *key = q == 0 ? "interpolation" : "speeds_of";
            if (json_object_get(bj, key)) {
                api_ptr_key(ptr, base, key);
                api_errors_add(e, ptr, "only with speeds (a table over speed)");
            }
        }
        for (int c = 0; c < 8; c++) {
            int direct = c == 0 || c == 3 || c == 4 || c == 7;
            api_get_real(bj, COEF_NAMES[c], base, direct, 0, direct ? API_NONNEG : API_ANY,
                         rotor_bearing_coefficient(k, c), e);
        }
        return;
    }
    api_ptr_key(ptr, base, "speeds");
    size_t n = json_is_array(sp) ? json_array_size(sp) : 0;
    if (n < 1 || n > ROTOR_MAX_TABLE) {
        api_errors_add(e, ptr, "must be an array of 1..%d speeds [rad/s], ascending",
                       ROTOR_MAX_TABLE);
        return;
    }
    for (size_t i = 0; i < n; i++) {
        const json_t *v = json_array_get(sp, i);
        api_ptr_index(item, ptr, i);
        double x = json_is_number(v) ? json_number_value(v) : NAN;
        if (!api_range_ok(API_NONNEG, x))
            api_errors_add(e, item, "must be a number >= 0");
        else if (i > 0 && !(x > k->table_speed[i - 1]))
            api_errors_add(e, item, "must be above the speed before it");
        k->table_speed[i] = x;
    }
    k->n_table = (int)n;
    int interp = 0;
    api_get_enum(bj, "interpolation", base, 0, 0, INTERP_NAMES, &interp, e);
    k->table_interp = interp == 1 ? ROTOR_TABLE_PCHIP : ROTOR_TABLE_LINEAR;
    /* the speeds are the reference speed's, or a named shaft's */
    const json_t *of = json_object_get(bj, "speeds_of");
    k->table_shaft = 0;
    if (of) {
        int s = json_is_string(of) ? rotor_model_shaft(m, json_string_value(of)) : -1;
        api_ptr_key(ptr, base, "speeds_of");
        if (s < 0)
            api_errors_add(e, ptr, "must name a shaft of the model (whose speed the table's "
                                   "speeds are)");
        else
            k->table_shaft = s + 1;
    }
    for (int c = 0; c < 8; c++) {
        int direct = c == 0 || c == 3 || c == 4 || c == 7;
        api_range r = direct ? API_NONNEG : API_ANY;
        const json_t *v = json_object_get(bj, COEF_NAMES[c]);
        api_ptr_key(ptr, base, COEF_NAMES[c]);
        api_range_text(r, text, sizeof text);
        for (size_t i = 0; i < n; i++)
            k->table[c][i] = 0;
        if (!v) {
            if (direct)
                api_errors_add(e, ptr, "required");
        } else if (json_is_number(v)) {
            if (!api_range_ok(r, json_number_value(v)))
                api_errors_add(e, ptr, "must be %s", text);
            for (size_t i = 0; i < n; i++)
                k->table[c][i] = json_number_value(v);
        } else if (!json_is_array(v) || json_array_size(v) != n) {
            api_errors_add(e, ptr, "must be a number, or an array of %zu numbers (one per "
                                   "speed)", n);
        } else {
            for (size_t i = 0; i < n; i++) {
                const json_t *x = json_array_get(v, i);
                api_ptr_index(item, ptr, i);
                if (!json_is_number(x) || !api_range_ok(r, json_number_value(x)))
                    api_errors_add(e, item, "must be %s", text);
                else
                    k->table[c][i] = json_number_value(x);
            }
        }
        *rotor_bearing_coefficient(k, c) = k->table[c][0];
    }
}

static void parse_bearings(const json_t *mj, const json_t *patch, rotor_model *m, api_errors *e)
{
    const json_t *bearings = api_get_object(mj, "bearings", "/model", 1, e);
    if (!bearings)
        return;
    size_t n = json_object_size(bearings);
    if (n < 1 || n > ROTOR_MAX_BEARINGS) {
        api_errors_add(e, "/model/bearings", "must have 1..%d bearings", ROTOR_MAX_BEARINGS);
        return;
    }
    const json_t *pbearings = json_object_get(patch, "bearings");
    const char **names = api_sorted_keys(bearings, &n);
    if (!names) {
        e->oom = 1;
        return;
    }
    for (size_t i = 0; i < n; i++) {
        char base[API_PTR_LEN], ring_base[API_PTR_LEN];
        const json_t *bj = json_object_get(bearings, names[i]);
        const json_t *pj = json_object_get(pbearings, names[i]);
        rotor_bearing *k = &m->bearings[m->n_bearings++];
        memset(k, 0, sizeof *k);
        k->outer_shaft = k->outer_node = -1;
        api_ptr_key(base, "/model/bearings", names[i]);
        snprintf(k->name, sizeof k->name, "%s", names[i]);
        if (!name_ok(names[i]))
            api_errors_add(e, base, NAME_RULE);
        else if (api_model_disk(m, names[i]) >= 0)
            api_errors_add(e, base, "name already used by a disk");
        else if (rotor_model_shaft(m, names[i]) >= 0)
            api_errors_add(e, base, "name already used by a shaft");
        if (!json_is_object(bj)) {
            api_errors_add(e, base, "must be an object");
            continue;
        }
        int type = 0;
        /* a bad type makes every other member's check meaningless: report
         * the type alone */
        if (!api_get_enum(bj, "type", base, 0, 0, BEARING_TYPES, &type, e))
            continue;
        k->type = type == 1 ? ROTOR_BEARING_LINEAR : ROTOR_BEARING_BALL;
        /* a patch that places the bearing decides its placement: "between"
         * replaces an inherited "node", "node" an inherited "between" */
        int inter = json_object_get(bj, "between") != NULL;
        if (pj && json_object_get(pj, "node") && !json_object_get(pj, "between"))
            inter = 0;
        check_bearing_members(bj, pj, base, k->type, inter, e);
        if (inter) {
            parse_between(bj, base, m, k, e);
        } else {
            k->shaft = get_shaft(bj, base, m, e);
            get_node(bj, base, m, k->shaft, &k->node, e);
        }
        if (k->shaft < 0)
            k->shaft = 0;
        if (inter && k->outer_shaft < 0)
            k->outer_shaft = k->shaft == 0 ? 1 : 0;   /* reported above; keep it inter */
        if (k->type == ROTOR_BEARING_BALL) {
            api_get_int(bj, "Nb", base, 1, 1, 1, ROTOR_MAX_BALLS, &k->Nb, e);
            api_get_real(bj, "Kb", base, 1, 0, API_POS, &k->Kb, e);
            api_get_real(bj, "delta0", base, 1, 0, DELTA0_RANGE, &k->delta0, e);
            int ok = api_get_real(bj, "r_i", base, 1, 0, API_POS, &k->r_i, e);
            ok = api_get_real(bj, "R_o", base, 1, 0, API_POS, &k->R_o, e) && ok;
            if (ok && k->R_o <= k->r_i) {
                char ptr[API_PTR_LEN];
                api_ptr_key(ptr, base, "R_o");
                api_errors_add(e, ptr, "must be > r_i");
            }
            if (inter)
                continue;
            api_ptr_key(ring_base, base, "ring");
            const json_t *ring = api_get_object(bj, "ring", base, 1, e);
            if (!ring)
                continue;
            api_check_members(ring, ring_base, RING_KEYS, e);
            api_get_real(ring, "m", ring_base, 1, 0, API_POS, &k->ring_m, e);
            api_get_real(ring, "k", ring_base, 1, 0, API_NONNEG, &k->ring_k, e);
            api_get_real(ring, "c", ring_base, 1, 0, API_NONNEG, &k->ring_c, e);
            parse_sfd(ring, ring_base, k, e);
        } else {
            parse_linear(bj, base, m, k, e);
        }
    }
    free(names);
}

static void parse_damping(const json_t *mj, rotor_model *m, api_errors *e)
{
    const json_t *d = api_get_object(mj, "damping", "/model", 1, e);
    if (!d)
        return;
    api_check_members(d, "/model/damping", DAMPING_KEYS, e);
    int has_a = json_object_get(d, "alpha") != NULL, has_b = json_object_get(d, "beta") != NULL;
    if (has_a && has_b) {
        /* alpha and beta win: the preset's zeta members are then dropped */
        m->damping = ROTOR_DAMPING_ALPHA_BETA;
        api_get_real(d, "alpha", "/model/damping", 1, 0, API_NONNEG, &m->alpha, e);
        api_get_real(d, "beta", "/model/damping", 1, 0, API_NONNEG, &m->beta, e);
    } else if (has_a || has_b) {
        api_errors_add(e, has_a ? "/model/damping/beta" : "/model/damping/alpha",
                       "required with %s", has_a ? "alpha" : "beta");
    } else {
        m->damping = ROTOR_DAMPING_ZETA;
        api_get_real(d, "zeta1", "/model/damping", 1, 0, ZETA_RANGE, &m->zeta1, e);
        api_get_real(d, "zeta2", "/model/damping", 1, 0, ZETA_RANGE, &m->zeta2, e);
    }
}

void api_field_pointer(const char *field, char out[API_PTR_LEN])
{
    /* "bearings.b3.node" -> "/model/bearings/b3/node" (names need no
     * escaping: they are [A-Za-z0-9_-]) */
    char tmp[API_PTR_LEN - 8];
    snprintf(tmp, sizeof tmp, "%s", field ? field : "");
    for (char *p = tmp; *p; p++)
        if (*p == '.')
            *p = '/';
    if (tmp[0])
        snprintf(out, API_PTR_LEN, "/model/%s", tmp);
    else
        snprintf(out, API_PTR_LEN, "/model");
}

size_t api_model_from_json(const json_t *doc, const json_t *patch, rotor_model *m,
                           api_errors *e)
{
    size_t before = api_errors_count(e);
    rotor_model_empty(m);
    if (!json_is_object(doc)) {
        api_errors_add(e, "/model", "must be an object");
        return api_errors_count(e) - before;
    }
    api_check_members(doc, "/model", MODEL_KEYS, e);
    parse_shafts(doc, m, e);
    parse_disks(doc, m, e);
    parse_bearings(doc, patch, m, e);
    parse_casings(doc, m, e);
    check_casing_refs(m, e);
    parse_damping(doc, m, e);
    api_get_real(doc, "g", "/model", 1, 0, API_NONNEG, &m->g, e);
    api_get_bool(doc, "shaft_gravity", "/model", 0, &m->shaft_gravity, e);
    if (api_errors_count(e) == before) {
        rotor_error err;
        memset(&err, 0, sizeof err);
        if (rotor_model_check(m, &err) != ROTOR_OK) {
            char ptr[API_PTR_LEN];
            api_field_pointer(err.field, ptr);
            api_errors_add(e, ptr, "%s", err.msg);
        }
    }
    return api_errors_count(e) - before;
}
