/* The arithmetic of robot-robot contact (see contact.h). */
#include "model/contact.h"

#include <stdlib.h>

static int compare_pairs(const void *x, const void *y)
{
    const contact_pair *p = x, *q = y;
    if (p->a != q->a) return p->a < q->a ? -1 : 1;
    if (p->b != q->b) return p->b < q->b ? -1 : 1;
    return 0;
}

void contact_pairs_sort(contact_pair *pairs, long n)
{
    if (n > 1) qsort(pairs, (size_t)n, sizeof *pairs, compare_pairs);
}

long contact_entries(const contact_pair *before, long n_before, const contact_pair *now, long n_now)
{
    long entered = 0, k = 0;
    for (long m = 0; m < n_now; ++m) {
        while (k < n_before && compare_pairs(&before[k], &now[m]) < 0)
            ++k;
        if (k == n_before || compare_pairs(&before[k], &now[m]) != 0) ++entered;
    }
    return entered;
}
