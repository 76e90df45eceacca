/* core/analysis.h - what is read off rotor runs: spectra, Poincare regimes,
 * Campbell diagrams, and sweeps split into independent tasks.
 *
 * Thread safety: rotor_spectrum() may run concurrently (FFTW plans are made
 * once per size under a mutex, only fftw_execute runs in parallel);
 * rotor_regime_classify() and rotor_campbell_point() are pure; distinct
 * tasks of one rotor_sweep may run on distinct threads at once, except for a
 * sequential (continuation) sweep whose tasks must run in order.
 */
#ifndef ROTOR_ANALYSIS_H
#define ROTOR_ANALYSIS_H

#include "core/rotor.h"

/* ---- spectrum (docs/model.md s10) ------------------------------------------ */

#define ROTOR_MAX_PEAKS 10

typedef struct rotor_peak {
    double order, freq_hz, amp;
} rotor_peak;

typedef struct rotor_spectrum {
    int n_bins;          /* N/2 + 1 */
    double df_hz;        /* bin spacing */
    double f_rot_hz;     /* speed / 2 pi */
    double *amp;         /* n_bins single-sided amplitudes [m] */
    int n_peaks;
    rotor_peak peaks[ROTOR_MAX_PEAKS];
} rotor_spectrum;

/* Spectrum of n samples at step dt of a run at speed [rad/s]: mean removed,
 * periodic Hann window, A_k = 2|X_k| / sum(w).  Allocates amp: free with
 * rotor_spectrum_free. */
rotor_status rotor_spectrum_compute(const double *signal, int n, double dt, double speed,
                                    rotor_spectrum *out, rotor_error *err);
void rotor_spectrum_free(rotor_spectrum *s);
/* Releases the cached FFTW plans (at program exit). */
void rotor_spectrum_cleanup(void);
/* The order of bin k for bins bin_order apart: k / R when the record is a
 * whole number R of revolutions (bin_order = 1/R up to rounding), so that
 * whole orders print as whole numbers; k bin_order otherwise. */
double rotor_spectrum_bin_order(double bin_order, int k);

/* ---- forcing (docs/model.md s12) ------------------------------------------- */

#define ROTOR_MAX_FORCING (ROTOR_MAX_SHAFTS + ROTOR_MAX_BEARINGS)

typedef enum rotor_forcing_kind {
    ROTOR_FORCING_UNBALANCE = 0,   /* the unbalance of a shaft's disks, order |r_s| */
    ROTOR_FORCING_BALL_PASS        /* a ball bearing's ball-pass order N_b omega_c / speed */
} rotor_forcing_kind;

typedef struct rotor_forcing_order {
    double order;                  /* frequency / reference speed */
    rotor_forcing_kind kind;
    int index;                     /* shaft or bearing */
    int rational;                  /* order = p / q, q <= 1024, to 1e-9 relative */
    long p, q;
} rotor_forcing_order;

typedef struct rotor_forcing {
    int n;
    rotor_forcing_order f[ROTOR_MAX_FORCING];
    int periodic;                  /* every order rational */
    long period_revs;              /* T = lcm(q) reference revolutions (0: not periodic) */
    int section_periodic;          /* the unbalance orders alone are rational */
    long section_revs;             /* lcm of their q: the Poincare period of regime
                                      labels (1 when there is no unbalance) */
    int n_ratio;                   /* distinct |r_s| other than 1, for peak labels */
    double ratio[ROTOR_MAX_SHAFTS];
    int ratio_shaft[ROTOR_MAX_SHAFTS];
} rotor_forcing;

/* The forcing of run on sys. */
void rotor_forcing_of(const rotor_system *sys, const rotor_run *run, rotor_forcing *out);
/* The same from the model alone (no system needed: a request's cost). */
void rotor_forcing_of_model(const rotor_model *m, const rotor_run *run, rotor_forcing *out);
/* "unbalance lp", "bpf bearing1" into buf; returns buf. */
const char *rotor_forcing_source(const rotor_system *sys, const rotor_forcing_order *f,
                                 char *buf, size_t n);
/* The label of a spectrum peak at order within tol of a combination
 * m + sum n_s |r_s| (|m| <= 3, sum |n_s| <= 3) or of a ball-pass order
 * ("2", "r_hp", "1 + r_hp", "bpf bearing1"): the match with the smallest
 * sum of |coefficients| wins, ties to the smaller |m|.  Returns 1 when
 * labelled. */
int rotor_forcing_label(const rotor_system *sys, const rotor_forcing *fo, double order,
                        double tol, char *buf, size_t n);

/* ---- Poincare regimes -------------------------------------------------- */

