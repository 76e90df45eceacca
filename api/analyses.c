/* api/analyses.c - the analyses' names, in the order of core's
 * rotor_analysis: the one list request.c parses, job.c reports and the
 * job list filters by (the fake engine of tests/fake links it too). */
#include <string.h>

#include "api/job.h"

const char *const api_analysis_names[] = {"response", "bifurcation", "waterfall",
                                          "campbell", "regime_map",  "periodic",
                                          "continuation", "unbalance_response",
                                          "critical_speed_map", "frequency_response", NULL};

int api_analysis_known(const char *name)
{
    for (int i = 0; api_analysis_names[i]; i++)
        if (strcmp(name, api_analysis_names[i]) == 0)
            return 1;
    return 0;
}
