/* core/rotor.h - the rotor engine's public interface.
 *
 * A finite-element model of one or more co-axial flexible shafts (Rayleigh
 * beam elements, each shaft at its own signed speed ratio) with rigid disks,
 * Hertzian ball bearings (to ground with an outer ring, or between two
 * shafts), linear bearings, unbalance, gravity, maneuver loads and
 * rotor-stator rub, integrated with Newmark-beta (docs/model.md).  No I/O,
 * no JSON, no threads of its own.
 *
 * Lifecycle: fill a rotor_model (rotor_model_preset() gives the presets),
 * rotor_system_create() assembles it and solves the static equilibrium and
 * the modal problem; the analyses (rotor_response_run, rotor_campbell_point,
 * ...) take the system read-only.  A rotor_system is immutable after
 * creation and may be shared between threads; every analysis call owns its
 * workspace.  A time run is driven through a rotor_integrator (create /
 * reset / step / free), which response runs, sweeps and the periodic-orbit
 * solver all use.
 *
 * Errors are values: functions return a rotor_status and fill a rotor_error.
 * Units are SI throughout (m, kg, s, N, rad, rad/s).
 */
#ifndef ROTOR_H
#define ROTOR_H

#include <stddef.h>

#define ROTOR_MAX_SHAFTS 8
#define ROTOR_MAX_ELEMENTS 256   /* over all shafts */
#define ROTOR_MAX_DISKS 16
#define ROTOR_MAX_BEARINGS 16
#define ROTOR_NAME_LEN 32
#define ROTOR_MAX_OUTPUT_NODES 16
#define ROTOR_MAX_BALLS 64
#define ROTOR_MAX_TABLE 32      /* speeds of a linear bearing's coefficient table */
#define ROTOR_MAX_CASINGS 8

typedef enum rotor_status {
    ROTOR_OK = 0,
    ROTOR_EINVAL,      /* the model or the run settings are not valid */
    ROTOR_ENOMEM,      /* an allocation failed */
    ROTOR_ESINGULAR,   /* a linear system or eigenproblem could not be solved */
    ROTOR_ENOCONV,     /* Newton did not converge within the iteration cap */
    ROTOR_EDIVERGED,   /* the state became non-finite or left the bound */
    ROTOR_ECANCELLED   /* the caller's cancel flag was raised */
} rotor_status;

/* The one error reporting path: a code, the function that failed, a
 * message, and for run failures where in the run it happened. */
typedef struct rotor_error {
    rotor_status code;
    char where[48];
    char msg[320];
    /* the model member the error is about as a dotted path of the model
     * document ("bearings.b3.node", "shafts.hp"), "" when none */
    char field[96];
    double t;          /* simulated time of the failure [s], 0 if none */
    double speed;      /* rotor speed of the failing run [rad/s] */
    char whirl[16];    /* "forward", "backward" or "" (divergence only) */
} rotor_error;

const char *rotor_status_name(rotor_status s);

/* ---- model ------------------------------------------------------------ */

typedef struct rotor_element {
    double L;          /* length [m] */
    double R;          /* outer radius [m] (at the element's first node, if conical) */
    double r;          /* inner radius [m], 0 for a solid shaft (ditto) */
    double E, rho;     /* this element's material; 0: the shaft's */
    int conical;       /* 1: the radii run linearly in z to R_end, r_end */
    double R_end, r_end;   /* the radii at the element's second node [m] (0 if not conical) */
} rotor_element;

/* A shaft: a chain of elements with nodes 1 .. n_elements + 1 along z from
 * z0, spinning at speed_ratio times the reference speed (negative: counter-
 * rotating).  Its elements are model.elements[first .. first + n - 1]. */
typedef enum rotor_beam {
    ROTOR_BEAM_RAYLEIGH = 0,     /* Euler-Bernoulli with rotary inertia (the paper's) */
    ROTOR_BEAM_TIMOSHENKO        /* and shear deformation */
} rotor_beam;