typedef enum rotor_regime {
    ROTOR_REGIME_PERIOD_1 = 0, ROTOR_REGIME_PERIOD_N, ROTOR_REGIME_QUASI_PERIODIC,
    ROTOR_REGIME_CHAOTIC, ROTOR_REGIME_UNRESOLVED,
    /* the forcing itself is quasi-periodic (incommensurate shaft speeds):
     * a section cannot close, the response is at least a torus (s12) */
    ROTOR_REGIME_QUASI_PERIODIC_FORCED
} rotor_regime;

const char *rotor_regime_name(rotor_regime r);   /* "period-1", "period-n", ... */

/* Number of distinct values (docs/model.md s10): sort, 1 + gaps > tol. */
int rotor_distinct_count(const double *p, int n, double tol);

/* Classifies the once-per-revolution samples p[0..n-1] of one DOF whose
 * peak-to-peak over the whole record is p2p.  *period is n for period-n,
 * 1 for period-1, 0 otherwise.  The rule is documented in docs/model.md. */
rotor_regime rotor_regime_classify(const double *p, int n, double p2p, int *period);

/* ---- Campbell diagram --------------------------------------------------- */

typedef struct rotor_campbell_mode {
    double freq;        /* damped natural frequency Im(lambda) [rad/s] */
    double zeta;        /* damping ratio -Re(lambda)/|lambda| */
    double whirl;       /* sum Im(X conj(Y)) normalised to [-1, 1]; > 0 forward */
} rotor_campbell_mode;

/* A stability threshold's ends (rotor_campbell_track): |zeta| at or under
 * ROTOR_THRESHOLD_ZETA_FLOOR is no sign; above it a zeta within
 * ROTOR_THRESHOLD_ROUNDING times its measured rounding is none either,
 * and, where no measurement is left in the budget, one under
 * ROTOR_THRESHOLD_UNMEASURED. */
#define ROTOR_THRESHOLD_ZETA_FLOOR 1e-9
#define ROTOR_THRESHOLD_ROUNDING 10.0
#define ROTOR_THRESHOLD_UNMEASURED 1e-5

/* The damping ratio above which a Campbell root is dropped by default
 * (docs/model.md s10: the beta K term overdamps the high shaft modes). */
#define ROTOR_CAMPBELL_MAX_ZETA 0.5

/* Damped modes of the linearised spinning system at speed (state-space
 * eigenproblem, bearings at the static tangent, or with `at`
 * ROTOR_LINEARISE_LOADED at the operating point at speed; docs/model.md
 * s10), ascending
 * in frequency, modes with zeta > max_zeta dropped.  Up to max_modes are
 * written to modes; *n_modes their count.  Eigenvectors (translational x, y
 * part, complex, interleaved re/im, length 2*dof each) go to vecs when not
 * NULL, for mode tracking across speeds. */
rotor_status rotor_campbell_point(const rotor_system *sys, double speed,
                                  const rotor_maneuver *mv, rotor_linearise at, int max_modes,
                                  double max_zeta,
                                  rotor_campbell_mode *modes, double *vecs, int *n_modes,
                                  rotor_error *err);

/* ---- linear unbalance response ---------------------------------------- */

/* The distinct spin ratios (shaft speed / reference speed) of the shafts
 * that carry an unbalanced disk (m e > 0), in shaft order: the excitation
 * lines of the unbalance response.  Returns their count (0: no unbalance). */
int rotor_unbalance_ratios(const rotor_model *m, double ratios[ROTOR_MAX_SHAFTS]);

/* ---- sweeps as tasks ----------------------------------------------------- */

typedef enum rotor_analysis {
    ROTOR_ANALYSIS_RESPONSE = 0, ROTOR_ANALYSIS_BIFURCATION, ROTOR_ANALYSIS_WATERFALL,
    ROTOR_ANALYSIS_CAMPBELL, ROTOR_ANALYSIS_REGIME_MAP,
    ROTOR_ANALYSIS_PERIODIC,       /* one periodic orbit (core/periodic.c) */
    ROTOR_ANALYSIS_CONTINUATION,   /* a branch of them (core/continuation.c) */
    ROTOR_ANALYSIS_UNBALANCE,      /* the linear unbalance response over speed
                                      (rotor_unbalance_point) */
    ROTOR_ANALYSIS_CRITICAL_MAP,   /* critical speeds over a support stiffness:
                                      each point a Campbell diagram over
                                      cfg.speeds, its forward 1x crossings */
    ROTOR_ANALYSIS_FREQUENCY_RESPONSE   /* receptances at the run speed over the
                                           excitation frequency (frequency_point) */
} rotor_analysis;

/* One point of a sweep: the whole case it runs. */
typedef struct rotor_point {
    rotor_model model;
    rotor_run run;
} rotor_point;

/* Sets point p (a copy of the base) to sweep value v.  Must be pure and
 * thread-safe; returns ROTOR_OK or fills err. */
typedef rotor_status (*rotor_point_apply_fn)(void *ctx, double v, rotor_point *p,
                                             rotor_error *err);

