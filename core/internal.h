/* core/internal.h - the engine's private parts, shared by the core sources
 * and the unit tests.  Not for api/ or server/.  Every name shared between
 * core files carries the prefix of the file that defines it. */
#ifndef ROTOR_INTERNAL_H
#define ROTOR_INTERNAL_H

#include "core/rotor.h"
#include "core/analysis.h"

#include <stdarg.h>

/* Fill err (may be NULL) and return code: the one error path. */
rotor_status rotor_fail(rotor_error *err, rotor_status code, const char *where, const char *fmt,
                        ...) __attribute__((format(printf, 4, 5)));
/* The same, naming the model member (dotted path) the error is about. */
rotor_status rotor_fail_field(rotor_error *err, rotor_status code, const char *where,
                              const char *field, const char *fmt, ...)
    __attribute__((format(printf, 5, 6)));

/* ---- beam element (eqs. 2-5): DOF [xa ya txa tya xb yb txb tyb] ------- */
/* An element's cross-section: outer and inner radius at node a (Ra, ra)
 * and node b (Rb, rb), linear in z between (a conical element; uniform
 * when equal, integrated then exactly as before cones existed). */
typedef struct beam_section {
    double Ra, ra, Rb, rb;
} beam_section;
beam_section beam_section_of(const rotor_element *el);
/* The Rayleigh element's M_T, M_R, K and G of section s. */
void beam_rayleigh(double E, double rho, const beam_section *s, double l, double MT[64],
                   double MR[64], double K[64], double G[64]);
/* The Timoshenko element of section s (the shear parameter and Cowper's
 * coefficient of its mid-length section). */
void beam_timoshenko_section(double E, double nu, double rho, const beam_section *s, double l,
                             double MT[64], double MR[64], double K[64], double G[64]);
/* A uniform element's matrices one at a time. */
void beam_mass_translational(double rho, double R, double r, double l, double M[64]);
void beam_mass_rotary(double rho, double R, double r, double l, double M[64]);
void beam_stiffness(double E, double R, double r, double l, double K[64]);
void beam_gyroscopic(double rho, double R, double r, double l, double G[64]);
/* The Timoshenko element (shear and rotary inertia; Nelson 1980): M_T, M_R,
 * K and G at once, shear modulus E / (2 (1 + nu)), Cowper's coefficient. */
void beam_timoshenko(double E, double nu, double rho, double R, double r, double l,
                     double MT[64], double MR[64], double K[64], double G[64]);
double beam_shear_coefficient(double nu, double R, double r);
/* The same with the shear stiffness kappa G [Pa] given. */
void beam_timoshenko_kg(double E, double kG, double rho, double R, double r, double l,
                        double MT[64], double MR[64], double K[64], double G[64]);

/* ---- nonlinear connections: a table of kinds (core/conn.c) ------------- *
 * A connection joins the (x, y) pair at DOF a to the pair at DOF b (b < 0:
 * ground).  Its force depends on the relative displacement
 * z = x_a - s - x_b (s: an offset, e.g. the stator centre) and, for kinds
 * that say so, on the relative velocity; it acts as the internal force
 * +F at a and -F at b on the left-hand side of the equation of motion.
 * Each kind is one file (conn_ball.c, conn_rub.c, conn_sfd.c) with its
 * force, tangent and phase functions; rotor_conn_kinds lists them in the
 * order their connections are numbered. */

typedef struct rotor_conn rotor_conn;