typedef struct rotor_shaft {
    char name[ROTOR_NAME_LEN];   /* "shaft" for the one-shaft form */
    double E, rho;               /* material [Pa], [kg/m^3] */
    rotor_beam beam;             /* element theory */
    double nu;                   /* Poisson's ratio (Timoshenko shear), default 0.3 */
    double z0;                   /* axial position of node 1 [m] */
    double speed_ratio;          /* omega_s = speed_ratio * reference speed, != 0 */
    double internal_damping;     /* beta_i [s] >= 0: the shaft material's viscous
                                    damping beta_i K_e, acting in the rotating frame
                                    (docs/model.md s3); 0: none */
    int first, n_elements;
} rotor_shaft;

typedef enum rotor_stator_mode {
    ROTOR_STATOR_REST = 0,   /* disk position at static equilibrium */
    ROTOR_STATOR_AXIS,       /* the bearing axis (0, 0) */
    ROTOR_STATOR_OFFSET      /* (stator_x, stator_y) */
} rotor_stator_mode;

typedef struct rotor_disk {
    char name[ROTOR_NAME_LEN];   /* "disk1" */
    int shaft;                   /* 0-based shaft index */
    int node;                    /* 1-based node of that shaft */
    double m, Id, Ip;            /* mass, diametral and polar inertia */
    double e, phase;             /* unbalance eccentricity [m], phase [rad] */
    int rub_on;                  /* rub flag of the run */
    double rub_delta, rub_k_o, rub_mu;
    rotor_stator_mode stator;
    double stator_x, stator_y;   /* for ROTOR_STATOR_OFFSET */
    /* the casing the stator is mounted on ("": the fixed stator); the
     * stator centre is then measured from the casing (docs/supports.md) */
    char stator_casing[ROTOR_NAME_LEN];
} rotor_disk;

typedef enum rotor_bearing_type { ROTOR_BEARING_BALL = 0, ROTOR_BEARING_LINEAR } rotor_bearing_type;

typedef enum rotor_cavitation {
    ROTOR_CAVITATION_PI = 0,   /* half film: pressure only where it is positive */
    ROTOR_CAVITATION_FULL      /* 2 pi film: no cavitation */
} rotor_cavitation;

/* How a linear bearing's table is read between its speeds (outside it:
 * the end values, either way). */
typedef enum rotor_table_interp {
    ROTOR_TABLE_LINEAR = 0,    /* piecewise linear */
    ROTOR_TABLE_PCHIP          /* monotone piecewise cubic (Fritsch-Carlson, the
                                  derivatives of scipy's PchipInterpolator) */
} rotor_table_interp;

typedef enum rotor_sfd_centre {
    ROTOR_SFD_CENTRE_REST = 0, /* the damper centred on the ring's static position */
    ROTOR_SFD_CENTRE_AXIS      /* on the housing's undeflected position */
} rotor_sfd_centre;

/* A squeeze-film damper (docs/supports.md): the outer ring of a ball
 * bearing to ground is the damper's journal, held in its housing (ground
 * or a casing) by the short-bearing film and a centring spring k in
 * parallel.  The ring's own k, c to ground stay as they are. */
typedef struct rotor_sfd {
    int on;                        /* 0: no damper (the other members unused) */
    double R, L, c;                /* journal radius, land length, radial clearance [m] */
    double mu;                     /* oil viscosity [Pa s] */
    rotor_cavitation cavitation;
    double k;                      /* centring spring ring - housing [N/m] */
    char housing[ROTOR_NAME_LEN];  /* "": ground, else a casing's name */
    rotor_sfd_centre centre;
    double p_cav;                  /* suction below the land-edge pressure at which the
                                      film cavitates [Pa], for the cavitated-time
                                      statistic only */
} rotor_sfd;