typedef struct rotor_point_result {
    rotor_status status;          /* ROTOR_OK or the point's failure */
    rotor_error error;
    /* bifurcation */
    int n_poincare;
    double *poincare;             /* the kept DOF's Poincare values */
    rotor_regime regime;
    int period;
    double p2p;
    long section_revs;            /* the section's period in reference revolutions */
    double contact_fraction;      /* the largest over the rubbing disks (0: none) */
    double max_normal_force;      /* [N], the largest over them */
    int forcing_periodic;         /* the unbalance forcing is periodic (else the label
                                     is chaotic or quasi-periodic-forced) */
    /* waterfall */
    int n_bins;                   /* bins kept (up to max_order) */
    double *amp;                  /* kept DOF's spectrum amplitudes */
    double bin_order;             /* order spacing of the bins */
    /* campbell */
    int n_modes;
    rotor_campbell_mode *modes;
    double *vecs;                 /* n_modes * 4 * dof (tracking data) */
    /* campbell, unbalance response with linearisation loaded: the
     * operating point the task linearised about (NULL: none kept, as for
     * a point that ran on an MPI rank; rotor_sweep_operating_point then
     * solves it again) */
    rotor_operating_point *op;
    /* unbalance response: one line per distinct spin ratio of the
     * unbalanced shafts, each output node's x and y phasors [m] */
    int n_lines, n_nodes;
    double line_ratio[ROTOR_MAX_SHAFTS];
    double *phasors;              /* n_lines x n_nodes x {x re, x im, y re, y im} */
    /* critical map: the forward crossings of the 1x line, by speed; the
     * other spools' lines (n_lines, line_ratio) and their crossings in the
     * line's sense (other, each with its line) */
    int n_critical;
    struct rotor_crossing *critical;
    int n_other;
    struct rotor_crossing *other;
    /* Lyapunov exponents (cfg.lyapunov > 0; docs/model.md s13): the
     * label above then follows lambda1 and the heuristic one is kept */
    int n_lyapunov;
    double *lyapunov, *lyapunov_error;   /* n_lyapunov each [1/s] */
    rotor_regime regime_heuristic;       /* the rule of docs/model.md s10 */
    int period_heuristic;
    int regime_by_lyapunov;              /* 1: regime came from lambda1 */
    /* solver stats; where the record began and its length [revolutions]
     * (solver.transient "auto" chooses them) */
    long steps, newton_iterations;
    long transient_revs, record_revs;
    int steady_jumps;             /* extrapolations the auto protocol took */
    /* bifurcation, waterfall: each squeeze-film damper's peak eccentricity
     * ratio over the record (0 for bearings without one) */
    double sfd_eps_max[ROTOR_MAX_BEARINGS];
} rotor_point_result;

typedef struct rotor_sweep_config {
    rotor_analysis analysis;      /* BIFURCATION, WATERFALL or CAMPBELL */
    int continuation;             /* carry the state point to point */
    int dof;                      /* global DOF index kept (Poincare / spectrum) */
    double max_order;             /* waterfall: orders kept, e.g. 10 */
    int max_modes;                /* campbell: modes per speed, e.g. 12 */
    double max_zeta;              /* campbell: roots damped more are dropped (0:
                                     ROTOR_CAMPBELL_MAX_ZETA) */
    int lyapunov;                 /* bifurcation: exponents per point (0: off) */
    int refine_evals;             /* campbell: eigenproblems the crossings may be
                                     refined with, in all (0: crossings are
                                     interpolated linearly between speeds);
                                     critical map: per point */
    const double *speeds;         /* critical map: the speeds each point's Campbell
                                     diagram is computed at (copied) */
    int n_speeds;
    int at_rest;                  /* critical map: each point's distinct natural
                                     frequencies at rest instead of its critical
                                     speeds (no gyroscopic effect) */
} rotor_sweep_config;

typedef struct rotor_sweep rotor_sweep;

/* Copies base and values; apply (with ctx, which must outlive the sweep)
 * makes each point.  Allocates: free with rotor_sweep_free. */
rotor_status rotor_sweep_create(const rotor_sweep_config *cfg, const rotor_point *base,
                                const double *values, int n_values, rotor_point_apply_fn apply,
                                void *ctx, rotor_sweep **out, rotor_error *err);
/* A regime map (ROTOR_ANALYSIS_REGIME_MAP): cells over nx x values and ny
 * y values, cell c = iy nx + ix, each point made by apply_x then apply_y.
 * Its tasks are its cells, or with continuation its rows (each row's cells
 * in order along x, rows independent).  Allocates as rotor_sweep_create. */
rotor_status rotor_sweep_create_map(const rotor_sweep_config *cfg, const rotor_point *base,
                                    const double *xs, int nx, rotor_point_apply_fn apply_x,
                                    void *ctx_x, const double *ys, int ny,
                                    rotor_point_apply_fn apply_y, void *ctx_y, rotor_sweep **out,
                                    rotor_error *err);
