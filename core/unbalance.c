/* core/unbalance.c - the linear unbalance response over speed, one sweep
 * point of ROTOR_ANALYSIS_UNBALANCE: for each excitation line (a spin ratio
 * of the unbalanced shafts) the steady-state phasors of the output nodes,
 * from rotor_unbalance_response (the system linearised as for the Campbell
 * diagram; docs/model.md s10).  Pure functions; thread-safe. */
#include "core/internal.h"

#include <stdlib.h>

int rotor_unbalance_ratios(const rotor_system *sys, double ratios[ROTOR_MAX_SHAFTS])
{
    const rotor_model *m = &sys->model;
    int n = 0;
    for (int s = 0; s < m->n_shafts; s++) {
        int unbalanced = 0;
        for (int d = 0; d < m->n_disks && !unbalanced; d++)
            unbalanced = m->disks[d].shaft == s && m->disks[d].m * m->disks[d].e > 0;
        if (!unbalanced)
            continue;
        double r = m->shafts[s].speed_ratio;
        int seen = 0;
        for (int k = 0; k < n && !seen; k++)
            seen = ratios[k] == r;
        if (!seen)
            ratios[n++] = r;
    }
    return n;
}

rotor_status unbalance_point(const rotor_system *sys, const rotor_run *run,
                             rotor_point_result *r, rotor_error *err)
{
    int n = sys->n, nl = rotor_unbalance_ratios(sys, r->line_ratio), nn = run->n_out;
    r->n_lines = nl;
    r->n_nodes = nn;
    r->phasors = malloc(sizeof(double) * 4 * (size_t)(nl > 0 ? nl : 1) * (size_t)nn);
    double *Xr = malloc(sizeof(double) * (size_t)n), *Xi = malloc(sizeof(double) * (size_t)n);
    rotor_status st = ROTOR_OK;
    if (!r->phasors || !Xr || !Xi) {
        st = rotor_fail(err, ROTOR_ENOMEM, "unbalance_point", "out of memory");
        goto done;
    }
    for (int l = 0; l < nl && st == ROTOR_OK; l++) {
        st = rotor_unbalance_response(sys, &run->maneuver, run->speed, r->line_ratio[l], Xr, Xi,
                                      err);
        for (int k = 0; k < nn && st == ROTOR_OK; k++) {
            int o = run->out_dof[k];
            double *ph = r->phasors + 4 * ((size_t)l * nn + k);
            ph[0] = Xr[o];
            ph[1] = Xi[o];
            ph[2] = Xr[o + 1];
            ph[3] = Xi[o + 1];
        }
    }
done:
    free(Xr);
    free(Xi);
    return st;
}