typedef struct rotor_conn_kind {
    const char *name;      /* "ball", "rub" */
    int at_rest;           /* 1: acts in the static problem (docs/model.md s6) */
    int velocity;          /* 1: the force depends on the relative velocity */
    /* Appends the kind's connections of sys to out (at most max; run NULL:
     * the static problem at rest, t = 0); angle is the reference angle at
     * t = 0.  Returns the count, or -1 when out is full. */
    int (*collect)(const rotor_system *sys, const rotor_run *run, double angle, rotor_conn *out,
                   int max);
    /* Sets where the time-dependent part stands at t = 0 when the
     * reference shaft angle is angle (the cage); NULL when there is none. */
    void (*start)(rotor_conn *c, double angle);
    /* Sets the time-dependent part for time t (the cage angle); NULL when
     * there is none. */
    void (*phase)(rotor_conn *c, double t);
    /* Internal force F for relative displacement z and velocity zd (zd may
     * be NULL for kinds without velocity), tangents dF/dz (Jz) and dF/dzd
     * (Jv), row-major 2x2, when not NULL.  Returns 1 in contact. */
    int (*force)(const rotor_conn *c, const double z[2], const double zd[2], double F[2],
                 double Jz[4], double Jv[4]);
    /* 1 when z is inside the kind's domain (a squeeze-film ring inside its
     * clearance); otherwise 0 and, when why is not NULL, the reason.  NULL:
     * the whole plane (docs/supports.md). */
    int (*domain)(const rotor_conn *c, const double z[2], char *why, size_t n);
} rotor_conn_kind;

typedef struct conn_ball_state {
    const rotor_bearing *p;
    double ratio;           /* cage speed / reference speed */
    double rate;            /* cage speed [rad/s] */
    double angle0;          /* cage angle at t = 0 */
    double ccos, csin;      /* cage angle of the current time */
    double cj[ROTOR_MAX_BALLS], sj[ROTOR_MAX_BALLS];   /* cos, sin of 2 pi j / Nb */
    /* cos, sin of each ball's angle at the current time (from ccos, csin
     * and the table, set with them: the force needs them at every
     * evaluation, and a step evaluates twice at one time) */
    double cb[ROTOR_MAX_BALLS], sb[ROTOR_MAX_BALLS];
} conn_ball_state;

typedef struct conn_rub_state {
    double delta, k_o, mu;  /* mu signed by the disk's spin sense (s12) */
} conn_rub_state;

typedef struct conn_sfd_state {
    const rotor_bearing *p; /* the bearing (name, damper parameters) */
    double c;               /* radial clearance [m] */
    double coef;            /* mu R L^3 / c^3 [N s/m] */
    int full;               /* 2 pi film (else pi film) */
} conn_sfd_state;

struct rotor_conn {
    const rotor_conn_kind *kind;
    int index;              /* bearing or disk index of the model */
    int a, b;               /* x DOF of the two sides; b < 0: ground */
    double s[2];            /* offset subtracted from the relative displacement */
    union {
        conn_ball_state ball;
        conn_rub_state rub;
        conn_sfd_state sfd;
    } u;
};

/* ball bearings, rubbing disks, squeeze-film dampers */
#define ROTOR_MAX_CONNS (2 * ROTOR_MAX_BEARINGS + ROTOR_MAX_DISKS)

extern const rotor_conn_kind conn_kind_ball, conn_kind_rub, conn_kind_sfd;
extern const rotor_conn_kind *const rotor_conn_kinds[];

/* Every connection of sys for run (NULL: the static problem), in table
 * order.  Returns the count (<= max) or -1. */
int conn_collect_all(const rotor_system *sys, const rotor_run *run, double angle, rotor_conn *out,
                     int max);
/* z = x_a - s - x_b of connection c for state x. */
void conn_relative(const rotor_conn *c, const double *x, double z[2]);
/* x_a - x_b (no offset): relative velocities and perturbations. */
void conn_difference(const rotor_conn *c, const double *x, double d[2]);

/* Hertz ball bearing (docs/model.md s4): force F (on the outer race; the
 * inner gets -F) and its tangent dF/d(dx,dy) (row-major 2x2, may be NULL)
 * for the relative displacement (dx, dy) and cage angle (cos, sin), balls at
 * cage + 2 pi j / Nb with cj, sj = cos, sin of 2 pi j / Nb.  Returns the
 * number of balls in contact. */
