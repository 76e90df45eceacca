/* core/integrator.c - the Newmark-beta integrator object (docs/model.md s9,
 * s12, s13): create / reset / step / tangent / free.
 *
 * The linear part is constant for a run: K_eff = K_lin + a0 M + a1 D is
 * inverted once.  The nonlinear forces act through m = 2 x (connections)
 * relative displacements z = B x - s (inner minus outer race, disk minus
 * stator centre), so with W = K_eff^-1 B^T and S = B W the step
 *     K_eff x + B^T F(B x - s) = r
 * condenses to Newton on z - z_lin + S F(z) = 0 (m x m, exact tangent;
 * core/newton.c), and then x = x_lin - W F.  Nothing is allocated inside
 * the step.  Response runs (core/response.c), sweeps, shooting and
 * Lyapunov exponents all drive this one object.
 */
#include "core/internal.h"
#include "core/simd.h"

#include <cblas.h>
#include <float.h>
#include <lapacke.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* From this many DOF on the step uses the band solver (bench/step_cost
 * measures the crossover); tests lower it to compare the two paths. */
int rotor_newmark_banded_min_dof = 64;

#define MAX_M ROTOR_MAX_M

/* The unbalance of the disks on shafts of one speed ratio: a load that
 * turns at ratio x the reference speed. */
typedef struct unbalance_group {
    double ratio;
    int table;            /* phase from the table of 2 pi k / spr (ratio 1, angle 0) */
    double angle0;        /* ratio x the reference angle at t = 0 */
    double *uc, *us;      /* dense path: K_eff^-1 of the cos and sin parts, n each */
} unbalance_group;

struct rotor_integrator {
    const rotor_system *sys;
    rotor_run run;
    int n, n_conn, m;
    rotor_conn *conn;   /* n_conn of them (a step changes their phase) */
    double speed, dt;
    double a0, a1, a2, a3, a4, a5, dtg0, dtg1;   /* Newmark coefficients */
    double *P;       /* K_eff^-1 [a0 M + a1 D | a2 M + a4 D | a3 M + a5 D], n x 3n,
                        stored by columns (see dense_axpy_columns) */
    double *W;       /* K_eff^-1 B^T, n x m, stored by columns */
    double *S;       /* m x m: B K_eff^-1 B^T, row-major */
    double *St;      /* S by columns (newton_system.St) */
    double *kf;      /* K_eff^-1 f_const */
    int n_group;
    unbalance_group group[ROTOR_MAX_SHAFTS];
    double *f_const; /* gravity + maneuver (+ linearised bearing offset) */
    double *K_lin, *D;
    double *xva;     /* [x v a], 3n */
    double *xl;      /* x_lin */
    double *xlim;    /* per DOF: the bound of the divergence test (check_state) */
    double *cosr, *sinr;   /* cos, sin of 2 pi k / spr */
    int spr;
    double F[MAX_M], J[MAX_M * 2];     /* connection forces, 2x2 tangents per connection */
    double z[MAX_M];                   /* relative displacements of the last step */
    double Fh[2][MAX_M];               /* the forces of the two steps before the last */
    int n_hist;                        /* how many of them there are (since reset) */
    int newton_only;                   /* steps left to go to Newton directly (after a
                                          fixed-point iteration handed over to it) */
    double zd0[MAX_M];                 /* velocity predictor of the last step */
    int velocity;                      /* some connection depends on velocity */
    int guarded;                       /* some connection has a domain */
    /* banded path (large meshes): K_eff factored in band form with the
     * DOF reordered so that each ring sits next to its bearing node; the
     * step then needs M u + D w (sparse rows) and one band solve */
    int banded;
    int kl, ku, ldab;
    double *AB;          /* band LU of K_eff, LAPACK column-major band storage */
    int *bpiv;           /* its pivots */
    int *perm;           /* band order -> global DOF */
    int *row_ptr, *col;  /* sparse rows of the union pattern of M and D */
    double *mval, *dval;
    double *uw;          /* scratch: u, w (2n) and the permuted right-hand side (n) */
    int n_unb;
    struct { int dof, group; double u, cp, sp; } unb[ROTOR_MAX_DISKS];
    double tol;
    int max_iter;
    double bound;
    double angle0;       /* reference angle at t = 0 */
    long k;              /* steps since reset */
    long newton_iterations;
    /* tangent and lift scratch, made on first use */
    int tk;              /* columns the scratch holds */
    double *tY;          /* n x tk */
    double *Mchol;       /* Cholesky factor of M (lift) */
    double *lrhs;        /* n x tk */
};

static void integrator_release(rotor_integrator *it)
{
    free(it->conn);
    free(it->S);
    free(it->St);
    free(it->AB);
    free(it->bpiv);
    free(it->perm);
    free(it->row_ptr);
    free(it->col);
    free(it->mval);
    free(it->dval);
    free(it->uw);
    free(it->P);
    free(it->W);
    free(it->kf);
    for (int g = 0; g < it->n_group; g++) {
        free(it->group[g].uc);
        free(it->group[g].us);
    }
    free(it->f_const);
    free(it->K_lin);
    free(it->D);
    free(it->xva);
    free(it->xl);
    free(it->xlim);
    free(it->cosr);
    free(it->sinr);
    free(it->tY);
    free(it->Mchol);
    free(it->lrhs);
}

void rotor_integrator_free(rotor_integrator **it)
{
    if (!it || !*it)
        return;
    integrator_release(*it);
    free(*it);
    *it = NULL;
}

/* Sets the time-dependent parts of the connections for time t. */
static void conn_phase(rotor_integrator *it, double t)
{
    for (int c = 0; c < it->n_conn; c++)
        if (it->conn[c].kind->phase)
            it->conn[c].kind->phase(&it->conn[c], t);
}

/* z = B x - s */
static void conn_z(const rotor_integrator *it, const double *x, double *z)
{
    for (int c = 0; c < it->n_conn; c++)
        conn_relative(&it->conn[c], x, z + 2 * c);
}

static newton_system newton_of(rotor_integrator *it)
{
    return (newton_system){.m = it->m, .n_conn = it->n_conn, .conns = it->conn, .S = it->S,
                           .St = it->St,
                           .F = it->F, .J = it->J, .a1 = it->a1, .zd0 = it->zd0,
                           .max_iter = it->max_iter, .guarded = it->guarded};
}

/* The predictor's forces for the next step (docs/model.md s9): the last
 * step's forces extrapolated through the two before them by the
 * quadratic through the three, 3 F_k - 3 F_k-1 + F_k-2 (fewer just after
 * a reset).  The fixed-point iteration starts from it; Newton (models
 * with guarded kinds) keeps the last step's forces. */
static void force_extrapolation(const rotor_integrator *it, double *Fp)
{
    const double *F = it->F, *F1 = it->Fh[0], *F2 = it->Fh[1];
    for (int i = 0; i < it->m; i++)
        Fp[i] = it->n_hist >= 2 ? 3 * F[i] - 3 * F1[i] + F2[i]
              : it->n_hist == 1 ? 2 * F[i] - F1[i]
                                : F[i];
}

/* ---- the band path ------------------------------------------------------ */

/* The shaft node a casing is placed after in the band order: the first in
 * axial order of the disks whose stator is on it and the bearings whose
 * damper housing it is (docs/supports.md); -1 when nothing is. */
