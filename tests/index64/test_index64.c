/* Global indices above 2^31 (apf_index, params.h) through the pure functions a spread
 * swarm of that size runs on, without building one: grid and polygon positions and r<k>
 * names of robot 3 x 10^9 and 2^32 + 7, partition_block and partition_block_owner over
 * 5 x 10^9 robots on 1024 ranks, and Hilbert keys of a 10^5 x 10^5 grid. The references
 * are computed here on their own: the grid's row and column and the block sizes are
 * written out (worked by hand), the Hilbert distance is Wikipedia's xy2d, the polygon's
 * angle is taken from the fraction k / N written in decimal. Any of these narrowed to int
 * on the way (an index cast back, a 32-bit product) gives other numbers. */
#include "base/params.h"
#include "swarm/layout.h"
#include "swarm/partition.h"

#include "../unit/check.h"

#include <math.h>
#include <stdint.h>
#include <string.h>

static const double PI = 3.14159265358979323846;

/* A 10^5 x 10^5 grid of spacing 0.5 from (1.25, -3), spread (no robot list). */
static apf_params grid_params(void)
{
    apf_params p;
    memset(&p, 0, sizeof p);
    p.spread = true;
    p.layout.head.given = true;
    p.layout.kind = LAYOUT_GRID;
    p.layout.rows = 100000;
    p.layout.cols = 100000;
    p.layout.spacing = 0.5;
    p.layout.origin[0] = 1.25;
    p.layout.origin[1] = -3;
    p.n_robots = (apf_index)100000 * 100000;
    return p;
}

static void test_grid(void)
{
    apf_params p = grid_params();
    check(layout_count(&p.layout) == INT64_C(10000000000), "a 10^5 x 10^5 grid counts 10^10 robots (got %" PRId64 ")",
          layout_count(&p.layout));
    /* k = 3000012345: row 30000, column 12345; k = 2^32 + 7 = 4294967303: row 42949,
     * column 67303 */
    const struct {
        apf_index k;
        double row, col;
        const char *name;
    } cases[] = {{INT64_C(3000012345), 30000, 12345, "r3000012345"},
                 {INT64_C(4294967303), 42949, 67303, "r4294967303"},
                 {INT64_C(9999999999), 99999, 99999, "r9999999999"}};
    for (size_t c = 0; c < sizeof cases / sizeof *cases; ++c) {
        double q[2];
        layout_position(&p.layout, cases[c].k, q);
        double x = 1.25 + 0.5 * cases[c].col, y = -3 + 0.5 * cases[c].row;
        check(q[0] == x && q[1] == y, "grid robot %" PRId64 " at (%.17g, %.17g), expected (%.17g, %.17g)", cases[c].k,
              q[0], q[1], x, y);
        char buffer[APF_NAME_MAX];
        const char *name = params_robot_name(&p, cases[c].k, buffer);
        check(name && strcmp(name, cases[c].name) == 0, "grid robot %" PRId64 " named %s, expected %s", cases[c].k,
              name ? name : "(null)", cases[c].name);
    }
}

static void test_polygon(void)
{
    apf_layout g;
    memset(&g, 0, sizeof g);
    g.kind = LAYOUT_POLYGON;
    g.count = INT64_C(5000000000);
    g.radius = 2;
    g.center[0] = 10;
    g.center[1] = -1;
    g.angle = 0.25;
    /* robot 3000000001 of 5 x 10^9: the fraction 0.6000000002 of the full turn */
    double q[2];
    layout_position(&g, INT64_C(3000000001), q);
    double a = 0.25 + 2 * PI * 0.6000000002;
    double x = 10 + 2 * cos(a), y = -1 + 2 * sin(a);
    check(fabs(q[0] - x) < 1e-12 && fabs(q[1] - y) < 1e-12,
          "polygon robot 3000000001 of 5e9 at (%.17g, %.17g), expected (%.17g, %.17g)", q[0], q[1], x, y);
}