/* A bearing to ground sits at (shaft, node); a ball bearing to ground has
 * an outer ring (a mass on a spring and damper to ground).  An
 * inter-shaft bearing (outer_shaft >= 0) joins its inner race at (shaft,
 * node) to its outer race at (outer_shaft, outer_node), without ring. */
typedef struct rotor_bearing {
    char name[ROTOR_NAME_LEN];   /* "bearing1" */
    rotor_bearing_type type;
    int shaft, node;             /* inner race */
    int outer_shaft, outer_node; /* outer race of an inter-shaft bearing; -1: ground */
    /* ball: Hertz contacts inner race <-> outer race */
    int Nb;
    double Kb, delta0, r_i, R_o;
    double ring_m, ring_k, ring_c;   /* outer ring of a bearing to ground */
    /* linear: on the relative motion (inner - outer, or node - ground) */
    double kxx, kxy, kyx, kyy, cxx, cxy, cyx, cyy;
    /* linear, over speed (n_table > 0): the coefficients at table_speed[i]
     * [rad/s, ascending] in the order kxx kxy kyx kyy cxx cxy cyx cyy; the
     * eight above are then the table at the run's speed
     * (rotor_model_at_speed), interpolated by table_interp, constant
     * outside */
    int n_table;
    rotor_table_interp table_interp;
    int table_shaft;                 /* whose speed table_speed is: 0 the reference
                                        speed, s + 1 shaft s's (|ratio| x reference) */
    double table_speed[ROTOR_MAX_TABLE];
    double table[8][ROTOR_MAX_TABLE];
    rotor_sfd sfd;                   /* a squeeze-film damper under the ring (ball, to ground) */
} rotor_bearing;

/* A casing body (docs/supports.md): a lumped mass on springs and dampers
 * to ground in x and y, which disk stators and squeeze-film housings may
 * be mounted on.  Gravity and maneuver loads act on it as on every lumped
 * mass (docs/model.md s7); z is its axial position (the maneuver arm). */
typedef struct rotor_casing {
    char name[ROTOR_NAME_LEN];
    double m;                        /* [kg] */
    double kx, ky;                   /* to ground [N/m] */
    double cx, cy;                   /* to ground [N s/m] */
    double z;                        /* axial position [m] */
} rotor_casing;

typedef enum rotor_damping_mode { ROTOR_DAMPING_ZETA = 0, ROTOR_DAMPING_ALPHA_BETA } rotor_damping_mode;

typedef struct rotor_model {
    int n_shafts;
    rotor_shaft shafts[ROTOR_MAX_SHAFTS];
    int n_elements;                              /* over all shafts */
    rotor_element elements[ROTOR_MAX_ELEMENTS];
    int n_disks;
    rotor_disk disks[ROTOR_MAX_DISKS];
    int n_bearings;
    rotor_bearing bearings[ROTOR_MAX_BEARINGS];
    rotor_damping_mode damping;
    double zeta1, zeta2;                         /* for ROTOR_DAMPING_ZETA */
    double alpha, beta;                          /* for ROTOR_DAMPING_ALPHA_BETA */
    double g;                                    /* gravity [m/s^2] */
    int shaft_gravity;                           /* consistent load on the shafts */
    int n_casings;
    rotor_casing casings[ROTOR_MAX_CASINGS];
} rotor_model;

/* The presets (docs/model.md s11-s12): "paper" (one shaft, the default),
 * "friswell-coaxial", "twin-spool".  NULL-terminated list of names. */
extern const char *const rotor_preset_names[];
/* Fills m with preset name (rub flags off).  ROTOR_EINVAL for an unknown
 * name. */
rotor_status rotor_model_preset(const char *name, rotor_model *m);
/* The paper's rotor (docs/model.md s1, Table 1) with rub flags off. */
void rotor_model_paper(rotor_model *m);
/* An empty model (no shafts) with the default damping and g. */
void rotor_model_empty(rotor_model *m);