static int casing_anchor(const rotor_system *sys, int c)
{
    const rotor_model *md = &sys->model;
    const rotor_layout *l = &sys->layout;
    const char *name = md->casings[c].name;
    int best = -1;
    for (int d = 0; d < md->n_disks; d++)
        if (strcmp(md->disks[d].stator_casing, name) == 0) {
            int g = rotor_layout_node(l, md->disks[d].shaft, md->disks[d].node) / 4;
            if (best < 0 || sys->z[g] < sys->z[best])
                best = g;
        }
    for (int b = 0; b < md->n_bearings; b++)
        if (md->bearings[b].sfd.on && strcmp(md->bearings[b].sfd.housing, name) == 0) {
            int g = rotor_layout_node(l, md->bearings[b].shaft, md->bearings[b].node) / 4;
            if (best < 0 || sys->z[g] < sys->z[best])
                best = g;
        }
    return best;
}

/* Band order of the DOF: every shaft node by axial position (shaft order
 * among equal positions), each outer ring right after its bearing's node,
 * so that bearings between co-axial shafts stay near the diagonal; each
 * casing after the first node attached to it (unattached ones last). */
static void band_order(const rotor_system *sys, int *perm)
{
    const rotor_model *md = &sys->model;
    const rotor_layout *l = &sys->layout;
    int nn = l->n_shaft_dof / 4, p = 0;
    int anchor[ROTOR_MAX_CASINGS];
    for (int c = 0; c < md->n_casings; c++)
        anchor[c] = casing_anchor(sys, c);
    int order[ROTOR_MAX_ELEMENTS + ROTOR_MAX_SHAFTS];
    for (int g = 0; g < nn; g++)
        order[g] = g;
    /* stable insertion sort by z */
    for (int i = 1; i < nn; i++) {
        int v = order[i], j = i - 1;
        while (j >= 0 && sys->z[order[j]] > sys->z[v]) {
            order[j + 1] = order[j];
            j--;
        }
        order[j + 1] = v;
    }
    for (int k = 0; k < nn; k++) {
        int g = order[k];
        for (int q = 0; q < 4; q++)
            perm[p++] = 4 * g + q;
        for (int b = 0; b < md->n_bearings; b++) {
            const rotor_bearing *br = &md->bearings[b];
            if (l->ring[b] >= 0 && rotor_layout_node(l, br->shaft, br->node) == 4 * g) {
                perm[p++] = l->ring[b];
                perm[p++] = l->ring[b] + 1;
            }
        }
        for (int c = 0; c < md->n_casings; c++)
            if (anchor[c] == g) {
                perm[p++] = l->casing[c];
                perm[p++] = l->casing[c] + 1;
            }
    }
    for (int c = 0; c < md->n_casings; c++)
        if (anchor[c] < 0) {
            perm[p++] = l->casing[c];
            perm[p++] = l->casing[c] + 1;
        }
}

/* The band path (docs/model.md s9 on large meshes): reorder the DOF,
 * factor K_eff once (dgbtrf) and keep the sparse rows of M and D for the
 * step's right-hand side.  Keff is the dense effective stiffness in global
 * order. */
static rotor_status banded_init(rotor_integrator *it, const double *Keff, rotor_error *err)
{
    const rotor_system *sys = it->sys;
    int n = it->n;
    int *iperm = malloc(sizeof(int) * (size_t)n);
    it->perm = malloc(sizeof(int) * (size_t)n);
    it->row_ptr = malloc(sizeof(int) * (size_t)(n + 1));
    it->bpiv = malloc(sizeof(int) * (size_t)n);
    it->uw = dense_alloc(3 * n, 1);
    if (!iperm || !it->perm || !it->row_ptr || !it->bpiv || !it->uw) {
        free(iperm);
        return rotor_fail(err, ROTOR_ENOMEM, "newmark", "out of memory");
    }
    band_order(sys, it->perm);
    for (int k = 0; k < n; k++)
        iperm[it->perm[k]] = k;
    /* bandwidths over the union pattern of K_eff, M and D */
    int kl = 0, ku = 0, nnz = 0;
    for (int i = 0; i < n; i++)
        for (int j = 0; j < n; j++) {
            size_t ij = (size_t)i * n + j;
            if (Keff[ij] == 0 && sys->M[ij] == 0 && it->D[ij] == 0)
                continue;
            int d = iperm[i] - iperm[j];
            kl = d > kl ? d : kl;
            ku = -d > ku ? -d : ku;
            nnz++;
        }
    it->kl = kl;
    it->ku = ku;
    it->ldab = 2 * kl + ku + 1;
    it->AB = dense_alloc(it->ldab, n);
    it->col = malloc(sizeof(int) * (size_t)(nnz > 0 ? nnz : 1));
    it->mval = malloc(sizeof(double) * (size_t)(nnz > 0 ? nnz : 1));
    it->dval = malloc(sizeof(double) * (size_t)(nnz > 0 ? nnz : 1));
    if (!it->AB || !it->col || !it->mval || !it->dval) {
        free(iperm);
        return rotor_fail(err, ROTOR_ENOMEM, "newmark", "out of memory");
    }
    int e = 0;
    for (int i = 0; i < n; i++) {
        it->row_ptr[i] = e;
        for (int j = 0; j < n; j++) {
            size_t ij = (size_t)i * n + j;
            if (Keff[ij] == 0 && sys->M[ij] == 0 && it->D[ij] == 0)
                continue;
            /* LAPACK band storage: A(r, c) at AB[kl + ku + r - c + c ldab] */
            int r = iperm[i], c = iperm[j];
            it->AB[(size_t)c * it->ldab + kl + ku + r - c] = Keff[ij];
            if (sys->M[ij] != 0 || it->D[ij] != 0) {
                it->col[e] = j;
                it->mval[e] = sys->M[ij];
                it->dval[e] = it->D[ij];
                e++;
            }
        }
    }
    it->row_ptr[n] = e;
    free(iperm);
    if (LAPACKE_dgbtrf_work(LAPACK_COL_MAJOR, n, n, kl, ku, it->AB, it->ldab, it->bpiv) != 0)
        return rotor_fail(err, ROTOR_ESINGULAR, "newmark", "effective stiffness is singular");
    /* W = K_eff^-1 B^T, column by column */
    double *rb = it->uw + 2 * n;
    for (int c = 0; c < it->n_conn; c++)
        for (int q = 0; q < 2; q++) {
            memset(rb, 0, sizeof(double) * (size_t)n);
            for (int k = 0; k < n; k++) {
                int g = it->perm[k];
                if (g == it->conn[c].a + q)
                    rb[k] = 1;
                else if (it->conn[c].b >= 0 && g == it->conn[c].b + q)
                    rb[k] = -1;
            }
            LAPACKE_dgbtrs_work(LAPACK_COL_MAJOR, 'N', n, kl, ku, 1, it->AB, it->ldab, it->bpiv,
                                rb, n);
            for (int k = 0; k < n; k++)
                it->W[(size_t)(2 * c + q) * n + it->perm[k]] = rb[k];
        }
    it->banded = 1;
    return ROTOR_OK;
}

/* Solves with the band LU of dgbtrf (LAPACK storage, 1-based pivots), as
 * dgbtrs does.  Written out because dgbtrs makes one BLAS call per column,
 * whose overhead dominates at these sizes (bench/step_cost, 72 DOF:
 * 8.1 us per step with dgbtrs, 3.9 us with this loop, same load). */