void rotor_sweep_free(rotor_sweep *sw);
int rotor_sweep_task_count(const rotor_sweep *sw);
int rotor_sweep_is_sequential(const rotor_sweep *sw);
/* Runs task i (one sweep value).  A failing point is recorded in its
 * result and ROTOR_OK returned; only cancellation or an allocation
 * failure returns an error. */
rotor_status rotor_sweep_run_task(rotor_sweep *sw, int i, const volatile int *cancel,
                                  rotor_error *err);
const rotor_point_result *rotor_sweep_result(const rotor_sweep *sw, int i);
/* The x value of cell i (a line sweep's value), its y value (maps). */
double rotor_sweep_value(const rotor_sweep *sw, int i);
double rotor_sweep_value_y(const rotor_sweep *sw, int i);
int rotor_sweep_nx(const rotor_sweep *sw);
int rotor_sweep_ny(const rotor_sweep *sw);   /* 0 for a line sweep */
/* Cells (results): values of a line, nx * ny of a map. */
int rotor_sweep_count(const rotor_sweep *sw);
/* The system of the base point (shared by the points that do not change
 * the model), for the model summary of the result. */
const rotor_system *rotor_sweep_system(const rotor_sweep *sw);

/* The operating point line sweep point i's linear analysis linearised
 * about (rotor_run.linearise: at its speed, or the static equilibrium at
 * rest): the one its task kept, else solved again on its system built as
 * the task did; op->x holds the point's DOF (the base system's: a sweep's
 * points share the layout). */
rotor_status rotor_sweep_operating_point(const rotor_sweep *sw, int i, rotor_operating_point *op,
                                         rotor_error *err);

/* ---- resonance peaks of a finished unbalance or frequency response -------- */

/* The orbit ellipse of phasors {x re, x im, y re, y im} (x(t) = Re(X
 * e^{iwt}), the same for y, w > 0): its semi-major axis (returned) and
 * semi-minor axis [m], and its whirl index (r+^2 - r-^2) / (r+^2 + r-^2)
 * of its forward and backward circles (+1 a circle turning as the phase
 * runs, -1 against it, 0 a line).  minor, whirl may be NULL. */
double rotor_orbit_ellipse(const double ph[4], double *minor, double *whirl);

/* What a resonance curve is of: an output node's orbit ellipse's major
 * semi-axis (the unbalance response), or the amplitude of its x or its y
 * phasor (the frequency response's receptances). */
typedef enum rotor_peak_of {
    ROTOR_PEAK_MAJOR = 0,
    ROTOR_PEAK_X = 1,
    ROTOR_PEAK_Y = 2
} rotor_peak_of;

typedef struct rotor_resonance_peak {
    double value;          /* the sweep's value at the local maximum: the
                              speed, or the excitation frequency of a
                              frequency response [rad/s] */
    double amplitude;      /* the curve's value there [m, or m/N] */
    double half_power[2];  /* the nearest values below and above where it is
                              amplitude / sqrt 2 (NAN: not within the sweep, or
                              beyond a larger peak) [rad/s] */
    double af;             /* amplification factor value / (half_power[1] -
                              half_power[0]), API 684's (NAN without both) */
    int refined;           /* 1: the value by Brent's method and the half-power
                              values by root finds on solves between the sweep's
                              values; 0: grid maximum and linear interpolation */
} rotor_resonance_peak;

/* The peaks of output node `node`'s curve `of` on line `line` (the order of
 * rotor_unbalance_ratios; 0 for a frequency response) over a finished
 * unbalance-response or frequency-response sweep whose values are strictly
 * monotone (else none): each local maximum of the sweep's values (interior,
 * at least 1e-3 of the largest), refined while *solves (NULL: none) has
 * solves left, each one more value's linear solve (decremented).  Allocates
 * *out (free()). */
rotor_status rotor_sweep_peaks(const rotor_sweep *sw, int line, int node, rotor_peak_of of,
                               int *solves, rotor_resonance_peak **out, int *n_out,
                               rotor_error *err);

/* API 617's separation margin of a resonance at `speed` (rad/s) with
 * amplification factor af from the operating range [lo, hi] (0 < lo <= hi):
 * *margin = 100 (lo - speed) / lo below it, 100 (speed - hi) / hi above it,
 * and inside it the nearer of the two (<= 0); *required = 0 for af < 2.5
 * (critically damped), else min(16, 17 (1 - 1/(af - 1.5))) for a resonance
 * below the range's middle and min(26, 10 + 17 (1 - 1/(af - 1.5))) above
 * it, in percent; NAN when af is (no half-power band).  Returns 1 when the
 * margin is at least the one required (always when af < 2.5), 0 when not,
 * -1 when unknown. */
int rotor_separation_margin(double speed, double af, const double range[2], double *margin,
                            double *required);

/* ---- critical speed map: where a mode meets a support curve --------------- */