void conn_ball_table(const rotor_bearing *b, double *cj, double *sj);
int conn_ball_force(const rotor_bearing *b, double dx, double dy, double cos_c, double sin_c,
                    const double *cj, const double *sj, double F[2], double J[4]);
/* Cage speed of bearing b as a multiple of the reference speed: s4 for a
 * bearing to ground, s12's two-race rule for an inter-shaft one. */
double conn_ball_cage_ratio(const rotor_model *m, const rotor_bearing *b);

/* Rub at a disk (docs/model.md s5, s12): force f on the disk for its
 * displacement (ex, ey) from the stator centre, tangent df/de; normal force
 * to *Fn (may be NULL).  mu is signed by the spin sense.  Returns 1 in
 * contact. */
int conn_rub_force(double delta, double k_o, double mu, double ex, double ey, double f[2],
                   double J[4], double *Fn);

/* Short-bearing squeeze film (docs/supports.md): the internal force F =
 * -(film force on the journal) for the journal's displacement z from the
 * housing centre and velocity zd relative to the housing; clearance c,
 * coef = mu R L^3 / c^3, full: 2 pi film (else pi film, found from zd at
 * each call).  Tangents dF/dz, dF/dzd (row-major, may be NULL).  Returns 1,
 * or -1 (F, J zero) when |z| >= c. */
int conn_sfd_force(double c, double coef, int full, const double z[2], const double zd[2],
                   double F[2], double Jz[4], double Jv[4]);
/* The lowest mid-land pressure of the short-bearing film [Pa, gauge
 * against the land edges] for z, zd, land length L, viscosity mu. */
double conn_sfd_min_pressure(double c, double L, double mu, const double z[2],
                             const double zd[2]);
/* Adds the squeeze-film dampers linearised at state x (the static
 * equilibrium or an operating point; zero velocity, docs/supports.md) to
 * K (dF/dz) and D (dF/dzd); either may be NULL. */
void conn_sfd_linearised(const rotor_system *sys, const double *x, double *K, double *D);
/* Bearing b's damper at state x: its eccentricity ratio and linearised
 * damping (2x2 row-major); -1 when the bearing has none. */
int conn_sfd_at(const rotor_system *sys, int b, const double *x, double *eps, double C[4]);
/* A test hook: one more connection kind walked after the table by
 * conn_collect_all (NULL, the default: none).  Not to be changed while
 * systems are being used. */
extern const rotor_conn_kind *rotor_conn_extra_kind;

/* ---- the assembled system (core/system.c) -------------------------------- */

/* A lumped mass that maneuver loads act on (disks, rings, casings). */
typedef struct rotor_lumped {
    int dof;           /* x DOF (y = dof + 1) */
    double m, z;       /* mass, axial position from the maneuver origin */
    int disk;          /* disk index or -1 for a ring or casing */
} rotor_lumped;

struct rotor_system {
    rotor_model model;
    rotor_layout layout;
    int n;                 /* DOF */
    int n_shaft;           /* shaft DOF (4 per node of every shaft) */
    double *z;             /* axial position of each shaft node, n_shaft / 4 */
    /* dense row-major n x n */
    double *M;             /* shafts + disks + rings */
    double *K;             /* shafts + linear bearings + ring supports */
    double *C;             /* Rayleigh (shaft DOF) + bearing/ring dampers */
    double *G;             /* sum over shafts of speed_ratio x gyroscopic: times the
                              reference speed it is the damping-like matrix */
    double *Kc;            /* sum over shafts of speed_ratio x beta_i K_s J, J the
                              rotation generator on each (x, y) and (theta_x,
                              theta_y) pair: the stiffness at reference speed W
                              is K - W Kc (internal damping, docs/model.md s3);
                              NULL when no shaft has internal damping */
    double *f_g;           /* gravity load vector */
    double *x_static;      /* static equilibrium */
    double tangent[ROTOR_MAX_BEARINGS][4];   /* ball bearing tangents at x_static */
    double static_load[ROTOR_MAX_BEARINGS][2];   /* bearing loads at x_static */
    double rest[ROTOR_MAX_DISKS][2];         /* disk rest positions */
    double stator[ROTOR_MAX_DISKS][2];       /* disk stator centres */
    double alpha, beta;
    int n_freq;
    double *freq;          /* natural frequencies [rad/s] */
    int n_lumped;
    rotor_lumped lumped[ROTOR_MAX_DISKS + ROTOR_MAX_BEARINGS + ROTOR_MAX_CASINGS];
    double weight;         /* magnitude of the gravity load [N] */
    double sfd_centre[ROTOR_MAX_BEARINGS][2];   /* damper centres, ring minus housing */
};

