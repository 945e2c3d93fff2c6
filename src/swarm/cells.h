/* A cell list over a hash table: points binned into square cells of a given size, cells
 * found through a hash of their integer coordinates, so that memory is O(points) however
 * far apart the points are. Internal to layout.c and graph.c. */
#ifndef APFSIM_CELLS_H
#define APFSIM_CELLS_H

#include <stddef.h>

typedef struct cells {
    double x0, y0, inverse; /* cell (i, j) holds x0 + [i, i + 1) / inverse, likewise y */
    size_t mask;            /* buckets - 1, a power of two */
    int *head;              /* per bucket: first point, -1: none */
    int *next;              /* per point: next point of its bucket */
    int *cx, *cy;           /* per point: its cell */
} cells;

/* Room for n points; origin (x0, y0), cells of side size > 0. Returns 0 or -1 (memory). */
int cells_init(cells *c, int n, double x0, double y0, double size);
void cells_destroy(cells *c);
void cells_coords(const cells *c, const double *q, int *cx, int *cy);
void cells_insert(cells *c, int i, const double *q);
/* The points of the bucket of cell (cx, cy): may hold other cells' points too (check
 * cells_in). */
int cells_first(const cells *c, int cx, int cy);
static inline int cells_next(const cells *c, int i) { return c->next[i]; }
static inline int cells_in(const cells *c, int i, int cx, int cy) { return c->cx[i] == cx && c->cy[i] == cy; }

#endif