static void band_solve(const rotor_integrator *it, double *b)
{
    int n = it->n, kl = it->kl, kv = it->kl + it->ku, ld = it->ldab;
    const double *AB = it->AB;
    for (int j = 0; j < n - 1 && kl > 0; j++) {
        int lm = kl < n - j - 1 ? kl : n - j - 1;
        int l = it->bpiv[j] - 1;
        if (l != j) {
            double t = b[l];
            b[l] = b[j];
            b[j] = t;
        }
        const double *col = AB + (size_t)j * ld + kv + 1;
        double bj = b[j];
        for (int i = 0; i < lm; i++)
            b[j + 1 + i] -= col[i] * bj;
    }
    for (int j = n - 1; j >= 0; j--) {
        const double *col = AB + (size_t)j * ld + kv - j;   /* U(i, j) = col[i] */
        b[j] /= col[j];
        double bj = b[j];
        int i0 = j - kv > 0 ? j - kv : 0;
        for (int i = i0; i < j; i++)
            b[i] -= col[i] * bj;
    }
}

/* r = f + M u + D w with u = a0 x + a2 v + a3 a, w = a1 x + a4 v + a5 a
 * (f may be NULL: the perturbation form), then K_eff^-1 r by one band
 * solve; the result to out (global order). */
static void banded_apply(rotor_integrator *it, const double *x, const double *v, const double *a,
                         const double *f, double *out)
{
    int n = it->n;
    double *u = it->uw, *w = it->uw + n;
    for (int i = 0; i < n; i++) {
        u[i] = it->a0 * x[i] + it->a2 * v[i] + it->a3 * a[i];
        w[i] = it->a1 * x[i] + it->a4 * v[i] + it->a5 * a[i];
    }
    for (int i = 0; i < n; i++) {
        double acc = f ? f[i] : 0;
        for (int e = it->row_ptr[i]; e < it->row_ptr[i + 1]; e++)
            acc += it->mval[e] * u[it->col[e]] + it->dval[e] * w[it->col[e]];
        out[i] = acc;
    }
}

static void banded_solve_global(rotor_integrator *it, double *r)
{
    int n = it->n;
    double *rb = it->uw + 2 * n;
    for (int k = 0; k < n; k++)
        rb[k] = r[it->perm[k]];
    band_solve(it, rb);
    for (int k = 0; k < n; k++)
        r[it->perm[k]] = rb[k];
}

/* ---- create ---------------------------------------------------------------- */

/* Groups the disks' unbalance by the speed ratio of their shafts. */
static int unbalance_group_of(rotor_integrator *it, double ratio)
{
    for (int g = 0; g < it->n_group; g++)
        if (it->group[g].ratio == ratio)
            return g;
    unbalance_group *u = &it->group[it->n_group];
    memset(u, 0, sizeof *u);
    u->ratio = ratio;
    return it->n_group++;
}

/* Ball bearings replaced by their static tangent (the benchmark floor):
 * F ~ F_s + T (z - z_s): stiffness B^T T B, load -B^T (F_s - T z_s). */
static void linearise_conn(rotor_integrator *it, const rotor_conn *c)
{
    const rotor_system *sys = it->sys;
    int n = it->n, a = c->a, r = c->b;
    const double *xs = sys->x_static, *T = sys->tangent[c->index];
    double zs[2], Fs[2];
    conn_relative(c, xs, zs);
    rotor_conn c0 = *c;
    if (c0.kind->start)
        c0.kind->start(&c0, 0);
    if (c0.kind->phase)
        c0.kind->phase(&c0, 0);
    c0.kind->force(&c0, zs, NULL, Fs, NULL, NULL);
    double off[2] = {Fs[0] - (T[0] * zs[0] + T[1] * zs[1]), Fs[1] - (T[2] * zs[0] + T[3] * zs[1])};
    for (int i = 0; i < 2; i++) {
        it->f_const[a + i] -= off[i];
        if (r >= 0)
            it->f_const[r + i] += off[i];
    }
    system_add_pair(it->K_lin, n, a, r, T);
}