/* Frame load vectors of a maneuver: constant force f_a (length n), and the
 * added stiffness K_B and damping C_B (n x n, added to KB/CB). */
void system_maneuver_loads(const rotor_system *sys, const rotor_maneuver *mv, double speed,
                           double *f_a, double *KB, double *CB);

/* Linearised matrices of the run at speed: K_lin = K - speed Kc + K_B +
 * bearing tangents, D = C + speed G + C_B + the dampers' damping, the
 * bearings and dampers at operating point op (NULL: the static equilibrium
 * at rest).  Either matrix may be NULL. */
void system_linearised(const rotor_system *sys, const rotor_maneuver *mv, double speed,
                       const rotor_operating_point *op, double *K_lin, double *D);
/* system_linearised about the linearisation `at` asks for: at rest, or at
 * the operating point at speed (rotor_operating_point_at, solved here). */
rotor_status system_linearised_at(const rotor_system *sys, const rotor_maneuver *mv,
                                  double speed, rotor_linearise at, double *K_lin, double *D,
                                  rotor_error *err);

/* K -= speed Kc: the circulatory stiffness of the shafts' internal damping
 * at reference speed `speed` (nothing without it). */
void system_add_circulatory(const rotor_system *sys, double speed, double *K);

/* Adds the 2x2 coupling k between DOF pair a (x, y) and pair b (or ground
 * when b < 0) as a spring: +k on aa and bb, -k on ab and ba. */
void system_add_pair(double *A, int n, int a, int b, const double k[4]);

/* The force linear bearing b puts on the shaft at state (x, v) (v may be
 * NULL: at rest): -(k z + c dz/dt), z the inner race relative to the outer
 * race or ground. */
void system_linear_bearing_load(const rotor_system *sys, int b, const double *x, const double *v,
                                double F[2]);

/* Spin speed ratio of the shaft that disk d sits on. */
double system_disk_ratio(const rotor_system *sys, int d);

/* rotor_campbell_point about operating point op (NULL: the static
 * equilibrium at rest), solved by the caller. */
rotor_status campbell_point_about(const rotor_system *sys, double speed,
                                  const rotor_maneuver *mv, const rotor_operating_point *op,
                                  int max_modes, double max_zeta, rotor_campbell_mode *modes,
                                  double *vecs, int *n_modes, rotor_error *err);

/* ---- unbalance response (core/unbalance.c) --------------------------------- */

/* A frequency response point: the phasors of the output nodes (x, y) to
 * a unit force at run->input_dof at frequency run->excitation, the system
 * linearised at run->speed about op (NULL: the static equilibrium at rest;
 * the sweep solves a loaded one once for all its frequencies), one line,
 * r->phasors. */
rotor_status frequency_point(const rotor_system *sys, const rotor_run *run,
                             const rotor_operating_point *op, rotor_point_result *r,
                             rotor_error *err);
/* One speed of an unbalance-response sweep: the phasors of run's output
 * nodes for every excitation line (rotor_unbalance_ratios) into r (its
 * phasors allocated here, freed with the result), the system linearised
 * about op (NULL: the static equilibrium at rest). */
rotor_status unbalance_point(const rotor_system *sys, const rotor_run *run,
                             const rotor_operating_point *op, rotor_point_result *r,
                             rotor_error *err);

