/* A hashed cell list (see cells.h). */
#include "swarm/cells.h"
#include "base/util.h"

#include <math.h>
#include <stdbool.h>
#include <stdint.h>
#include <stdlib.h>

static int init(cells *c, int n, const double origin[3], double size, bool space)
{
    size_t buckets = 16;
    while (buckets < 2 * (size_t)n)
        buckets *= 2;
    size_t points = n > 0 ? (size_t)n : 1;
    c->x0 = origin[0];
    c->y0 = origin[1];
    c->z0 = origin[2];
    c->inverse = 1.0 / size;
    c->mask = buckets - 1;
    c->head = malloc(buckets * sizeof *c->head);
    c->next = malloc(points * sizeof *c->next);
    c->cx = malloc(points * sizeof *c->cx);
    c->cy = malloc(points * sizeof *c->cy);
    c->cz = space ? malloc(points * sizeof *c->cz) : NULL;
    if (!c->head || !c->next || !c->cx || !c->cy || (space && !c->cz)) {
        cells_destroy(c);
        return -1;
    }
    for (size_t b = 0; b < buckets; ++b)
        c->head[b] = -1;
    return 0;
}

int cells_init(cells *c, int n, double x0, double y0, double size)
{
    return init(c, n, (const double[3]){x0, y0, 0}, size, false);
}

int cells_init_3d(cells *c, int n, double x0, double y0, double z0, double size)
{
    return init(c, n, (const double[3]){x0, y0, z0}, size, true);
}

void cells_destroy(cells *c)
{
    free(c->head);
    free(c->next);
    free(c->cx);
    free(c->cy);
    free(c->cz);
    c->head = c->next = c->cx = c->cy = c->cz = NULL;
}

/* Cell coordinates are clamped to +-2^30: points further out share the edge cells
 * (correct, only slower). */
static int clamp_cell(double t)
{
    double f = floor(t);
    if (!(f > -1073741824.0)) return -1073741824;
    if (f > 1073741824.0) return 1073741824;
    return (int)f;
}

void cells_coords(const cells *c, const double *q, int *cx, int *cy)
{
    *cx = clamp_cell((q[0] - c->x0) * c->inverse);
    *cy = clamp_cell((q[1] - c->y0) * c->inverse);
}

void cells_coords_3d(const cells *c, const double *q, int *cx, int *cy, int *cz)
{
    cells_coords(c, q, cx, cy);
    *cz = clamp_cell((q[2] - c->z0) * c->inverse);
}

static size_t bucket(const cells *c, int cx, int cy)
{
    return (size_t)(apf_cell_hash(cx, cy) & c->mask);
}

/* The plane's hash with the layer mixed in. */
static size_t bucket_3d(const cells *c, int cx, int cy, int cz)
{
    uint64_t h = apf_cell_hash(cx, cy) ^ ((uint64_t)(uint32_t)cz * 0x165667b19e3779f9ULL);
    return (size_t)((h ^ (h >> 32)) & c->mask);
}

void cells_insert(cells *c, int i, const double *q)
{
    size_t b;
    if (c->cz) {
        cells_coords_3d(c, q, &c->cx[i], &c->cy[i], &c->cz[i]);
        b = bucket_3d(c, c->cx[i], c->cy[i], c->cz[i]);
    } else {
        cells_coords(c, q, &c->cx[i], &c->cy[i]);
        b = bucket(c, c->cx[i], c->cy[i]);
    }
    c->next[i] = c->head[b];
    c->head[b] = i;
}

int cells_first(const cells *c, int cx, int cy) { return c->head[bucket(c, cx, cy)]; }
int cells_first_3d(const cells *c, int cx, int cy, int cz) { return c->head[bucket_3d(c, cx, cy, cz)]; }