rotor_status rotor_integrator_create(const rotor_system *sys, const rotor_run *run,
                                     rotor_integrator **out, rotor_error *err)
{
    *out = NULL;
    const rotor_solver *sv = &run->solver;
    if (!(run->speed > 0) || !isfinite(run->speed))
        return rotor_fail(err, ROTOR_EINVAL, "rotor_integrator_create", "speed must be > 0");
    if (sv->steps_per_rev < 4 || sv->record_revs < 1 || sv->transient_revs < 0 ||
        !(sv->beta > 0) || !(sv->gamma >= 0.5) || !(sv->tol > 0) || sv->max_iter < 1 ||
        !(sv->bound > 0))
        return rotor_fail(err, ROTOR_EINVAL, "rotor_integrator_create", "invalid solver settings");
    rotor_integrator *it = calloc(1, sizeof *it);
    if (!it)
        return rotor_fail(err, ROTOR_ENOMEM, "newmark", "out of memory");
    const rotor_model *md = &sys->model;
    int n = sys->n;
    rotor_status st = ROTOR_OK;
    double *Kinv = NULL, *Q = NULL, *R = NULL;
    it->sys = sys;
    it->run = *run;
    it->n = n;
    it->speed = run->speed;
    it->spr = sv->steps_per_rev;
    it->dt = 2 * M_PI / (run->speed * it->spr);
    it->tol = sv->tol;
    it->max_iter = sv->max_iter;
    it->bound = sv->bound;

    size_t nn = (size_t)n * n;
    it->kf = dense_alloc(n, 1);
    it->f_const = dense_alloc(n, 1);
    it->K_lin = dense_alloc(n, n);
    it->D = dense_alloc(n, n);
    it->xva = dense_alloc(3 * n, 1);
    it->xl = dense_alloc(n, 1);
    it->xlim = dense_alloc(n, 1);
    it->cosr = dense_alloc(it->spr, 1);
    it->sinr = dense_alloc(it->spr, 1);
    Kinv = dense_alloc(n, n);
    if (!it->kf || !it->f_const || !it->K_lin || !it->D || !it->xva || !it->xl || !it->xlim ||
        !it->cosr || !it->sinr || !Kinv)
        goto oom;
    /* check_state's test as one comparison per DOF: |x| <= bound for the
     * translations, and for a shaft's rotations |x| <= bound or finite */
    for (int i = 0; i < n; i++)
        it->xlim[i] = i < sys->layout.n_shaft_dof && i % 4 >= 2 ? fmax(it->bound, DBL_MAX)
                                                                : it->bound;
    for (int k = 0; k < it->spr; k++) {
        it->cosr[k] = cos(2 * M_PI * k / it->spr);
        it->sinr[k] = sin(2 * M_PI * k / it->spr);
    }

    /* linear part: K + K_B (+ bearing tangents when linearised), D */
    memcpy(it->K_lin, sys->K, nn * sizeof(double));
    system_add_circulatory(sys, run->speed, it->K_lin);
    for (size_t i = 0; i < nn; i++)
        it->D[i] = sys->C[i] + run->speed * sys->G[i];
    memcpy(it->f_const, sys->f_g, (size_t)n * sizeof(double));
    system_maneuver_loads(sys, &run->maneuver, run->speed, it->f_const, it->K_lin, it->D);

    /* nonlinear connections, from the kind table */
    rotor_conn all[ROTOR_MAX_CONNS];
    int n_all = conn_collect_all(sys, run, 0, all, ROTOR_MAX_CONNS);
    if (n_all < 0) {
        st = rotor_fail(err, ROTOR_EINVAL, "newmark", "too many nonlinear connections");
        goto fail;
    }
    it->conn = malloc(sizeof *it->conn * (size_t)(n_all > 0 ? n_all : 1));
    if (!it->conn)
        goto oom;
    for (int c = 0; c < n_all; c++) {
        if (run->linear_bearings && all[c].kind->at_rest) {
            linearise_conn(it, &all[c]);
            continue;
        }
        it->conn[it->n_conn++] = all[c];
        it->velocity |= all[c].kind->velocity;
        it->guarded |= all[c].kind->domain != NULL;
    }
    it->m = 2 * it->n_conn;
    int m = it->m;
    it->W = dense_alloc(n, m > 0 ? m : 1);
    it->S = dense_alloc(m > 0 ? m : 1, m > 0 ? m : 1);
    it->St = dense_alloc(m > 0 ? m : 1, m > 0 ? m : 1);
    if (!it->W || !it->S || !it->St)
        goto oom;

    /* unbalance (eq. 28) grouped by the spin of each disk's shaft (s12) */
    if (run->unbalance)
        for (int d = 0; d < md->n_disks; d++) {
            const rotor_disk *k = &md->disks[d];
            int g = unbalance_group_of(it, system_disk_ratio(sys, d));
            double w = it->group[g].ratio * run->speed;
            it->unb[it->n_unb].dof = rotor_layout_node(&sys->layout, k->shaft, k->node);
            it->unb[it->n_unb].group = g;
            it->unb[it->n_unb].u = k->m * k->e * w * w;
            it->unb[it->n_unb].cp = cos(k->phase);
            it->unb[it->n_unb].sp = sin(k->phase);
            it->n_unb++;
        }

    /* Newmark coefficients (beta, gamma) */
    double beta = sv->beta, gamma = sv->gamma, dt = it->dt;
    double a0 = 1 / (beta * dt * dt), a1 = gamma / (beta * dt), a2 = 1 / (beta * dt),
           a3 = 1 / (2 * beta) - 1, a4 = gamma / beta - 1, a5 = dt / 2 * (gamma / beta - 2);
    it->a0 = a0;
    it->a1 = a1;
    it->a2 = a2;
    it->a3 = a3;
    it->a4 = a4;
    it->a5 = a5;
    it->dtg0 = dt * (1 - gamma);
    it->dtg1 = dt * gamma;

    for (size_t i = 0; i < nn; i++)
        Kinv[i] = it->K_lin[i] + a0 * sys->M[i] + a1 * it->D[i];
    if (n >= rotor_newmark_banded_min_dof) {
        if ((st = banded_init(it, Kinv, err)) != ROTOR_OK)
            goto fail;
    } else if (dense_invert(Kinv, n) != 0) {
        st = rotor_fail(err, ROTOR_ESINGULAR, "newmark", "effective stiffness is singular");
        goto fail;
    }
    if (!it->banded) {
        /* P = Kinv [a0 M + a1 D | a2 M + a4 D | a3 M + a5 D], stored by columns */
        const double cm[3] = {a0, a2, a3}, cd[3] = {a1, a4, a5};
        Q = dense_alloc(n, n);
        R = dense_alloc(n, n);
        it->P = dense_alloc(n, 3 * n);
        if (!Q || !R || !it->P)
            goto oom;
        for (int blk = 0; blk < 3; blk++) {
            for (size_t i = 0; i < nn; i++)
                Q[i] = cm[blk] * sys->M[i] + cd[blk] * it->D[i];
            cblas_dgemm(CblasRowMajor, CblasNoTrans, CblasNoTrans, n, n, n, 1.0, Kinv, n, Q, n, 0.0,
                        R, n);
            for (int i = 0; i < n; i++)
                for (int j = 0; j < n; j++)
                    it->P[(size_t)(blk * n + j) * n + i] = R[(size_t)i * n + j];
        }
        dense_matvec(Kinv, n, n, it->f_const, it->kf);
        for (int g = 0; g < it->n_group; g++) {
            it->group[g].uc = dense_alloc(n, 1);
            it->group[g].us = dense_alloc(n, 1);
            if (!it->group[g].uc || !it->group[g].us)
                goto oom;
        }
        for (int d = 0; d < it->n_unb; d++) {
            double u = it->unb[d].u, cp = it->unb[d].cp, sp = it->unb[d].sp;
            int a = it->unb[d].dof;
            unbalance_group *gr = &it->group[it->unb[d].group];
            /* f_x = u cos(th + phi), f_y = u sin(th + phi) (eq. 28) */
            for (int i = 0; i < n; i++) {
                double kx = Kinv[i * n + a], ky = Kinv[i * n + a + 1];
                gr->uc[i] += u * (cp * kx + sp * ky);
                gr->us[i] += u * (-sp * kx + cp * ky);
            }
        }
        /* W = Kinv B^T, S = B W */
        for (int c = 0; c < it->n_conn; c++) {
            const rotor_conn *ch = &it->conn[c];
            for (int i = 0; i < n; i++)
                for (int q = 0; q < 2; q++) {
                    double w = Kinv[i * n + ch->a + q];
                    if (ch->b >= 0)
                        w -= Kinv[i * n + ch->b + q];
                    it->W[(size_t)(2 * c + q) * n + i] = w;
                }
        }
    }
    for (int c = 0; c < it->n_conn; c++) {
        const rotor_conn *ch = &it->conn[c];
        for (int q = 0; q < 2; q++)
            for (int j = 0; j < m; j++) {
                double s = it->W[(size_t)j * n + ch->a + q];
                if (ch->b >= 0)
                    s -= it->W[(size_t)j * n + ch->b + q];
                it->S[(2 * c + q) * m + j] = s;
                it->St[j * m + 2 * c + q] = s;
            }
    }
    free(Kinv);
    free(Q);
    free(R);
    Kinv = Q = R = NULL;
    if ((st = rotor_integrator_reset(it, NULL, NULL, 0, err)) != ROTOR_OK)
        goto fail;
    *out = it;
    return ROTOR_OK;
oom:
    st = rotor_fail(err, ROTOR_ENOMEM, "newmark", "out of memory");
fail:
    free(Kinv);
    free(Q);
    free(R);
    rotor_integrator_free(&it);
    return st;
}

/* ---- the step ---------------------------------------------------------------- */

/* y[i] += sum_j A[j][i] x[j] over the cols columns of the column-stored
 * rows x cols matrix A.  Each y[i] adds its terms in the order j = 0, 1,
 * ..., exactly as a row-by-row dot product would, so the result is the
 * same to the bit; but across i there is no dependency chain.  The rows
 * go in blocks of nv x 4 held in registers over all the columns (one
 * load and store of y per block, one broadcast of x[j] and nv products
 * and sums per column, four columns per pass); the last rows % 4 one by
 * one.  sign x[j] is exact for sign = +-1, the callers' values. */
static inline __attribute__((always_inline)) void axpy_block(const double *restrict A, int rows,
                                                              int cols, const double *restrict xs,
                                                              double *restrict y, const int nv)
{
    simd_v4 acc[6];
    for (int v = 0; v < nv; v++)
        acc[v] = simd_load(y + 4 * v);
    int j = 0;
    for (; j + 4 <= cols; j += 4) {
        const double *a = A + (size_t)j * rows;
        simd_v4 x0 = simd_splat(xs[j]), x1 = simd_splat(xs[j + 1]), x2 = simd_splat(xs[j + 2]),
                x3 = simd_splat(xs[j + 3]);
        for (int v = 0; v < nv; v++) {
            simd_v4 t = acc[v] + simd_load(a + 4 * v) * x0;
            t = t + simd_load(a + rows + 4 * v) * x1;
            t = t + simd_load(a + 2 * rows + 4 * v) * x2;
            acc[v] = t + simd_load(a + 3 * rows + 4 * v) * x3;
        }
    }
    for (; j < cols; j++) {
        simd_v4 xj = simd_splat(xs[j]);
        for (int v = 0; v < nv; v++)
            acc[v] += simd_load(A + (size_t)j * rows + 4 * v) * xj;
    }
    for (int v = 0; v < nv; v++)
        simd_store(y + 4 * v, acc[v]);
}