/* The phasors at output node `node` of run, on the line of spin ratio
 * `ratio` only: {x re, x im, y re, y im} [m]. */
rotor_status unbalance_phasor(const rotor_system *sys, const rotor_run *run, double ratio,
                              int node, double ph[4], rotor_error *err);
/* frequency_point's phasors at output node `node` only. */
rotor_status frequency_phasor(const rotor_system *sys, const rotor_run *run,
                              const rotor_operating_point *op, int node, double ph[4],
                              rotor_error *err);
/* One more value of an unbalance-response or frequency-response sweep (not
 * one of its values): output node `node`'s phasors on line `line` (0 for a
 * frequency response); what rotor_sweep_peaks refines a peak with. */
rotor_status sweep_phasor_at(const rotor_sweep *sw, double value, int line, int node,
                             double ph[4], rotor_error *err);

/* ---- Campbell sweeps (core/sweep.c) ---------------------------------------- */

/* The roots of a Campbell sweep's linearised system at one more speed (not
 * one of its values), with the sweep's maneuver, mode count and damping
 * bound: what rotor_campbell_track refines a crossing with. */
rotor_status sweep_campbell_at(const rotor_sweep *sw, double speed, rotor_campbell_mode *modes,
                               double *vecs, int *n_modes, rotor_error *err);
/* The same roots (Im > 0, unordered; *n_roots of them, at most DOF) in
 * the Cholesky coordinates y = L^T q of M = L L^T, whose system
 * [0 I; -L^-1 K L^-T, -L^-1 D L^-T] is formed and reduced with other
 * roundings: the difference from rotor_campbell_point's measures theirs
 * (core/campbell.c). */
rotor_status campbell_roots_cholesky(const rotor_system *sys, double speed,
                                     const rotor_maneuver *mv, rotor_linearise at,
                                     double _Complex *roots, int *n_roots, rotor_error *err);
/* campbell_roots_cholesky at one of the sweep's speeds (or another). */
rotor_status sweep_campbell_roots_at(const rotor_sweep *sw, double speed, double _Complex *roots,
                                     int *n_roots, rotor_error *err);
/* The sweep's configuration. */
const rotor_sweep_config *sweep_config(const rotor_sweep *sw);

/* ---- forcing (core/forcing.c) ---------------------------------------------- */

/* p/q with q <= qmax approximating x to rel relative (|x - p/q| <= rel |x|,
 * or |x| <= rel for x ~ 0); the smallest such q.  Returns 0 when none. */
int forcing_rational(double x, int qmax, double rel, long *p, long *q);

/* ---- Newton on the condensed connection system (core/newton.c) ------------ */

#define ROTOR_MAX_M (2 * ROTOR_MAX_CONNS)

/* The convergence rule (docs/model.md s9): a correction is converged when
 * max |dz| <= tol * max(scale, 1e-9 m), scale the largest |x| over the
 * translational DOF the connections touch. */
double newton_limit(double tol, const double *x, const rotor_conn *conns, int n_conn);
static inline int newton_converged(double dmax, double lim) { return dmax <= lim; }

/* The Newton matrix A = I + S J (J block-diagonal, 2x2 per connection),
 * factored over its active block (connections in contact): LU with
 * partial pivoting by columns (dgetrf's convention), na x na. */
typedef struct newton_matrix {
    int na;                         /* active unknowns */
    int act[ROTOR_MAX_M];           /* their indices in z */
    int size;                       /* the factored size: na, or 4 or 8 (the active block
                                       inside an identity, L and U kept apart) */
    double A[ROTOR_MAX_M * ROTOR_MAX_M];   /* L and U, column-major */
    double dinv[ROTOR_MAX_M];       /* 1 / U(k, k) */
    int piv[ROTOR_MAX_M];
} newton_matrix;

