/* support_sim: the paper's filament as a model, and a simulation of it from
 * its first clamped mode, for the integrator and validation tests. */
#ifndef BK_TESTS_SUPPORT_SIM_H
#define BK_TESTS_SUPPORT_SIM_H

#include <stddef.h>

#include "physics/sim.h"

/* L = 29 cm, 4 mm x 100 um, E = 2.5 GPa, c = 9.1 Pa s, N segments. */
bk_model support_paper_model(size_t N);

/* From A0 (1 - cos 2 pi s/L)/2, m, plus a seeded perturbation of amplitude
 * perturb (m, 8 modes, seed 7) when > 0; rtol 0, atol in m. Asserts it
 * allocates. */
bk_sim *support_make_sim(size_t N, const bk_protocol_params *pp, double A0, double perturb, const char *method,
                         double atol);

#endif