/* Appends a shaft of n elements (copied from els) and returns its index,
 * or -1 when the model is full. */
int rotor_model_add_shaft(rotor_model *m, const char *name, double E, double rho, double z0,
                          double speed_ratio, const rotor_element *els, int n);
/* Index of the shaft / disk / bearing called name, -1 if none. */
int rotor_model_shaft(const rotor_model *m, const char *name);
int rotor_model_disk(const rotor_model *m, const char *name);
int rotor_model_bearing(const rotor_model *m, const char *name);
int rotor_model_casing(const rotor_model *m, const char *name);
/* Number of nodes of shaft s. */
int rotor_model_shaft_nodes(const rotor_model *m, int s);
/* Axial position of node (1-based) of shaft s [m]. */
double rotor_model_node_z(const rotor_model *m, int s, int node);

/* Checks ranges and references (nodes exist, positive lengths, every shaft
 * supported, ...).  err->field names the offending member. */
rotor_status rotor_model_check(const rotor_model *m, rotor_error *err);

/* Sets every tabulated linear bearing's coefficients to its table at speed
 * (by its table_interp between the table's speeds, the end values outside).
 * Returns the number of tabulated bearings (0: m unchanged). */
int rotor_model_at_speed(rotor_model *m, double speed);

/* The undamped model of a critical speed map at support stiffness k
 * [N/m] (docs/model.md s10): every bearing b with bit b of swept set
 * becomes an isotropic linear spring k between the same two bodies (no
 * ring, no damper, no table), and the model loses its damping: the
 * Rayleigh terms, the shafts' internal damping, every linear bearing's and
 * casing's damping, the ball bearings' ring damping.  ROTOR_EINVAL when k is not positive and finite,
 * when swept names no bearing of m, or when a bearing left as it is has a
 * squeeze-film damper (a film is damping only). */
rotor_status rotor_model_support(rotor_model *m, double k, unsigned swept, rotor_error *err);
/* A linear bearing's coefficient c in the table's order (0..7: kxx kxy kyx
 * kyy cxx cxy cyx cyy). */
double *rotor_bearing_coefficient(rotor_bearing *b, int c);

/* ---- the DOF layout: the one owner of where each DOF lives ------------ *
 * DOF of all shafts first (shaft after shaft, 4 per node: x, y, theta_x,
 * theta_y), then one (x, y) pair per outer ring in bearing order
 * (docs/model.md s1, s12), then one (x, y) pair per casing in casing order
 * (docs/supports.md).  api/ and the result builder ask these functions;
 * nothing else derives an index. */

typedef struct rotor_layout {
    int n;                                 /* all DOF */
    int n_shaft_dof;                       /* 4 x all shaft nodes */
    int n_shafts;
    int node0[ROTOR_MAX_SHAFTS];           /* x DOF of node 1 of each shaft */
    int nodes[ROTOR_MAX_SHAFTS];           /* nodes of each shaft */
    int ring[ROTOR_MAX_BEARINGS];          /* x DOF of each bearing's outer ring, -1 */
    int n_casings;
    int casing[ROTOR_MAX_CASINGS];         /* x DOF of each casing */
} rotor_layout;

typedef enum rotor_dof_kind { ROTOR_DOF_NODE = 0, ROTOR_DOF_RING, ROTOR_DOF_CASING } rotor_dof_kind;

/* What global DOF i is. */
typedef struct rotor_dof_info {
    rotor_dof_kind kind;
    int shaft, node;     /* ROTOR_DOF_NODE: 0-based shaft, 1-based node */
    int bearing;         /* ROTOR_DOF_RING: the bearing */
    int component;       /* 0 x, 1 y, 2 theta_x, 3 theta_y */
    int casing;          /* ROTOR_DOF_CASING: the casing, else -1 */
} rotor_dof_info;