/* The condensed system of one step: m = 2 x n_conn unknowns. */
typedef struct newton_system {
    int m, n_conn;
    const rotor_conn *conns;
    const double *S;        /* m x m, row-major */
    const double *St;       /* the same by columns (S transposed), or NULL: the
                               step's products then go by rows (same results) */
    double *F, *J;          /* forces (2 per connection) of the last evaluation, tangents
                               dF/dz (4 per connection; a1 Jv included) */
    double a1;              /* dzd/dz within a step (Newmark gamma / (beta dt)) */
    const double *zd0;      /* zd = a1 z + zd0 (velocity kinds only) */
    int max_iter;
    int guarded;            /* some connection has a domain (kind->domain) */
    int bad_conn;           /* NEWTON_OUT_OF_DOMAIN: the connection outside */
    const double *F_pred;   /* forces for the predictor, NULL: F */
    int fixed_point;        /* 1: the fixed-point iteration first (no guarded kinds) */
    int fell_back;          /* set by newton_iterate: the fixed point handed over to Newton */
} newton_system;

typedef enum newton_outcome {
    NEWTON_CONVERGED = 0, NEWTON_NOT_CONVERGED, NEWTON_SINGULAR,
    NEWTON_OUT_OF_DOMAIN   /* no iterate inside a connection's domain was found */
} newton_outcome;

/* Forces (and tangents when asked) of every connection at z.  Returns the
 * number of guarded connections outside their domain (their F, J zero;
 * the first one in ns->bad_conn), 0 when ns->guarded is 0. */
int newton_eval(newton_system *ns, const double *z, int tangents);
/* Solves z - zl + S F(z) = 0 from the predictor zl - S Fp (Fp: ns->F_pred,
 * or F, the previous step's forces); leaves z and F at the solution (J at
 * it after a Newton step; after the fixed-point iteration F is the forces
 * of the last iterate but one, within the tolerance).  *iters, *dmax: the
 * iterations (force evaluations) taken and the last correction.  With
 * ns->guarded, z holds on entry a point inside every domain (the last
 * step's solution): an iterate outside is pulled back towards the last
 * good one (halving), an out-of-domain predictor replaced by it. */
newton_outcome newton_iterate(newton_system *ns, const double *zl, double *z, double lim,
                              int *iters, double *dmax);

/* Factors A = I + S J (S m x m row-major, J 4 per connection).  0, or -1
 * when singular. */
int newton_factor(const double *S, const double *J, int m, newton_matrix *nm);
/* g <- A^-1 g with the factors of newton_factor (and the J it was built from). */
void newton_solve(const double *S, const double *J, int m, const newton_matrix *nm, double *g);

/* ---- the auto steady-state protocol (core/steady.c, docs/model.md s9) -------- */

typedef struct steady_protocol steady_protocol;

typedef enum steady_action {
    STEADY_CONTINUE = 0,   /* the transient goes on */
    STEADY_JUMP,           /* save the run here, restart from the extrapolated state
                              (x_out, v_out) */
    STEADY_REVERT,         /* the extrapolation did not converge: back to the saved run
                              (and to its section; extrapolation is off from there) */
    STEADY_DONE            /* the transient has ended here: record from this section */
} steady_action;

/* For a run of sys (its first output node is the one tested), sections
 * every section_revs revolutions.  Allocates: free with steady_free (NULL:
 * out of memory). */
steady_protocol *steady_create(const rotor_system *sys, const rotor_run *run, long section_revs);
void steady_free(steady_protocol *s);
/* Every step (transient and record): the integrator before the step. */
void steady_observe(steady_protocol *s, const rotor_integrator *it);
/* At each section during the transient, the integrator at that section.
 * STEADY_JUMP: x_out, v_out (2n and n doubles) hold the state to restart
 * from. */
steady_action steady_transient(steady_protocol *s, const rotor_integrator *it, double *x_out,
                               double *v_out);
/* At each section of the record (the state there): 1 when the record may
 * end here (a periodic response seen max(8, 4q) times). */