STEP_KERNEL void dense_axpy_columns(const double *restrict A, int rows, int cols,
                                    const double *restrict x, double sign, double *restrict y)
{
    enum { XS_MAX = 256 };
    double xs[XS_MAX];
    const double *xp = x;
    if (sign != 1 && cols <= XS_MAX) {
        for (int j = 0; j < cols; j++)
            xs[j] = sign * x[j];
        xp = xs;
    } else if (sign != 1) {
        /* not a step's size: the plain loop */
        for (int i = 0; i < rows; i++) {
            double t = y[i];
            for (int j = 0; j < cols; j++)
                t += A[(size_t)j * rows + i] * (sign * x[j]);
            y[i] = t;
        }
        return;
    }
    /* the common sizes with the column stride a constant (addresses then
     * need no registers of their own) */
    switch (rows) {
    case 24: axpy_block(A, 24, cols, xp, y, 6); return;
    case 20: axpy_block(A, 20, cols, xp, y, 5); return;
    case 16: axpy_block(A, 16, cols, xp, y, 4); return;
    case 12: axpy_block(A, 12, cols, xp, y, 3); return;
    case 8: axpy_block(A, 8, cols, xp, y, 2); return;
    default: break;
    }
    int i0 = 0;
    for (; i0 + 24 <= rows; i0 += 24)
        axpy_block(A + i0, rows, cols, xp, y + i0, 6);
    switch ((rows - i0) / 4) {
    case 5: axpy_block(A + i0, rows, cols, xp, y + i0, 5); break;
    case 4: axpy_block(A + i0, rows, cols, xp, y + i0, 4); break;
    case 3: axpy_block(A + i0, rows, cols, xp, y + i0, 3); break;
    case 2: axpy_block(A + i0, rows, cols, xp, y + i0, 2); break;
    case 1: axpy_block(A + i0, rows, cols, xp, y + i0, 1); break;
    default: break;
    }
    for (int i = i0 + (rows - i0) / 4 * 4; i < rows; i++) {
        double t = y[i];
        for (int j = 0; j < cols; j++)
            t += A[(size_t)j * rows + i] * xp[j];
        y[i] = t;
    }
}

/* cos, sin of unbalance group g's angle at step k: the table when the
 * group turns with the reference at angle 0 (exact, no libm call). */
static void forcing_phase(const rotor_integrator *it, int g, long k, double *c, double *s)
{
    const unbalance_group *u = &it->group[g];
    if (u->table) {
        int r = (int)(k % it->spr);
        *c = it->cosr[r];
        *s = it->sinr[r];
        return;
    }
    double th = u->angle0 + u->ratio * (2 * M_PI / it->spr) * (double)k;
    *c = cos(th);
    *s = sin(th);
}

/* y = kf + c uc + s us (the constant load and the first unbalance group) */
STEP_KERNEL static void unbalance_load(int n, const double *restrict kf, const double *restrict uc,
                                       const double *restrict us, double c, double s,
                                       double *restrict y)
{
    for (int i = 0; i < n; i++)
        y[i] = kf[i] + c * uc[i] + s * us[i];
}

/* x_lin of step k -> k + 1 into it->xl:
 * K_eff^-1 (f + M(a0 x + a2 v + a3 a) + D(a1 x + a4 v + a5 a)). */
static void linear_part(rotor_integrator *it, long k1)
{
    int n = it->n;
    double c[ROTOR_MAX_SHAFTS], s[ROTOR_MAX_SHAFTS];
    for (int g = 0; g < it->n_group; g++)
        forcing_phase(it, g, k1, &c[g], &s[g]);
    if (it->banded) {
        double *r = it->xl;
        banded_apply(it, it->xva, it->xva + n, it->xva + 2 * n, it->f_const, r);
        for (int d = 0; d < it->n_unb; d++) {
            /* f_x = u cos(th + phi), f_y = u sin(th + phi) (eq. 28) */
            int g = it->unb[d].group;
            r[it->unb[d].dof] += it->unb[d].u * (c[g] * it->unb[d].cp - s[g] * it->unb[d].sp);
            r[it->unb[d].dof + 1] += it->unb[d].u * (s[g] * it->unb[d].cp + c[g] * it->unb[d].sp);
        }
        banded_solve_global(it, r);
        return;
    }
    if (it->n_group == 0) {
        memcpy(it->xl, it->kf, sizeof(double) * (size_t)n);
    } else {
        unbalance_load(n, it->kf, it->group[0].uc, it->group[0].us, c[0], s[0], it->xl);
        for (int g = 1; g < it->n_group; g++)
            for (int i = 0; i < n; i++)
                it->xl[i] += c[g] * it->group[g].uc[i] + s[g] * it->group[g].us[i];
    }
    dense_axpy_columns(it->P, n, 3 * n, it->xva, 1, it->xl);
}

/* zd0 = -a1 z_n - a4 zd_n - a5 zdd_n for the connections that depend on
 * velocity, so that within the step zd = a1 z + zd0 (the Newmark velocity
 * update written on the relative motion). */
static void velocity_predictor(rotor_integrator *it)
{
    const double *x = it->xva, *v = it->xva + it->n, *a = it->xva + 2 * it->n;
    for (int c = 0; c < it->n_conn; c++) {
        const rotor_conn *cn = &it->conn[c];
        if (!cn->kind->velocity)
            continue;
        double z[2], zd[2], zdd[2];
        conn_relative(cn, x, z);
        conn_difference(cn, v, zd);
        conn_difference(cn, a, zdd);
        for (int q = 0; q < 2; q++)
            it->zd0[2 * c + q] = -it->a1 * z[q] - it->a4 * zd[q] - it->a5 * zdd[q];
    }
}

/* A connection left its domain (a squeeze-film ring at its clearance,
 * docs/supports.md): a failed run whose reason is the kind's, with the
 * time, the speed and the whirl sense of that connection's motion. */
static rotor_status out_of_domain(rotor_integrator *it, int c, const double *z, double t,
                                  rotor_error *err)
{
    const rotor_conn *cn = &it->conn[c];
    char why[200] = "";
    cn->kind->domain(cn, z + 2 * c, why, sizeof why);
    if (err) {
        double zd[2];
        conn_difference(cn, it->xva + it->n, zd);
        double h = z[2 * c] * zd[1] - z[2 * c + 1] * zd[0];
        err->t = t;
        err->speed = it->speed;
        snprintf(err->whirl, sizeof err->whirl, "%s", h > 0 ? "forward" : h < 0 ? "backward" : "");
    }
    return rotor_fail(err, ROTOR_EDIVERGED, "newmark", "%s at t = %.6g s (speed %g rad/s)", why,
                      t, it->speed);
}

/* a_new = a0 (x_new - x) - a2 v - a3 a;  v_new = v + dt((1-g) a + g a_new),
 * and in the same pass check_state's test (!(|x| <= limit) is also true
 * for NaN).  Returns 1 when the new state passes it. */
STEP_KERNEL static int newmark_update(const rotor_integrator *it, int n, double *restrict x,
                                      double *restrict v, double *restrict a,
                                      const double *restrict xl, const double *restrict xlim)
{
    double a0 = it->a0, a2 = it->a2, a3 = it->a3, dtg0 = it->dtg0, dtg1 = it->dtg1;
    long bad = 0;
    for (int i = 0; i < n; i++) {
        double xn = xl[i];
        double an = a0 * (xn - x[i]) - a2 * v[i] - a3 * a[i];
        v[i] += dtg0 * a[i] + dtg1 * an;
        a[i] = an;
        x[i] = xn;
        bad |= !(fabs(xn) <= xlim[i]);
    }
    return !bad;
}