void rotor_layout_of(const rotor_model *m, rotor_layout *l);
/* x DOF of node (1-based) of shaft s, or -1. */
int rotor_layout_node(const rotor_layout *l, int s, int node);
/* x DOF of bearing b's outer ring, or -1 (no ring). */
int rotor_layout_ring(const rotor_layout *l, int b);
/* x DOF of casing c, or -1. */
int rotor_layout_casing(const rotor_layout *l, int c);
/* 1 if DOF i is a translation (x or y). */
int rotor_layout_translational(const rotor_layout *l, int i);
/* Fills info for DOF i (0 <= i < n); returns -1 when out of range. */
int rotor_layout_describe(const rotor_layout *l, int i, rotor_dof_info *info);

/* ---- the assembled system --------------------------------------------- */

typedef struct rotor_system rotor_system;

/* Assembles M, K, C, G; solves the static equilibrium (docs/model.md s6)
 * and the linearised modal problem for Rayleigh damping (s3).  Allocates:
 * free with rotor_system_free(). */
rotor_status rotor_system_create(const rotor_model *m, rotor_system **out, rotor_error *err);
void rotor_system_free(rotor_system *sys);

int rotor_system_dof(const rotor_system *sys);
const rotor_model *rotor_system_model(const rotor_system *sys);
const rotor_layout *rotor_system_layout(const rotor_system *sys);
/* Natural frequencies [rad/s] of the isotropised system, ascending, x/y
 * twins once (docs/model.md s3).  Returns the count; *freqs stays owned by
 * sys. */
int rotor_system_natural_frequencies(const rotor_system *sys, const double **freqs);
void rotor_system_rayleigh(const rotor_system *sys, double *alpha, double *beta);
/* Static equilibrium state (length dof); owned by sys. */
const double *rotor_system_static(const rotor_system *sys);
/* The load of bearing b at the static equilibrium: the force it puts on the
 * shaft at its inner race, x and y [N] (they carry the weight: their y sum
 * is the weight of the shafts and disks under gravity g). */
void rotor_system_bearing_static_load(const rotor_system *sys, int b, double F[2]);
/* Global DOF index of x of node (1-based) of shaft s / of the outer ring of
 * bearing b (-1 if the bearing has no ring). */
int rotor_dof_node(const rotor_system *sys, int s, int node);
int rotor_dof_ring(const rotor_system *sys, int bearing);
/* Global DOF index of x of casing c (-1 if none). */
int rotor_dof_casing(const rotor_system *sys, int casing);
/* Bearing tangent stiffness at the static equilibrium (2x2 row-major,
 * on the relative displacement inner - outer). */
void rotor_system_bearing_tangent(const rotor_system *sys, int bearing, double k[4]);
/* Rest position (static equilibrium) of disk d: x, y. */
void rotor_system_disk_rest(const rotor_system *sys, int d, double *x, double *y);
/* Stator centre of disk d's rub (docs/model.md s5): x, y; measured from
 * its casing's position when the stator is on a casing. */
void rotor_system_stator(const rotor_system *sys, int d, double s[2]);
/* Squeeze-film damper of bearing b at the static equilibrium
 * (docs/supports.md): the eccentricity ratio and the linearised damping
 * (2x2 row-major, N s/m; the displacement tangent is zero at rest).
 * Returns -1 when the bearing has no damper. */
int rotor_system_sfd_static(const rotor_system *sys, int b, double *eps, double C[4]);


/* ---- maneuver (docs/model.md s7) ------------------------------------------ */

typedef enum rotor_attitude {
    ROTOR_ATTITUDE_NONE = 0, ROTOR_ATTITUDE_PITCH, ROTOR_ATTITUDE_YAW,
    ROTOR_ATTITUDE_ROLL, ROTOR_ATTITUDE_CUSTOM
} rotor_attitude;

