/* A cell list over a hash table: points binned into square cells (cubes in 3-D) of a given
 * size, cells found through a hash of their integer coordinates, so that memory is
 * O(points) however far apart the points are. The plane's functions take (cx, cy); a list
 * made by cells_init_3d takes the _3d ones (cz is NULL in the plane). */
#ifndef APFSIM_CELLS_H
#define APFSIM_CELLS_H

#include <stddef.h>

typedef struct cells {
    double x0, y0, z0, inverse; /* cell (i, j, k) holds x0 + [i, i + 1) / inverse, likewise y, z */
    size_t mask;                /* buckets - 1, a power of two */
    int *head;                  /* per bucket: first point, -1: none */
    int *next;                  /* per point: next point of its bucket */
    int *cx, *cy, *cz;          /* per point: its cell (cz: 3-D lists only, else NULL) */
} cells;

/* Room for n points; origin (x0, y0), cells of side size > 0. Returns 0 or -1 (memory). */
int cells_init(cells *c, int n, double x0, double y0, double size);
/* The same in R^3: origin (x0, y0, z0), cubes of side size. */
int cells_init_3d(cells *c, int n, double x0, double y0, double z0, double size);
void cells_destroy(cells *c);
void cells_coords(const cells *c, const double *q, int *cx, int *cy);
void cells_coords_3d(const cells *c, const double *q, int *cx, int *cy, int *cz);
/* Bins point i at q (x, y; x, y, z in a 3-D list). */
void cells_insert(cells *c, int i, const double *q);
/* The points of the bucket of cell (cx, cy) (or (cx, cy, cz)): may hold other cells'
 * points too (check cells_in / cells_in_3d). */
int cells_first(const cells *c, int cx, int cy);
int cells_first_3d(const cells *c, int cx, int cy, int cz);
static inline int cells_next(const cells *c, int i) { return c->next[i]; }
static inline int cells_in(const cells *c, int i, int cx, int cy) { return c->cx[i] == cx && c->cy[i] == cy; }
static inline int cells_in_3d(const cells *c, int i, int cx, int cy, int cz)
{
    return c->cx[i] == cx && c->cy[i] == cy && c->cz[i] == cz;
}

#endif
