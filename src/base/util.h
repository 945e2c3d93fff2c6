/* Small helpers every layer uses: allocation that never asks calloc for zero bytes, and
 * SplitMix64 (Steele, Lea and Flood; the published reference definition, written anew),
 * the one mixer behind the layouts' random streams, the sweep's draws, the checkpoint's
 * checksum and the cell grids' hashes. */
#ifndef APFSIM_UTIL_H
#define APFSIM_UTIL_H

#include <stdint.h>
#include <stdlib.h>

/* calloc of count elements, at least one: an empty rank's arrays are still valid pointers
 * (NULL then means out of memory only). */
static inline void *apf_calloc(size_t count, size_t size) { return calloc(count > 0 ? count : 1, size); }

/* SplitMix64's increment: the golden ratio's 64-bit fraction. */
#define APF_SPLITMIX_GAMMA 0x9e3779b97f4a7c15ULL

/* SplitMix64's output function (its finalizer): a bijection of 64-bit words. */
static inline uint64_t apf_mix64(uint64_t z)
{
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
}

/* The next SplitMix64 number of the stream in *state. */
static inline uint64_t apf_splitmix64(uint64_t *state) { return apf_mix64(*state += APF_SPLITMIX_GAMMA); }

/* A cell's hash for the open-addressed cell grids (cells.c, graph.c). */
static inline uint64_t apf_cell_hash(int cx, int cy)
{
    uint64_t h = (uint64_t)(uint32_t)cx * APF_SPLITMIX_GAMMA;
    h ^= (uint64_t)(uint32_t)cy * 0xc2b2ae3d27d4eb4fULL;
    return h ^ (h >> 29);
}

#endif