typedef struct rotor_support_crossing {
    double stiffness;   /* [N/m] */
    double speed;       /* the mode's critical speed there [rad/s] */
    int refined;        /* 1: a root find on the critical speeds at trial
                           stiffnesses; 0: the map's log-linear interpolation */
} rotor_support_crossing;

/* Where mode j's curve of a finished critical speed map (its j-th lowest
 * critical speed against the stiffness) meets the support curve K(speed)
 * (K at the map's Campbell speeds cfg.speeds, linear between, the end
 * values outside): the roots of ln K(speed(k)) - ln k, bracketed between
 * the map's stiffnesses with the curve log-linear, then refined by
 * regula falsi (Illinois) on ln k while *trials (NULL: none) lasts, each
 * trial one more point of the map (decremented).  Allocates *out. */
rotor_status rotor_critical_intersections(const rotor_sweep *sw, int mode, const double *K,
                                          int *trials, rotor_support_crossing **out,
                                          int *n_out, rotor_error *err);

/* ---- Campbell tracking over a finished campbell sweep ---------------------- */

typedef struct rotor_crossing {
    double speed;       /* where the branch frequency equals the speed [rad/s] */
    int branch;
    double whirl;       /* whirl indicator at the crossing */
    double zeta;        /* the mode's damping ratio there */
    int forward;        /* the branch's label */
    int refined;        /* 1: speed found by a root find on the eigenvalue
                           (rotor_campbell_track); 0: interpolated linearly */
    int shape;          /* the mode shape there: row of rotor_campbell.shapes
                           (-1: none) */
    int line;           /* a critical map's other line: its index in the
                           point's line_ratio (0 elsewhere) */
} rotor_crossing;

/* Where a branch's damping ratio changes sign: the speed at which the
 * linearised rotor loses (or regains) its stability in that mode. */
typedef struct rotor_threshold {
    double speed;       /* where the branch's zeta is 0 [rad/s] */
    int branch;
    double freq;        /* the mode's frequency there [rad/s] */
    double whirl;       /* its whirl indicator there */
    int forward;        /* the branch's label */
    int unstable_above; /* 1: zeta > 0 below, < 0 above (the onset of an
                           instability); 0: it regains its damping */
    int refined;        /* 1: a root find on zeta (rotor_campbell_track);
                           0: interpolated linearly between speeds */
} rotor_threshold;


typedef struct rotor_campbell {
    int n_speeds, n_branches;
    double *speeds;                 /* n_speeds */
    double *freq, *zeta, *whirl;    /* n_branches x n_speeds; NAN where the
                                       branch has no mode at that speed */
    int *forward;                   /* per branch: 1 forward, 0 backward */
    int n_crossings;
    rotor_crossing *crossings;      /* 1x crossings, sorted by speed */
    int n_critical;
    double *critical;               /* forward 1x crossings' speeds, ascending */
    /* the crossings' mode shapes: each the displacement part of the
     * branch's eigenvector (dof complex numbers, interleaved re, im; as
     * the eigensolver scales it) at the refined speed's last trial, or
     * at the nearer sweep speed when not refined */
    int n_shapes, cap_shapes;
    double *shapes;                 /* n_shapes x 2 dof */
    int n_thresholds;
    rotor_threshold *thresholds;    /* stability thresholds, sorted by speed */
    int n_lines;                    /* one excitation line per spool (s12) */
    struct rotor_campbell_line {
        double ratio;               /* the line freq = |ratio| speed; its sign is the
                                       sense of the excitation (> 0 forward) */
        int shafts[ROTOR_MAX_SHAFTS];   /* the shafts turning at it */
        int n_shafts;
        int unbalanced;             /* one of them carries unbalance */
        int n_crossings;
        rotor_crossing *crossings;  /* sorted by speed */
        int n_critical;
        double *critical;           /* crossings whirling in the line's sense */
    } lines[ROTOR_MAX_SHAFTS];
} rotor_campbell;

/* Tracks the modes of a campbell sweep across speeds (eigenvector MAC,
 * greedy), labels each branch by the sign of its mean whirl indicator and
 * finds the crossings with the 1x line and with each spool's line
 * (docs/model.md s12), then the branches' stability thresholds (where zeta
 * changes sign between two sweep speeds whose zeta are more than their
 * rounding; refined after the crossings while the budget lasts).  Allocates: free with rotor_campbell_free. */
rotor_status rotor_campbell_track(const rotor_sweep *sw, rotor_campbell *out, rotor_error *err);
void rotor_campbell_free(rotor_campbell *c);

/* ---- stability (docs/model.md s13) ------------------------------------------
 * States s = (x, v) have 2n components; matrices on them are 2n x 2n,
 * column-major.  "Scaled" coordinates are (x, v / speed), in which the
 * displacement and velocity parts of a vibration are of one size. */