/* One Newmark step from state index k to k + 1 (x, v, a in it->xva).
 * *ok: 0 when the new state fails check_state's fast test. */
static rotor_status newmark_step(rotor_integrator *it, long k, int *ok, rotor_error *err)
{
    int n = it->n, m = it->m;
    double *x = it->xva, *v = it->xva + n, *a = it->xva + 2 * n;
    double t1 = (k + 1) * it->dt, lim = 0;
    if (m > 0) {
        /* what needs only the old state and the time first: the phase's
         * libm calls then run beside the linear part's long sums */
        lim = newton_limit(it->tol, x, it->conn, it->n_conn);
        if (it->velocity)
            velocity_predictor(it);
        conn_phase(it, t1);
    }
    linear_part(it, k + 1);
    if (m > 0) {
        double zl[MAX_M];
        conn_z(it, it->xl, zl);
        newton_system ns = newton_of(it);
        double Fp[MAX_M], Fk[MAX_M];
        if (!it->guarded && it->newton_only == 0) {
            force_extrapolation(it, Fp);
            ns.F_pred = Fp;
            ns.fixed_point = 1;
        } else if (it->newton_only > 0) {
            it->newton_only--;
        }
        memcpy(Fk, it->F, sizeof(double) * (size_t)m);
        int iters = 0;
        double dmax = 0;
        newton_outcome o = newton_iterate(&ns, zl, it->z, lim, &iters, &dmax);
        /* after a hand-over, Newton alone for a while (the iteration did
         * not contract here, and will not a step later) */
        if (ns.fell_back)
            it->newton_only = 64;
        memcpy(it->Fh[1], it->Fh[0], sizeof(double) * (size_t)m);
        memcpy(it->Fh[0], Fk, sizeof(double) * (size_t)m);
        it->n_hist += it->n_hist < 2;
        if (o == NEWTON_OUT_OF_DOMAIN)
            return out_of_domain(it, ns.bad_conn, it->z, t1, err);
        if (o == NEWTON_SINGULAR)
            return rotor_fail(err, ROTOR_ENOCONV, "newmark",
                              "singular Newton matrix at t = %.6g s (speed %g rad/s)", t1,
                              it->speed);
        it->newton_iterations += iters;
        if (o != NEWTON_CONVERGED) {
            if (err) {
                err->t = t1;
                err->speed = it->speed;
            }
            return rotor_fail(err, ROTOR_ENOCONV, "newmark",
                              "Newton did not converge in %d iterations at t = %.6g s (speed %g rad/s): last correction %.3g m, tolerance %.3g m",
                              it->max_iter, t1, it->speed, dmax, lim);
        }
        dense_axpy_columns(it->W, n, m, it->F, -1, it->xl);
    }
    *ok = newmark_update(it, n, x, v, a, it->xl, it->xlim);
    return ROTOR_OK;
}

/* Divergence (docs/model.md s9): a non-finite state or a translational
 * displacement beyond the bound.  Names the whirl direction of the
 * largest-moving node: sign of x vy - y vx. */
static rotor_status check_state(const rotor_integrator *it, long k, rotor_error *err)
{
    const rotor_layout *l = &it->sys->layout;
    const double *x = it->xva, *v = it->xva + it->n;
    /* fast path: one comparison per DOF; !(|x| <= bound) is also true for
     * NaN, and a non-finite velocity makes x non-finite a step later */
    int ok = 1, ns = l->n_shaft_dof;
    for (int i = 0; i < it->n; i++)
        ok &= fabs(x[i]) <= it->bound || (i < ns && (i % 4) >= 2 && isfinite(x[i]));
    if (ok)
        return ROTOR_OK;
    int bad = -1;
    double worst = 0;
    for (int i = 0; i < it->n; i++) {
        int trans = rotor_layout_translational(l, i);
        if (!isfinite(x[i]) || !isfinite(v[i])) {
            bad = i;
            worst = INFINITY;
            break;
        }
        if (trans && fabs(x[i]) > it->bound && fabs(x[i]) > worst) {
            bad = i;
            worst = fabs(x[i]);
        }
    }
    if (bad < 0)
        return ROTOR_OK;
    double t = (k + 1) * it->dt;
    if (err) {
        err->t = t;
        err->speed = it->speed;
        /* whirl of the pair with the largest radius */
        int best = -1;
        double rmax = -1;
        for (int i = 0; i + 1 < it->n; i += (i < ns ? 4 : 2)) {
            double r = x[i] * x[i] + x[i + 1] * x[i + 1];
            if (isfinite(r) && r > rmax) {
                rmax = r;
                best = i;
            }
        }
        const char *w = "";
        if (best >= 0) {
            double h = x[best] * v[best + 1] - x[best + 1] * v[best];
            w = h > 0 ? "forward" : h < 0 ? "backward" : "";
        }
        snprintf(err->whirl, sizeof err->whirl, "%s", w);
    }
    if (!isfinite(worst))
        return rotor_fail(err, ROTOR_EDIVERGED, "newmark",
                          "the state became non-finite at t = %.6g s (speed %g rad/s)%s%s", t,
                          it->speed, err && err->whirl[0] ? ", whirl " : "",
                          err ? err->whirl : "");
    return rotor_fail(err, ROTOR_EDIVERGED, "newmark",
                      "diverged at t = %.6g s (speed %g rad/s): |x| = %.3g m exceeds the bound %.3g m%s%s",
                      t, it->speed, worst, it->bound, err && err->whirl[0] ? ", whirl " : "",
                      err ? err->whirl : "");
}

rotor_status rotor_integrator_step(rotor_integrator *it, rotor_error *err)
{
    int ok = 0;
    rotor_status st = newmark_step(it, it->k, &ok, err);
    if (st == ROTOR_OK && !ok)
        st = check_state(it, it->k, err);
    if (st == ROTOR_OK)
        it->k++;
    return st;
}

/* ---- reset: the state at t = 0 --------------------------------------------------- */

/* Initial acceleration from the equation of motion at t = 0. */
static rotor_status initial_acceleration(rotor_integrator *it, rotor_error *err)
{
    const rotor_system *sys = it->sys;
    int n = it->n;
    double *x = it->xva, *v = it->xva + n, *a = it->xva + 2 * n;
    double *rhs = it->xl;
    double *Mc = dense_alloc(n, n);
    if (!Mc)
        return rotor_fail(err, ROTOR_ENOMEM, "newmark", "out of memory");
    memcpy(rhs, it->f_const, (size_t)n * sizeof *rhs);
    for (int d = 0; d < it->n_unb; d++) {
        double c, s;
        forcing_phase(it, it->unb[d].group, 0, &c, &s);
        double u = it->unb[d].u, cp = it->unb[d].cp, sp = it->unb[d].sp;
        int o = it->unb[d].dof;
        if (it->group[it->unb[d].group].table) {
            rhs[o] += u * cp;   /* cos(0 + phi) */
            rhs[o + 1] += u * sp;
        } else {
            rhs[o] += u * (c * cp - s * sp);
            rhs[o + 1] += u * (s * cp + c * sp);
        }
    }
    for (int i = 0; i < n; i++) {
        double s = 0;
        for (int j = 0; j < n; j++)
            s += it->K_lin[i * n + j] * x[j] + it->D[i * n + j] * v[j];
        rhs[i] -= s;
    }
    double z[MAX_M];
    conn_z(it, x, z);
    conn_phase(it, 0);
    if (it->velocity) {
        /* at t = 0 the relative velocity is the state's own: zd = B v */
        for (int c = 0; c < it->n_conn; c++) {
            double zd[2];
            conn_difference(&it->conn[c], v, zd);
            it->zd0[2 * c] = zd[0] - it->a1 * z[2 * c];
            it->zd0[2 * c + 1] = zd[1] - it->a1 * z[2 * c + 1];
        }
    }
    newton_system ns = newton_of(it);
    if (newton_eval(&ns, z, 1) > 0) {
        free(Mc);
        return out_of_domain(it, ns.bad_conn, z, 0, err);
    }
    memcpy(it->z, z, sizeof(double) * (size_t)it->m);
    for (int c = 0; c < it->n_conn; c++) {
        const rotor_conn *ch = &it->conn[c];
        for (int q = 0; q < 2; q++) {
            rhs[ch->a + q] -= it->F[2 * c + q];
            if (ch->b >= 0)
                rhs[ch->b + q] += it->F[2 * c + q];
        }
    }
    memcpy(Mc, sys->M, (size_t)n * n * sizeof *Mc);
    memcpy(a, rhs, (size_t)n * sizeof *a);
    rotor_status st = ROTOR_OK;
    if (LAPACKE_dposv(LAPACK_ROW_MAJOR, 'U', n, 1, Mc, n, a, 1) != 0)
        st = rotor_fail(err, ROTOR_ESINGULAR, "newmark", "mass matrix is not positive definite");
    free(Mc);
    return st;
}

