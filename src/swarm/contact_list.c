/* The contact search's candidate pairs (see contact_list.h). */
#include "swarm/contact_list.h"

#include "model/contact.h"
#include "swarm/cells.h"

#include <stdlib.h>

static int append(contact_list *list, int u, int v)
{
    if (list->n_pairs == list->capacity) {
        long capacity = list->capacity > 0 ? 2 * list->capacity : 256;
        int(*grown)[2] = realloc(list->pair, (size_t)capacity * sizeof *grown);
        if (!grown) return -1;
        list->pair = grown;
        list->capacity = capacity;
    }
    list->pair[list->n_pairs][0] = u;
    list->pair[list->n_pairs++][1] = v;
    return 0;
}

int contact_list_build(contact_list *list, int n, int n_owned, const apf_index *index, const double *q,
                       const double *r, double cut, double cell)
{
    list->n_pairs = 0;
    if (n == 0) return 0;
    double x0 = q[0], y0 = q[1];
    for (int k = 1; k < n; ++k)
        x0 = q[2 * k] < x0 ? q[2 * k] : x0, y0 = q[2 * k + 1] < y0 ? q[2 * k + 1] : y0;
    cells c;
    if (cells_init(&c, n, x0, y0, cell) != 0) return -1;
    for (int k = 0; k < n; ++k)
        cells_insert(&c, k, q + 2 * k);
    int status = 0;
    for (int u = 0; u < n_owned && status == 0; ++u)
        for (int dx = -1; dx <= 1; ++dx)
            for (int dy = -1; dy <= 1; ++dy) {
                int cx = c.cx[u] + dx, cy = c.cy[u] + dy;
                for (int v = cells_first(&c, cx, cy); v >= 0 && status == 0; v = cells_next(&c, v))
                    if (cells_in(&c, v, cx, cy) && index[u] < index[v] &&
                        contact_separation(q + 2 * u, r[u], q + 2 * v, r[v]) < cut)
                        status = append(list, u, v);
            }
    cells_destroy(&c);
    return status;
}

void contact_list_destroy(contact_list *list)
{
    free(list->pair);
    list->pair = NULL;
    list->n_pairs = list->capacity = 0;
}