/* ---- the step's resolution of the linearised system (core/variational.c) --- *
 * Average-acceleration Newmark maps a mode of the linearised system with
 * |lambda| dt >> 1 to a per-step multiplier near -1: a numerical exponent
 * near 0 that is no physics.  The modes with |lambda| dt > 2 (where the
 * step's amplification of a real lambda has turned negative) are
 * "unresolved": their invariant subspace U of the linearised system (the
 * run's linearisation at the static equilibrium, bearings at their static
 * tangent) is split off by an ordered real Schur form, and the spectral
 * projector onto U along the resolved modes removes them from Lyapunov
 * vectors and from the monodromy matrix before its eigenvalues are taken. */

#define ROTOR_RESOLVED_LAMBDA_DT 2.0
/* The largest store of per-section monodromies (doubles, 64 MB). */
#define ROTOR_MAX_SECTION_DOUBLES (1L << 23)

typedef struct rotor_resolution {
    int n2;                 /* 2n */
    int n_unresolved;       /* dim U */
    double speed, dt;
    /* scaled coordinates, column-major n2 x n2; NULL when U is empty */
    double *P;              /* the spectral projector onto U */
    double *B;              /* n2 x r, r = n2 - n_unresolved: basis of the resolved subspace */
    double *Dt;             /* n2 x r: its dual, Dt^T B = I, Dt^T U = 0 */
    double *lambda_re, *lambda_im;   /* the unresolved eigenvalues (n_unresolved) */
} rotor_resolution;

/* The resolution of run on sys.  Allocates: free with
 * rotor_resolution_free (NULL and zeroed structs are fine). */
rotor_status rotor_resolution_of(const rotor_system *sys, const rotor_run *run,
                                 rotor_resolution *out, rotor_error *err);
void rotor_resolution_free(rotor_resolution *r);
/* w <- (I - P) w for k scaled state vectors (2n x k, column-major). */
rotor_status rotor_resolution_deflate(const rotor_resolution *r, int k, double *W,
                                      rotor_error *err);
/* Eigenvalues of the linearised system of run (state space, ascending real
 * part), 2n of them into re, im.  Thread-safe. */
rotor_status rotor_linearised_eigenvalues(const rotor_system *sys, const rotor_run *run,
                                          double *re, double *im, rotor_error *err);

/* ---- tangent vectors and the flow map (core/variational.c) ----------------- */

/* k perturbations (dx, dv) of an integrator's state carried from step to
 * step by the exact tangent map (rotor_integrator_tangent).  V is 3n x k
 * (dx, dv, da per column); da follows from (dx, dv) by the linearised
 * equation of motion when the vectors are set. */
typedef struct rotor_tangents {
    rotor_integrator *it;   /* borrowed */
    int n, k;
    double *V;
} rotor_tangents;

/* Sets t to k vectors given as a 2n x k column-major S (dx; dv); NULL S:
 * the first k unit vectors.  Allocates t->V: free with
 * rotor_tangents_release. */
rotor_status rotor_tangents_init(rotor_tangents *t, rotor_integrator *it, int k, const double *S,
                                 rotor_error *err);
/* Replaces the vectors by S (2n x k) at the integrator's current state. */
rotor_status rotor_tangents_set(rotor_tangents *t, const double *S, rotor_error *err);
/* Applies the tangent of the integrator's last step to every vector. */
rotor_status rotor_tangents_step(rotor_tangents *t, rotor_error *err);
/* The vectors' (dx; dv) into S (2n x k). */
void rotor_tangents_get(const rotor_tangents *t, double *S);
void rotor_tangents_release(rotor_tangents *t);

/* What rotor_flow_run records along the way. */
typedef struct rotor_flow {
    int n;                  /* DOF */
    long steps;
    double *s_end;          /* 2n: the state after the steps */
    double *Phi;            /* 2n x 2n: d s_end / d s0 (monodromy), NULL unless asked */
    int n_phi_sections;     /* the cumulative monodromies after each section kept: */
    double *Phi_sections;   /* n_phi_sections x 2n x 2n (all sections when they fit in
                               ROTOR_MAX_SECTION_DOUBLES, else the first), or NULL */
    double x_max;           /* largest |x| of a translational DOF on the way */
    int dof;                /* the DOF tracked below, -1 for none */
    double dof_min, dof_max;
    int n_section;          /* states recorded every section_steps steps */
    double *section;        /* n_section x n displacements (row per section), from s0 on */
    long newton_iterations;
} rotor_flow;

/* Integrates steps steps from s0 (2n) at reference angle angle with the
 * integrator it (reset here), with the monodromy when monodromy is set.
 * section_steps > 0 records the displacements every section_steps steps
 * (and the cumulative monodromies after each section).  dof >= 0 tracks
 * that DOF's range.
 * cancel is polled every 256 steps.  Allocates out's arrays: free with
 * rotor_flow_free. */
