/* Generated robots (robots = { layout = ...; }): grid, polygon, random disc, CSV file.
 * Robots are named r<k> (file: the names in the file) and numbered in the order given in
 * README's configuration reference. The random layout uses xoshiro256** (Blackman and
 * Vigna) seeded through splitmix64, both written from their published definitions, so
 * the same seed gives the same robots on every machine. */
#ifndef APFSIM_LAYOUT_H
#define APFSIM_LAYOUT_H

#include "base/diagnostics.h"
#include "base/params.h"

#include <stdint.h>

/* Candidates drawn for one robot of the random layout before it is declared unplaceable. */
enum { LAYOUT_RANDOM_ATTEMPTS = 100000 };

/* Fills params->robots (n_robots) from params->layout. source names the config file for
 * messages; a file layout's path is relative to params->config_path's directory.
 * Returns 0, or -1 with every problem in diag. */
int layout_generate(apf_params *params, const char *source, diagnostics *diag);

/* The generator of the random layout, exposed for tests. */
typedef struct layout_rng {
    uint64_t s[4];
} layout_rng;
void layout_rng_seed(layout_rng *rng, uint64_t seed);
uint64_t layout_rng_next(layout_rng *rng);
/* A double uniform in [0, 1): the top 53 bits of the next output times 2^-53. */
double layout_rng_uniform(layout_rng *rng);

#endif