int steady_record(steady_protocol *s, const double *x, const double *v);
/* Reduced rank extrapolation of a sequence whose steady part drifts with
 * m known phases (docs/model.md s9): the samples Y[0 .. STEADY_RRE_SAMPLES(m)
 * - 1] (N values each, the latest last) are a + sum_j Re(B_j e^{i psi_j
 * n}) plus decaying modes; out receives the steady part at the latest
 * sample.  Returns 0, or -1 when the fit is wild or poor (as the plain
 * extrapolation's rule).  1 <= m <= 4. */
#define STEADY_RRE_SAMPLES(m) (12 + 2 * (m))
int steady_rre_drift(const double *const *Y, int N, const double *psi, int m, double *out);
/* The period found (sections; 0: none), extrapolations taken. */
int steady_period(const steady_protocol *s);
int steady_jumps(const steady_protocol *s);

/* ---- small dense helpers (core/dense.c, row-major) --------------------------- */
double *dense_alloc(int rows, int cols);   /* zeroed; free() */
/* Inverts the n x n matrix A in place (LU).  Returns 0 or the LAPACK info. */
int dense_invert(double *A, int n);
void dense_matvec(const double *A, int rows, int cols, const double *x, double *y);
/* y += sign A x for the column-stored rows x cols matrix A, each y[i]
 * summed in column order (the step's kernel; core/integrator.c). */
void dense_axpy_columns(const double *A, int rows, int cols, const double *x, double sign,
                        double *y);

/* ---- the integrator's insides the response run reads (core/integrator.c) ---- */

/* Newmark switches from the dense step (explicit inverse) to the band
 * solver at this many DOF.  A test hook: not to be changed while runs are
 * going on. */
extern int rotor_newmark_banded_min_dof;

/* A copy of everything a step changes (state, forces, predictor history,
 * connection phases, step count): restoring it continues the run as if
 * nothing had happened since the save, bit for bit. */
typedef struct integrator_snapshot integrator_snapshot;
integrator_snapshot *integrator_snapshot_alloc(const rotor_integrator *it);   /* NULL: no memory */
void integrator_snapshot_free(integrator_snapshot *s);
void integrator_save(const rotor_integrator *it, integrator_snapshot *s);
void integrator_restore(rotor_integrator *it, const integrator_snapshot *s);

int integrator_conn_count(const rotor_integrator *it);
/* The connection forces of the current state (2 per connection, in
 * connection order): node a of connection c receives -F, node b +F. */
const double *integrator_conn_forces(const rotor_integrator *it);
const rotor_system *integrator_system(const rotor_integrator *it);
const rotor_conn *integrator_conn(const rotor_integrator *it, int c);

/* ---- response runs with an observer (core/response.c) ----------------------- */

/* Watches a response run: on_state is called after the reset with k = 0
 * and after every step with the index k of the state the step produced;
 * an error stops the run. */
typedef struct response_observer {
    rotor_status (*on_state)(void *ctx, rotor_integrator *it, long k, rotor_error *err);
    void *ctx;
} response_observer;

/* rotor_response_run with an observer (obs may be NULL: the same run). */
rotor_status response_run_observed(const rotor_system *sys, const rotor_run *run,
                                   const rotor_state *init, rotor_response *out,
                                   const volatile int *cancel, rotor_progress_fn progress,
                                   void *progress_ctx, const response_observer *obs,
                                   rotor_error *err);

/* ---- stability helpers (core/variational.c, core/lyapunov.c) ------------------ */

/* 1 (default): Lyapunov vectors are freed of the unresolved modes once per
 * revolution; 0 turns that off.  A test hook, like
 * rotor_newmark_banded_min_dof. */
extern int rotor_lyapunov_deflate;

/* Scaled coordinates (x, v / speed): s <- D s (to = 1) or D^-1 s (to = 0)
 * for k state vectors (2n x k). */
void variational_scale(int n, double speed, int k, double *S, int to);
/* The scaled max-norm of a state difference r (2n): max |r_x| / X +
 * max |r_v| / (speed X). */
double variational_residual(int n, const double *r, double speed, double X);

#endif
