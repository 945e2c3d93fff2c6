/* A hashed cell list (see cells.h). */
#include "swarm/cells.h"
#include "base/util.h"

#include <math.h>
#include <stdint.h>
#include <stdlib.h>

int cells_init(cells *c, int n, double x0, double y0, double size)
{
    size_t buckets = 16;
    while (buckets < 2 * (size_t)n)
        buckets *= 2;
    c->x0 = x0;
    c->y0 = y0;
    c->inverse = 1.0 / size;
    c->mask = buckets - 1;
    c->head = malloc(buckets * sizeof *c->head);
    c->next = malloc((n > 0 ? (size_t)n : 1) * sizeof *c->next);
    c->cx = malloc((n > 0 ? (size_t)n : 1) * sizeof *c->cx);
    c->cy = malloc((n > 0 ? (size_t)n : 1) * sizeof *c->cy);
    if (!c->head || !c->next || !c->cx || !c->cy) {
        cells_destroy(c);
        return -1;
    }
    for (size_t b = 0; b < buckets; ++b)
        c->head[b] = -1;
    return 0;
}

void cells_destroy(cells *c)
{
    free(c->head);
    free(c->next);
    free(c->cx);
    free(c->cy);
    c->head = c->next = c->cx = c->cy = NULL;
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

static size_t bucket(const cells *c, int cx, int cy)
{
    return (size_t)(apf_cell_hash(cx, cy) & c->mask);
}

void cells_insert(cells *c, int i, const double *q)
{
    cells_coords(c, q, &c->cx[i], &c->cy[i]);
    size_t b = bucket(c, c->cx[i], c->cy[i]);
    c->next[i] = c->head[b];
    c->head[b] = i;
}

int cells_first(const cells *c, int cx, int cy) { return c->head[bucket(c, cx, cy)]; }
