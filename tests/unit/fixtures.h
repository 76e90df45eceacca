/* tests/unit/fixtures.h - models and helpers shared by the core unit tests
 * (include after cmocka.h). */
#ifndef TESTS_FIXTURES_H
#define TESTS_FIXTURES_H

#include "core/internal.h"

/* The paper's shaft and disks on isotropic linear bearings (2e7 N/m, no
 * bearing damping): a linear rotor with the paper's dimensions. */
static inline void linear_rotor(rotor_model *m)
{
    rotor_model_paper(m);
    for (int b = 0; b < 2; b++) {
        rotor_bearing *br = &m->bearings[b];
        br->type = ROTOR_BEARING_LINEAR;
        br->kxx = br->kyy = 2e7;
        br->kxy = br->kyx = 0;
        br->cxx = br->cyy = 0;
    }
}

/* rotor_system_create that fails the test on error. */
static inline rotor_system *make(const rotor_model *m)
{
    rotor_system *s = NULL;
    rotor_error err;
    if (rotor_system_create(m, &s, &err) != ROTOR_OK)
        fail_msg("rotor_system_create: %s", err.msg);
    return s;
}

#endif