static void test_blocks(void)
{
    /* 5000000003 = 1024 x 4882812 + 515: ranks 0 .. 514 hold 4882813, the others 4882812 */
    const apf_index n = INT64_C(5000000003), base = 4882812;
    const int size = 1024, extra = 515;
    apf_index next = 0;
    int bad_first = 0, bad_count = 0, bad_owner = 0;
    for (int r = 0; r < size; ++r) {
        apf_index first, count;
        partition_block(n, size, r, &first, &count);
        bad_first += first != next;
        bad_count += count != base + (r < extra ? 1 : 0);
        bad_owner += partition_block_owner(n, size, first) != r || partition_block_owner(n, size, first + count - 1) != r;
        next = first + count;
    }
    check(bad_first == 0, "5e9 robots on 1024 ranks: %d blocks do not start where the one before ends", bad_first);
    check(bad_count == 0, "5e9 robots on 1024 ranks: %d blocks of the wrong size", bad_count);
    check(next == n, "5e9 robots on 1024 ranks: the blocks add up to %" PRId64 ", expected %" PRId64, next, n);
    check(bad_owner == 0, "5e9 robots on 1024 ranks: %d blocks whose first or last robot has another owner",
          bad_owner);
    check(partition_block_owner(n, size, 0) == 0, "robot 0's owner is rank 0");
    check(partition_block_owner(n, size, n - 1) == size - 1, "robot N - 1's owner is rank 1023 (got %d)",
          partition_block_owner(n, size, n - 1));
    /* the first robot of rank 515, the first of the short blocks: 515 x 4882813 */
    check(partition_block_owner(n, size, INT64_C(2514648695)) == 515 &&
              partition_block_owner(n, size, INT64_C(2514648694)) == 514,
          "robot 2514648695 begins rank 515's block");
}

/* Wikipedia's "Hilbert curve" xy2d, with rot: the distance of cell (x, y) of an n x n grid. */
static void rot(uint64_t n, uint64_t *x, uint64_t *y, uint64_t rx, uint64_t ry)
{
    if (ry == 0) {
        if (rx == 1) {
            *x = n - 1 - *x;
            *y = n - 1 - *y;
        }
        uint64_t t = *x;
        *x = *y;
        *y = t;
    }
}

static uint64_t xy2d(uint64_t n, uint64_t x, uint64_t y)
{
    uint64_t d = 0;
    for (uint64_t s = n / 2; s > 0; s /= 2) {
        uint64_t rx = (x & s) > 0, ry = (y & s) > 0;
        d += s * s * ((3 * rx) ^ ry);
        rot(n, &x, &y, rx, ry);
    }
    return d;
}

static void test_hilbert(void)
{
    /* the grid of spacing 1 from (0, 0): robot (col, row) in cell floor(col s), s =
     * (2^20 - 1) / 99999 */
    const double low[2] = {0, 0}, high[2] = {99999, 99999};
    double scale = partition_hilbert_scale(low, high);
    const uint64_t n = UINT64_C(1) << 20;
    const double cell_scale = (double)(n - 1) / 99999;
    check(scale == cell_scale, "the Hilbert scale of a 10^5 grid is (2^20 - 1) / 99999 (got %.17g)", scale);
    const double points[][2] = {{0, 0}, {99999, 0}, {99999, 99999}, {0, 99999}, {12345, 67890}, {70001, 2}, {50000, 50000}};
    int above_32_bits = 0;
    for (size_t k = 0; k < sizeof points / sizeof *points; ++k) {
        uint64_t key = partition_hilbert_key(low, scale, points[k]);
        uint64_t expected = xy2d(n, (uint64_t)(points[k][0] * cell_scale), (uint64_t)(points[k][1] * cell_scale));
        check(key == expected, "the Hilbert key of (%g, %g) is %" PRIu64 ", expected %" PRIu64, points[k][0],
              points[k][1], key, expected);
        above_32_bits += key > UINT32_MAX;
    }
    check(xy2d(n, n - 1, 0) == n * n - 1, "the reference curve ends at the cell (2^20 - 1, 0)");
    check(above_32_bits >= 4, "the keys go past 32 bits (%d of 7 did)", above_32_bits);
}

int main(void)
{
    test_grid();
    test_polygon();
    test_blocks();
    test_hilbert();
    return check_report("test_index64");
}