typedef struct rotor_maneuver {
    rotor_attitude attitude;
    double G;          /* maneuver load intensity */
    double v;          /* flight speed [m/s] */
    int sense;         /* +1 pull-up / positive rate, -1 the other way */
    double omega[3], alpha[3], accel[3];   /* custom frame motion */
} rotor_maneuver;

/* The frame motion (omega, alpha, a) an attitude stands for, with g. */
void rotor_maneuver_frame(const rotor_maneuver *mv, double g, double omega[3], double alpha[3],
                          double accel[3]);

/* ---- the operating point of the linear analyses (docs/model.md s6) -------- */

/* What the linear analyses (Campbell diagrams, the unbalance and the
 * frequency response) linearise the ball bearings and the dampers about:
 * the static equilibrium at rest (the default: gravity alone, not
 * spinning), or the operating point at each speed (the rotor under
 * gravity, the maneuver's steady loads and disk moments at that speed and
 * the circulatory stiffness of its shafts' internal damping). */
typedef enum rotor_linearise {
    ROTOR_LINEARISE_REST = 0,
    ROTOR_LINEARISE_LOADED
} rotor_linearise;

/* Per bearing of the model; the slots past them are zero. */
typedef struct rotor_operating_point {
    double *x;                               /* the state (dof), the caller's array */
    double load[ROTOR_MAX_BEARINGS][2];      /* each bearing's force on the shaft at its
                                                inner race [N] */
    double tangent[ROTOR_MAX_BEARINGS][4];   /* the ball bearings' tangents (others 0) */
    int sfd[ROTOR_MAX_BEARINGS];             /* 1: the bearing has a damper, then */
    double sfd_eps[ROTOR_MAX_BEARINGS];      /* its eccentricity ratio and */
    double sfd_C[ROTOR_MAX_BEARINGS][4];     /* its linearised damping [N s/m] */
} rotor_operating_point;

/* The operating point at reference speed `speed` under maneuver mv (NULL:
 * none): (K - speed Kc + K_B) x + f_b(x) = f_g + f_a(speed), solved as the
 * static equilibrium is (docs/model.md s6, balls at their t = 0 angles, no
 * rub).  op->x must hold dof values.  A ring at or beyond its damper's
 * clearance fails (ROTOR_EINVAL, naming the damper). */
rotor_status rotor_operating_point_at(const rotor_system *sys, const rotor_maneuver *mv,
                                      double speed, rotor_operating_point *op, rotor_error *err);
/* The static equilibrium at rest as an operating point (op->x holds dof). */
void rotor_system_rest_point(const rotor_system *sys, rotor_operating_point *op);

/* ---- time response (docs/model.md s9-10) ------------------------------------ */

/* How a time run decides where its transient ends (docs/model.md s9). */
typedef enum rotor_transient {
    ROTOR_TRANSIENT_FIXED = 0,   /* transient_revs, then record_revs (the default) */
    ROTOR_TRANSIENT_AUTO         /* when the section repeats, at most transient_revs;
                                    sweeps may end a periodic record early */
} rotor_transient;

typedef struct rotor_solver {
    int steps_per_rev;      /* 16..4096, default 256 */
    rotor_transient transient;   /* default ROTOR_TRANSIENT_FIXED */
    int transient_revs;     /* default 300 (the cap of ROTOR_TRANSIENT_AUTO) */
    int record_revs;        /* default 128 */
    double beta, gamma;     /* Newmark, default 1/4, 1/2 */
    double tol;             /* Newton relative tolerance, default 1e-10 */
    int max_iter;           /* default 50 */
    double bound;           /* divergence bound [m], default 1e-2 */
} rotor_solver;

void rotor_solver_defaults(rotor_solver *s);