rotor_status rotor_flow_run(rotor_integrator *it, const double *s0, double angle, long steps,
                            int monodromy, long section_steps, int dof,
                            const volatile int *cancel, rotor_flow *out, rotor_error *err);
void rotor_flow_free(rotor_flow *f);

/* ---- periodic orbits and Floquet multipliers (core/periodic.c) -------------- */

typedef enum rotor_critical_type {
    ROTOR_CRITICAL_NONE = 0,
    ROTOR_CRITICAL_FOLD,              /* a multiplier through +1 */
    ROTOR_CRITICAL_PERIOD_DOUBLING,   /* through -1 (or -1 per section, see below) */
    ROTOR_CRITICAL_NEIMARK_SACKER,    /* a complex pair */
    ROTOR_CRITICAL_BRANCH_POINT       /* through +1 while the branch goes on in p
                                         (transcritical or pitchfork: another
                                         branch crosses) */
} rotor_critical_type;

/* "none", "fold", "period-doubling", "neimark-sacker", "branch-point" */
const char *rotor_critical_name(rotor_critical_type t);

typedef struct rotor_multiplier {
    double re, im;          /* the multiplier of the period T */
    /* the factor per section period T_s (T = q T_s; one revolution for one
     * shaft): |mu|^(1/q) times the mean turn of the multiplier's
     * eigenvector from one section to the next (arg of the sum of the
     * normalised inner products of consecutive sections' images).  With
     * q > 1 (the paper's T = 80 revolutions) a multiplier -1 per revolution
     * is +1 over T: this factor tells a period doubling of the once-per-
     * revolution response from a fold.  NAN when unknown. */
    double sec_re, sec_im;
} rotor_multiplier;

typedef struct rotor_floquet {
    int n;                  /* physical multipliers: 2n minus the unresolved */
    rotor_multiplier *mu;   /* sorted by modulus, largest first */
    int n_numerical;        /* unresolved modes removed (rotor_resolution) */
    double numerical_max;   /* largest |R(lambda dt)|^steps of those */
    int n_unstable;         /* |mu| > 1 */
    rotor_critical_type critical;   /* the type of mu[0] (largest modulus) */
} rotor_floquet;

/* Floquet multipliers from the monodromy Phi (2n x 2n, unscaled) of
 * period_steps steps = q sections, with the cumulative section monodromies
 * Phi_sections (n_phi of them: q for the section factors, 1 for their
 * Rayleigh-quotient estimate, 0 for none) at run's speed; res: the run's
 * resolution.  Allocates out->mu: free with rotor_floquet_free. */
rotor_status rotor_floquet_of(const double *Phi, const double *Phi_sections, int n_phi, int q,
                              int n2, double speed, long period_steps,
                              const rotor_resolution *res, rotor_floquet *out, rotor_error *err);
void rotor_floquet_free(rotor_floquet *f);
/* Type of a multiplier crossing the unit circle: real ones by sign, of the
 * section factor when the period holds several sections. */
rotor_critical_type rotor_multiplier_type(const rotor_multiplier *m, int sections);

typedef struct rotor_periodic_config {
    long period_revs;       /* T in reference revolutions; 0: the forcing's (s12) */
    int max_iter;           /* shooting iterations, default 12 */
    double tol;             /* scaled residual, default 1e-9 */
    int dof;                /* tracked DOF (range over the orbit), -1 none */
} rotor_periodic_config;

#define ROTOR_PERIODIC_MAX_ITER 64

typedef struct rotor_periodic {
    int n;                  /* DOF */
    long period_revs, section_revs, steps_per_period;
    double period_s;
    int converged, iterations;
    double residual;        /* scaled max-norm of Phi_T(s) - s at s */
    int n_history;
    double history[ROTOR_PERIODIC_MAX_ITER + 1];   /* residual before each correction */
    double *s;              /* 2n: the orbit's state at t = 0 (reference angle 0) */
    double x_scale;         /* the orbit's largest |x| */
    double dof_min, dof_max;
    int n_section;          /* period_revs */
    double *section;        /* n_section x n: displacements at each revolution */
    rotor_floquet floquet;
    double lambda1;         /* ln |mu_max| / T [1/s] */
    long steps, newton_iterations;
} rotor_periodic;

/* The periodic orbit of run on sys by shooting (docs/model.md s13): from
 * init (NULL: the end of a transient of run->solver.transient_revs from
 * the static equilibrium, timed to end at reference angle 0), Newton on
 * Phi_T(s) - s = 0 with the monodromy, then the Floquet multipliers.  A
 * failure to converge is not an error: out->converged says.  Allocates:
 * free with rotor_periodic_free. */
rotor_status rotor_periodic_solve(const rotor_system *sys, const rotor_run *run,
                                  const rotor_periodic_config *cfg, const double *init,
                                  rotor_periodic *out, const volatile int *cancel,
                                  rotor_progress_fn progress, void *progress_ctx,
                                  rotor_error *err);