rotor_status rotor_integrator_reset(rotor_integrator *it, const double *x, const double *v,
                                    double angle, rotor_error *err)
{
    int n = it->n;
    memcpy(it->xva, x ? x : it->sys->x_static, (size_t)n * sizeof(double));
    if (v)
        memcpy(it->xva + n, v, (size_t)n * sizeof(double));
    else
        memset(it->xva + n, 0, (size_t)n * sizeof(double));
    memset(it->xva + 2 * n, 0, (size_t)n * sizeof(double));
    it->angle0 = angle;
    it->k = 0;
    it->newton_iterations = 0;
    it->n_hist = 0;
    it->newton_only = 0;
    /* the table is exact for a load that turns with the reference from
     * angle 0 (whole revolutions): cos(2 pi k / spr) */
    double rev = remainder(angle, 2 * M_PI);
    for (int g = 0; g < it->n_group; g++) {
        unbalance_group *u = &it->group[g];
        u->table = u->ratio == 1 && fabs(rev) <= 1e-9 * fmax(1, fabs(angle));
        u->angle0 = u->ratio * angle;
    }
    for (int c = 0; c < it->n_conn; c++)
        if (it->conn[c].kind->start)
            it->conn[c].kind->start(&it->conn[c], angle);
    /* the connection forces of the initial state seed the first predictor */
    return initial_acceleration(it, err);
}

/* ---- snapshots (the auto protocol's undo, core/steady.c) -------------------------- */

struct integrator_snapshot {
    rotor_integrator it;   /* every member (the arrays it points to are the run's) */
    double *xva;           /* the state, 3n */
    rotor_conn *conn;      /* the connections (their phase), n_conn */
};

integrator_snapshot *integrator_snapshot_alloc(const rotor_integrator *it)
{
    integrator_snapshot *s = malloc(sizeof *s);
    if (!s)
        return NULL;
    s->xva = dense_alloc(3 * it->n, 1);
    s->conn = malloc(sizeof *s->conn * (size_t)(it->n_conn > 0 ? it->n_conn : 1));
    if (!s->xva || !s->conn) {
        integrator_snapshot_free(s);
        return NULL;
    }
    return s;
}

void integrator_snapshot_free(integrator_snapshot *s)
{
    if (!s)
        return;
    free(s->xva);
    free(s->conn);
    free(s);
}

void integrator_save(const rotor_integrator *it, integrator_snapshot *s)
{
    s->it = *it;
    memcpy(s->xva, it->xva, sizeof(double) * 3 * (size_t)it->n);
    memcpy(s->conn, it->conn, sizeof *it->conn * (size_t)it->n_conn);
}

/* Everything a step changes comes back; the scratch the tangent and lift
 * make on first use stays as it is now. */
void integrator_restore(rotor_integrator *it, const integrator_snapshot *s)
{
    int tk = it->tk;
    double *tY = it->tY, *Mchol = it->Mchol, *lrhs = it->lrhs;
    *it = s->it;
    it->tk = tk;
    it->tY = tY;
    it->Mchol = Mchol;
    it->lrhs = lrhs;
    memcpy(it->xva, s->xva, sizeof(double) * 3 * (size_t)it->n);
    memcpy(it->conn, s->conn, sizeof *it->conn * (size_t)it->n_conn);
}

/* ---- accessors ------------------------------------------------------------------- */

const double *rotor_integrator_x(const rotor_integrator *it) { return it->xva; }
const double *rotor_integrator_v(const rotor_integrator *it) { return it->xva + it->n; }
const double *rotor_integrator_a(const rotor_integrator *it) { return it->xva + 2 * it->n; }
long rotor_integrator_steps(const rotor_integrator *it) { return it->k; }
double rotor_integrator_dt(const rotor_integrator *it) { return it->dt; }
long rotor_integrator_newton_iterations(const rotor_integrator *it)
{
    return it->newton_iterations;
}
double rotor_integrator_angle(const rotor_integrator *it)
{
    return it->angle0 + it->speed * (double)it->k * it->dt;
}
int integrator_conn_count(const rotor_integrator *it) { return it->n_conn; }
const rotor_system *integrator_system(const rotor_integrator *it) { return it->sys; }
const rotor_conn *integrator_conn(const rotor_integrator *it, int c) { return &it->conn[c]; }

const double *integrator_conn_forces(const rotor_integrator *it) { return it->F; }

/* ---- the tangent map (docs/model.md s13) ------------------------------------------ */

static rotor_status scratch(rotor_integrator *it, int k, rotor_error *err)
{
    if (k <= it->tk)
        return ROTOR_OK;
    double *y = realloc(it->tY, sizeof(double) * (size_t)it->n * (size_t)k);
    if (!y)
        return rotor_fail(err, ROTOR_ENOMEM, "rotor_integrator_tangent", "out of memory");
    it->tY = y;
    double *r = realloc(it->lrhs, sizeof(double) * (size_t)it->n * (size_t)k);
    if (!r)
        return rotor_fail(err, ROTOR_ENOMEM, "rotor_integrator_tangent", "out of memory");
    it->lrhs = r;
    it->tk = k;
    return ROTOR_OK;
}

/* The tangents Jz, Jv of every connection at the current state z (the
 * converged one after a step), velocity at zd = a1 z + zd0. */
static void current_tangents(rotor_integrator *it, const double *z, double *Jz, double *Jv)
{
    for (int c = 0; c < it->n_conn; c++) {
        const rotor_conn *cn = &it->conn[c];
        double F[2];
        if (!cn->kind->velocity) {
            cn->kind->force(cn, z + 2 * c, NULL, F, Jz + 4 * c, NULL);
            memset(Jv + 4 * c, 0, 4 * sizeof *Jv);
            continue;
        }
        double zd[2] = {it->a1 * z[2 * c] + it->zd0[2 * c],
                        it->a1 * z[2 * c + 1] + it->zd0[2 * c + 1]};
        cn->kind->force(cn, z + 2 * c, zd, F, Jz + 4 * c, Jv + 4 * c);
    }
}

/* Step map x' = x_lin(x, v, a) - W F(z', zd'), z' = B x' - s,
 * zd' = a1 z' + zd0(x, v, a).  Perturbed:
 *   (I + S Jt) dz' = B dx_lin - S Jv dzd0,   Jt = Jz + a1 Jv,
 *   dx' = dx_lin - W (Jt dz' + Jv dzd0),     dzd0 = -B (a1 dx + a4 dv + a5 da),
 * then da', dv' by the Newmark update. */