typedef struct rotor_run {
    double speed;                 /* reference speed, rad/s, > 0 */
    rotor_maneuver maneuver;
    rotor_solver solver;
    int unbalance;                /* 1: apply disk unbalance (default) */
    int linear_bearings;          /* 1: ball bearings replaced by their static
                                     tangent (a linear floor for benchmarks) */
    /* Recorded channels: global DOF indices of x (y is dof+1) per output
     * node; the first n_out are recorded at full rate over record_revs. */
    int n_out;
    int out_dof[ROTOR_MAX_OUTPUT_NODES];
    /* 1: the caller reads only the section and the output's peak-to-peak
     * (bifurcations, regime maps): ROTOR_TRANSIENT_AUTO may then end the
     * record of a periodic response early */
    int section_only;
    /* a frequency response point (ROTOR_ANALYSIS_FREQUENCY_RESPONSE): a unit
     * harmonic force at DOF input_dof, at excitation frequency [rad/s] */
    double excitation;
    int input_dof;
    /* what the linear analyses linearise about (ROTOR_LINEARISE_REST: the
     * static equilibrium, the default); the time runs ignore it */
    rotor_linearise linearise;
} rotor_run;

/* A run at speed with the defaults: no maneuver, unbalance on, solver
 * defaults, output disk 1 when the model has one (else node 1). */
void rotor_run_defaults(const rotor_system *sys, double speed, rotor_run *run);

/* Initial state for continuation; NULL state means the static equilibrium. */
typedef struct rotor_state {
    double *x, *v;      /* length dof, owned by whoever allocated them */
    double angle;       /* reference shaft angle at t = 0 [rad]: shaft s
                           stands at speed_ratio_s (angle + speed t), and
                           the cages with it */
} rotor_state;

typedef struct rotor_rub_stats {
    int active;                /* rub switched on at this disk */
    double contact_fraction;   /* recorded steps with r > delta / all */
    double max_normal_force;   /* [N] over the recorded steps */
} rotor_rub_stats;

/* A bearing's load over the record (docs/model.md s10): the force the
 * bearing puts on the shaft at its inner race [N] (ball: the Hertz
 * contacts; linear: -(k z + c dz/dt) on the relative motion). */
typedef struct rotor_bearing_stats {
    int active;                /* the run recorded it */
    double mean[2];            /* x, y: mean over the recorded steps */
    double max;                /* the largest magnitude over them */
} rotor_bearing_stats;

/* A squeeze-film damper over the record (docs/supports.md). */
typedef struct rotor_sfd_stats {
    int active;                /* the bearing has a damper */
    double *eps;               /* eccentricity ratio at each recorded step (n_samples) */
    double eps_max, eps_mean;  /* over the record */
    double cavitated_fraction; /* recorded steps whose film pressure falls below
                                  -p_cav somewhere / all */
} rotor_sfd_stats;

/* What a run records.  Allocated by rotor_response_run, freed with
 * rotor_response_free. */
typedef struct rotor_response {
    int dof;
    int n_out;
    int n_samples;             /* record_revs * steps_per_rev */
    double dt;
    double t0;                 /* time of the first recorded sample */
    double *x[ROTOR_MAX_OUTPUT_NODES], *y[ROTOR_MAX_OUTPUT_NODES];   /* n_samples each */
    int n_poincare;            /* record_revs */
    double *poincare;          /* n_poincare * dof, row per reference revolution */
    rotor_rub_stats rub[ROTOR_MAX_DISKS];
    long steps;                /* time steps taken */
    long newton_iterations;    /* total Newton iterations */
    double *x_end, *v_end;     /* final state, length dof */
    double angle_end;          /* reference angle of the final state */
    rotor_sfd_stats sfd[ROTOR_MAX_BEARINGS];
    rotor_bearing_stats bearing[ROTOR_MAX_BEARINGS];   /* not in section-only runs */
    /* where the record began and how long it is (the fixed protocol:
     * transient_revs and record_revs), the period the auto protocol found
     * (section periods; 0: none, or the fixed protocol) and its
     * extrapolations */
    long transient_revs_run, record_revs_run;
    int steady_period, steady_jumps;
} rotor_response;