void rotor_periodic_free(rotor_periodic *p);
/* The transient that starts a shooting: revs revolutions from the static
 * equilibrium, ending at reference angle 0; the end state to s (2n). */
rotor_status rotor_periodic_transient(const rotor_system *sys, const rotor_run *run, long revs,
                                      double *s, const volatile int *cancel, rotor_error *err);

/* ---- continuation of periodic orbits (core/continuation.c) ------------------ */

typedef struct rotor_continuation_config {
    double from, to;        /* parameter range; the branch starts at from */
    double step;            /* initial arclength step, in parameter units */
    int max_points;         /* per branch */
    long period_revs;       /* 0: the forcing's at from */
    int dof;                /* global DOF reported per point */
    int doubled;            /* continue the branch born at the first period doubling */
    double tol;             /* scaled residual, default 1e-9 */
} rotor_continuation_config;

typedef struct rotor_branch_point {
    double param;
    double value;           /* the DOF at t = 0 (the Poincare point) */
    double norm;            /* max |DOF| over the orbit */
    double p2p;             /* its peak-to-peak over the orbit */
    int n_section;
    double *section;        /* the DOF at each revolution of the period */
    int stable;
    int iterations;         /* corrector iterations */
    double residual;
    double lambda1;         /* ln |mu_max| / T */
    double *state;          /* 2n: the orbit's state at t = 0 */
    int segment;            /* 0, 1, ...: a new segment starts where the branch could
                               not be followed and the run restarted (a jump) */
    rotor_floquet floquet;
} rotor_branch_point;

typedef struct rotor_bifurcation {
    double param;
    rotor_critical_type type;
    rotor_multiplier mu;    /* interpolated at the crossing, on the unit circle */
    int after;              /* index of the branch point before it */
} rotor_bifurcation;

typedef struct rotor_branch {
    long period_revs;
    int parent;             /* -1: the primary branch; else the bifurcation it starts at */
    int n_points, cap_points;
    rotor_branch_point *points;
    int n_bif, cap_bif;
    rotor_bifurcation *bif;
    int n_segments;         /* 1 + the jumps */
    char end[96];           /* why the branch ended */
} rotor_branch;

#define ROTOR_MAX_BRANCHES 2

typedef struct rotor_continuation {
    int n_branches;
    rotor_branch branch[ROTOR_MAX_BRANCHES];
    long steps, newton_iterations;
} rotor_continuation;

/* Pseudo-arclength continuation of the periodic orbit of base over the
 * parameter that apply sets (speed, G or a model path): predictor along
 * the tangent, corrector by Newton on the shooting equations plus the
 * arclength condition, Floquet multipliers at every point, bifurcations
 * where the count of multipliers outside the unit circle changes.
 * progress gets the fraction of the range covered.  Allocates: free with
 * rotor_continuation_free. */
rotor_status rotor_continuation_run(const rotor_point *base, rotor_point_apply_fn apply,
                                    void *ctx, const rotor_continuation_config *cfg,
                                    rotor_continuation *out, const volatile int *cancel,
                                    rotor_progress_fn progress, void *progress_ctx,
                                    rotor_error *err);
void rotor_continuation_free(rotor_continuation *c);

/* ---- Lyapunov exponents (core/lyapunov.c) ------------------------------------- */

#define ROTOR_LYAPUNOV_BLOCKS 8

typedef struct rotor_lyapunov {
    int k;
    double *exponents;      /* k [1/s], descending */
    double *errors;         /* k: 3 standard errors of the block means */
    double *block;          /* ROTOR_LYAPUNOV_BLOCKS x k block means */
    long warmup_revs, revs; /* revolutions before the record and of it */
    int n_numerical;        /* unresolved modes deflated */
} rotor_lyapunov;

void rotor_lyapunov_free(rotor_lyapunov *l);

/* A response run (rotor_response_run) that also gives the k largest
 * Lyapunov exponents over the record (QR, once per revolution; docs/model.md
 * s13), 1 <= k <= 2n.  Allocates lyap's arrays: free with
 * rotor_lyapunov_free. */
rotor_status rotor_response_lyapunov(const rotor_system *sys, const rotor_run *run,
                                     const rotor_state *init, int k, rotor_response *out,
                                     rotor_lyapunov *lyap, const volatile int *cancel,
                                     rotor_progress_fn progress, void *progress_ctx,
                                     rotor_error *err);
/* The regime from lambda1 (docs/model.md s13) given the heuristic label
 * (regime, period) of the same section: chaotic beyond the error,
 * quasi-periodic within it, else entrained: the heuristic's period-n, or
 * the forcing's period (in sections) when the heuristic found none; a
 * stable torus (quasi-periodic-forced) when the forcing is not periodic. */
rotor_regime rotor_regime_lyapunov(double lambda1, double error, rotor_regime heuristic,
                                   int heuristic_period, int forcing_periodic,
                                   long forcing_sections, int *period);

#endif