rotor_status rotor_integrator_tangent(rotor_integrator *it, int k, double *V, rotor_error *err)
{
    int n = it->n, m = it->m, N = 3 * n;
    rotor_status st = scratch(it, k, err);
    if (st != ROTOR_OK)
        return st;
    double *Y = it->tY;   /* dx_lin, n x k */
    if (it->banded) {
        for (int j = 0; j < k; j++) {
            const double *col = V + (size_t)j * N;
            banded_apply(it, col, col + n, col + 2 * n, NULL, Y + (size_t)j * n);
            banded_solve_global(it, Y + (size_t)j * n);
        }
    } else {
        /* P is stored by columns: column-major n x 3n */
        cblas_dgemm(CblasColMajor, CblasNoTrans, CblasNoTrans, n, k, N, 1.0, it->P, n, V, N, 0.0,
                    Y, n);
    }
    double Jz[MAX_M * 2], Jv[MAX_M * 2], Jt[MAX_M * 2];
    newton_matrix nm;
    if (m > 0) {
        current_tangents(it, it->z, Jz, Jv);
        for (int q = 0; q < 2 * m; q++)
            Jt[q] = Jz[q] + it->a1 * Jv[q];
        if (newton_factor(it->S, Jt, m, &nm) != 0)
            return rotor_fail(err, ROTOR_ESINGULAR, "rotor_integrator_tangent",
                              "singular Newton matrix at t = %.6g s", it->k * it->dt);
    }
    for (int j = 0; j < k; j++) {
        double *col = V + (size_t)j * N, *y = Y + (size_t)j * n;
        double *dx = col, *dv = col + n, *da = col + 2 * n;
        if (m > 0) {
            double dz[MAX_M], dzd0[MAX_M], q[MAX_M];
            for (int c = 0; c < it->n_conn; c++) {
                const rotor_conn *cn = &it->conn[c];
                conn_difference(cn, y, dz + 2 * c);
                if (it->velocity) {
                    double bx[2], bv[2], ba[2];
                    conn_difference(cn, dx, bx);
                    conn_difference(cn, dv, bv);
                    conn_difference(cn, da, ba);
                    for (int r = 0; r < 2; r++)
                        dzd0[2 * c + r] = -(it->a1 * bx[r] + it->a4 * bv[r] + it->a5 * ba[r]);
                } else {
                    dzd0[2 * c] = dzd0[2 * c + 1] = 0;
                }
            }
            /* q = Jv dzd0; rhs = B dx_lin - S q */
            for (int c = 0; c < it->n_conn; c++) {
                const double *jv = Jv + 4 * c;
                q[2 * c] = jv[0] * dzd0[2 * c] + jv[1] * dzd0[2 * c + 1];
                q[2 * c + 1] = jv[2] * dzd0[2 * c] + jv[3] * dzd0[2 * c + 1];
            }
            for (int i = 0; i < m; i++) {
                double acc = dz[i];
                for (int l = 0; l < m; l++)
                    acc -= it->S[i * m + l] * q[l];
                dz[i] = acc;
            }
            newton_solve(it->S, Jt, m, &nm, dz);
            /* dF = Jt dz' + q; dx' = dx_lin - W dF */
            double dF[MAX_M];
            for (int c = 0; c < it->n_conn; c++) {
                const double *jt = Jt + 4 * c;
                dF[2 * c] = jt[0] * dz[2 * c] + jt[1] * dz[2 * c + 1] + q[2 * c];
                dF[2 * c + 1] = jt[2] * dz[2 * c] + jt[3] * dz[2 * c + 1] + q[2 * c + 1];
            }
            dense_axpy_columns(it->W, n, m, dF, -1, y);
        }
        for (int i = 0; i < n; i++) {
            double xn = y[i];
            double an = it->a0 * (xn - dx[i]) - it->a2 * dv[i] - it->a3 * da[i];
            dv[i] += it->dtg0 * da[i] + it->dtg1 * an;
            da[i] = an;
            dx[i] = xn;
        }
    }
    return ROTOR_OK;
}

/* M da = -(K_lin + B^T Jz B) dx - (D + B^T Jv B) dv at the current state. */
rotor_status rotor_integrator_lift(rotor_integrator *it, int k, double *V, rotor_error *err)
{
    int n = it->n, N = 3 * n;
    rotor_status st = scratch(it, k, err);
    if (st != ROTOR_OK)
        return st;
    if (!it->Mchol) {
        it->Mchol = dense_alloc(n, n);
        if (!it->Mchol)
            return rotor_fail(err, ROTOR_ENOMEM, "rotor_integrator_lift", "out of memory");
        memcpy(it->Mchol, it->sys->M, sizeof(double) * (size_t)n * n);
        if (LAPACKE_dpotrf(LAPACK_COL_MAJOR, 'U', n, it->Mchol, n) != 0) {
            free(it->Mchol);
            it->Mchol = NULL;
            return rotor_fail(err, ROTOR_ESINGULAR, "rotor_integrator_lift",
                              "mass matrix is not positive definite");
        }
    }
    /* the connections' tangents at the current state, with the relative
     * velocity of the state itself (zd = B v) */
    double z[MAX_M], Jz[MAX_M * 2], Jv[MAX_M * 2];
    conn_z(it, it->xva, z);
    for (int c = 0; c < it->n_conn; c++) {
        const rotor_conn *cn = &it->conn[c];
        double F[2], zd[2];
        conn_difference(cn, it->xva + n, zd);
        cn->kind->force(cn, z + 2 * c, cn->kind->velocity ? zd : NULL, F, Jz + 4 * c, Jv + 4 * c);
        if (!cn->kind->velocity)
            memset(Jv + 4 * c, 0, 4 * sizeof *Jv);
    }
    double *R = it->lrhs;   /* n x k column-major */
    for (int j = 0; j < k; j++) {
        const double *dx = V + (size_t)j * N, *dv = dx + n;
        double *r = R + (size_t)j * n;
        for (int i = 0; i < n; i++) {
            double s = 0;
            for (int l = 0; l < n; l++)
                s += it->K_lin[i * n + l] * dx[l] + it->D[i * n + l] * dv[l];
            r[i] = -s;
        }
        for (int c = 0; c < it->n_conn; c++) {
            double bx[2], bv[2], f[2];
            conn_difference(&it->conn[c], dx, bx);
            conn_difference(&it->conn[c], dv, bv);
            const double *jz = Jz + 4 * c, *jv = Jv + 4 * c;
            f[0] = jz[0] * bx[0] + jz[1] * bx[1] + jv[0] * bv[0] + jv[1] * bv[1];
            f[1] = jz[2] * bx[0] + jz[3] * bx[1] + jv[2] * bv[0] + jv[3] * bv[1];
            const rotor_conn *cn = &it->conn[c];
            r[cn->a] -= f[0];
            r[cn->a + 1] -= f[1];
            if (cn->b >= 0) {
                r[cn->b] += f[0];
                r[cn->b + 1] += f[1];
            }
        }
    }
    /* M is symmetric: its row-major copy is its column-major one */
    if (LAPACKE_dpotrs(LAPACK_COL_MAJOR, 'U', n, k, it->Mchol, n, R, n) != 0)
        return rotor_fail(err, ROTOR_ESINGULAR, "rotor_integrator_lift", "mass solve failed");
    for (int j = 0; j < k; j++)
        memcpy(V + (size_t)j * N + 2 * n, R + (size_t)j * n, sizeof(double) * (size_t)n);
    return ROTOR_OK;
}