typedef void (*rotor_progress_fn)(void *ctx, double fraction);

/* Runs one time response.  cancel (may be NULL) is polled every few
 * thousand steps with an atomic load (another thread may set it with an
 * atomic store); progress (may be NULL) is called with 0..1. */
rotor_status rotor_response_run(const rotor_system *sys, const rotor_run *run,
                                const rotor_state *init, rotor_response *out,
                                const volatile int *cancel, rotor_progress_fn progress,
                                void *progress_ctx, rotor_error *err);
void rotor_response_free(rotor_response *r);

/* ---- the integrator: one Newmark step at a time --------------------------- *
 * create builds everything a run needs (effective stiffness factored once,
 * the condensed Newton system, the nonlinear connections); reset sets the
 * state at step 0; step advances one step and allocates nothing.  Not
 * thread-safe: one integrator per thread. */

typedef struct rotor_integrator rotor_integrator;

/* Allocates *out (free with rotor_integrator_free).  The state is the
 * static equilibrium at rest until rotor_integrator_reset. */
rotor_status rotor_integrator_create(const rotor_system *sys, const rotor_run *run,
                                     rotor_integrator **out, rotor_error *err);
/* State at step 0 (t = 0): x, v of length dof (NULL: the static
 * equilibrium at rest) and the reference angle; the acceleration follows
 * from the equation of motion at t = 0. */
rotor_status rotor_integrator_reset(rotor_integrator *it, const double *x, const double *v,
                                    double angle, rotor_error *err);
/* Advances one step; on divergence or a Newton failure err says when and
 * why and the state is the last good one. */
rotor_status rotor_integrator_step(rotor_integrator *it, rotor_error *err);
/* The current state (length dof each), owned by it. */
const double *rotor_integrator_x(const rotor_integrator *it);
const double *rotor_integrator_v(const rotor_integrator *it);
const double *rotor_integrator_a(const rotor_integrator *it);
long rotor_integrator_steps(const rotor_integrator *it);      /* steps since reset */
double rotor_integrator_dt(const rotor_integrator *it);
long rotor_integrator_newton_iterations(const rotor_integrator *it);
/* Reference angle of the current state (angle at reset + speed t). */
double rotor_integrator_angle(const rotor_integrator *it);
/* Applies the tangent map of the last step (docs/model.md s13) to k
 * perturbations of the state before it, in place: V is 3n x k, column j =
 * (dx, dv, da) of perturbation j; afterwards the perturbations of the
 * state after the step.  The tangent is the exact one at the converged
 * nonlinear forces.  Allocates nothing. */
rotor_status rotor_integrator_tangent(rotor_integrator *it, int k, double *V, rotor_error *err);
/* Completes k perturbations (dx, dv) of the current state with the da the
 * linearised equation of motion gives: V as above, da rows overwritten. */
rotor_status rotor_integrator_lift(rotor_integrator *it, int k, double *V, rotor_error *err);
/* Frees *it and sets it to NULL; NULL and *NULL are no-ops. */
void rotor_integrator_free(rotor_integrator **it);

/* ---- frequency-domain linear response --------------------------------- */

/* Steady-state unbalance response of the linearised system (bearings at
 * their static tangent, or with `at` ROTOR_LINEARISE_LOADED at the
 * operating point at speed; no rub; with mv not NULL the maneuver's
 * moving-frame terms, as the Campbell diagram has them) to the unbalance of the disks
 * on shafts spinning at ratio `ratio` (the other shafts' unbalance is left
 * out; every shaft's gyroscopics at its own speed):
 * (K - w^2 M + i w D(W)) X = F, w = ratio W.  X_re, X_im of length dof. */
rotor_status rotor_unbalance_response(const rotor_system *sys, const rotor_maneuver *mv,
                                      rotor_linearise at, double speed, double ratio,
                                      double *X_re, double *X_im, rotor_error *err);

#endif
