/* Generated robots (see layout.h). */
#define _XOPEN_SOURCE 700
#include "swarm/layout.h"

#include "base/diagnostics.h"
#include "base/params.h"
#include "base/util.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const double PI = 3.14159265358979323846;

/* ------------------------------------------------------------------------------------ */
/* splitmix64 and xoshiro256** (the published reference definitions, written anew)       */
/* ------------------------------------------------------------------------------------ */

static uint64_t rotl(uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }

void layout_rng_seed(layout_rng *rng, uint64_t seed)
{
    uint64_t state = seed;
    for (int i = 0; i < 4; ++i)
        rng->s[i] = apf_splitmix64(&state);
}

uint64_t layout_rng_next(layout_rng *rng)
{
    uint64_t *s = rng->s;
    uint64_t result = rotl(s[1] * 5, 7) * 9;
    uint64_t t = s[1] << 17;
    s[2] ^= s[0];
    s[3] ^= s[1];
    s[1] ^= s[2];
    s[0] ^= s[3];
    s[2] ^= t;
    s[3] = rotl(s[3], 45);
    return result;
}

double layout_rng_uniform(layout_rng *rng) { return (double)(layout_rng_next(rng) >> 11) * 0x1.0p-53; }

/* ------------------------------------------------------------------------------------ */
/* Layouts                                                                               */
/* ------------------------------------------------------------------------------------ */

apf_index layout_count(const apf_layout *layout)
{
    if (layout->kind == LAYOUT_GRID) /* rows, cols <= APF_ROBOTS_MAX: their product may not fit */
        return layout->cols > 0 && layout->rows > APF_ROBOTS_MAX / layout->cols ? APF_ROBOTS_MAX + 1
                                                                                 : layout->rows * layout->cols;
    return layout->kind == LAYOUT_FILE ? -1 : layout->count;
}

void layout_position(const apf_layout *g, apf_index k, double q[2])
{
    if (g->kind == LAYOUT_GRID) {
        apf_index row = k / g->cols, col = k % g->cols;
        q[0] = g->origin[0] + (double)col * g->spacing;
        q[1] = g->origin[1] + (double)row * g->spacing;
    } else {
        double a = g->angle + 2 * PI * (double)k / (double)g->count;
        q[0] = g->center[0] + g->radius * cos(a);
        q[1] = g->center[1] + g->radius * sin(a);
    }
}

void layout_position_3d(const apf_layout *g, apf_index k, double q[3])
{
    if (g->kind == LAYOUT_GRID) { /* layers of rows x cols: robot k = (layer rows + row) cols + col */
        apf_index plane = g->rows * g->cols;
        layout_position(g, k % plane, q);
        q[2] = g->origin[2] + (double)(k / plane) * g->spacing;
    } else { /* the polygon in the plane z = center z */
        layout_position(g, k, q);
        q[2] = g->center[2];
    }
}

double layout_centre_z(const apf_params *p)
{
    const apf_layout *l = &p->layout;
    double z = l->kind == LAYOUT_GRID ? l->origin[2] + 0.5 * (double)(l->layers - 1) * l->spacing : l->center[2];
    return z + p->start_offset[2];
}

void layout_start_move(const apf_params *p, const double centroid[2], double q[2])
{
    const double a = p->start_rotation;
    if (a != 0) {
        const double c = cos(a), s = sin(a), cx = centroid[0], cy = centroid[1];
        double x = q[0] - cx, y = q[1] - cy;
        q[0] = cx + (c * x - s * y);
        q[1] = cy + (s * x + c * y);
    }
    if (p->start_offset[0] != 0 || p->start_offset[1] != 0) { /* x + 0 would turn -0 into +0 */
        q[0] += p->start_offset[0];
        q[1] += p->start_offset[1];
    }
}

void layout_sum_positions(double sum[2], const double *first, size_t stride, long count)
{
    const char *at = (const char *)first;
    for (long k = 0; k < count; ++k, at += stride) {
        const double *q = (const double *)at;
        sum[0] += q[0];
        sum[1] += q[1];
    }
}

apf_index layout_checked_count(const apf_params *p, const char *source, diagnostics *diag)
{
    const apf_layout *g = &p->layout;
    apf_index count = layout_count(g);
    if (g->kind == LAYOUT_GRID && count > APF_ROBOTS_MAX) {
        diagnostics_add_at(diag, source, g->head.line, "robots",
                           "a grid of %ld x %ld is more than %" PRId64 " robots, the most apfsim runs", g->rows,
                           g->cols, APF_ROBOTS_MAX);
        return -1;
    }
    if (count < 1 || count > APF_ROBOTS_MAX) {
        diagnostics_add_at(diag, source, g->head.line, "robots",
                           "the layout gives %" PRId64 " robots: expected 1 to %" PRId64, count, APF_ROBOTS_MAX);
        return -1;
    }
    return count;
}

int layout_whole_check(const apf_params *p, const char *source, apf_index count, diagnostics *diag)
{
    if (count <= APF_WHOLE_ROBOTS_MAX) return 0;
    diagnostics_add_at(diag, source, p->layout.head.line, "robots",
                       "%" PRId64 " robots, more than the %" PRId64 " of a swarm every rank holds whole; a grid, "
                       "polygon, random or file layout with formation.edges of type \"radius\" or \"nearest\" "
                       "and simulation.exchange other than \"allgather\" is spread over the ranks instead (up to %"
                       PRId64 " robots)",
                       count, APF_WHOLE_ROBOTS_MAX, APF_ROBOTS_MAX);
    return -1;
}

static int allocate(apf_params *p, long count, const char *source, diagnostics *diag)
{
    if (layout_whole_check(p, source, count, diag) != 0) return -1;
    p->robots = calloc((size_t)count, sizeof *p->robots);
    if (!p->robots) {
        diagnostics_add_at(diag, source, p->layout.head.line, "robots", "out of memory (%ld robots)", count);
        return -1;
    }
    p->n_robots = count;
    const apf_layout *layout = &p->layout;
    for (long k = 0; k < count; ++k) {
        apf_robot *robot = &p->robots[k];
        snprintf(robot->name, sizeof robot->name, "r%ld", k);
        robot->velocity[0] = layout->velocity[0];
        robot->velocity[1] = layout->velocity[1];
        robot->mass = layout->mass;
        robot->body_radius = layout->body_radius;
        robot->model = layout->model;
        robot->line = layout->head.line;
    }
    return 0;
}

static int make_grid(apf_params *p, const char *source, diagnostics *diag)
{
    apf_index count = layout_checked_count(p, source, diag);
    if (count < 0 || allocate(p, count, source, diag) != 0) return -1;
    for (long k = 0; k < count; ++k)
        layout_position(&p->layout, k, p->robots[k].position);
    return 0;
}

/* The z components of a 3-D layout's count robots (params->robots_z, the layout's velocity
 * z): 0, or -1 with the problem in diag. */
static int allocate_z(apf_params *p, apf_index count, const char *source, diagnostics *diag)
{
    p->robots_z = calloc((size_t)(count > 0 ? count : 1), sizeof *p->robots_z);
    if (!p->robots_z) {
        diagnostics_add_at(diag, source, p->layout.head.line, "robots", "out of memory (%" PRId64 " robots)", count);
        return -1;
    }
    for (apf_index k = 0; k < count; ++k)
        p->robots_z[k].velocity = p->layout.velocity[2];
    return 0;
}

/* A 3-D grid or polygon (simulation.dimension = 3): robot k at layout_position_3d, its z
 * in params->robots_z. A whole swarm (a spread one's robots: parallel/spread_block.c). */
static int make_closed_form_3d(apf_params *p, const char *source, diagnostics *diag)
{
    const apf_layout *g = &p->layout;
    apf_index count = layout_checked_count(p, source, diag);
    if (count < 0) return -1;
    if (g->kind == LAYOUT_GRID && g->layers > APF_WHOLE_ROBOTS_MAX / count) {
        diagnostics_add_at(diag, source, g->head.line, "robots.layers",
                           "a grid of %ld x %ld x %ld is more than the %" PRId64 " robots of a whole swarm (3-D)",
                           g->rows, g->cols, g->layers, APF_WHOLE_ROBOTS_MAX);
        return -1;
    }
    if (g->kind == LAYOUT_GRID) count *= g->layers;
    if (allocate(p, (long)count, source, diag) != 0 || allocate_z(p, count, source, diag) != 0) return -1;
    for (apf_index k = 0; k < count; ++k) {
        double q[3];
        layout_position_3d(g, k, q);
        p->robots[k].position[0] = q[0];
        p->robots[k].position[1] = q[1];
        p->robots_z[k].position = q[2];
    }
    return 0;
}

static int make_polygon(apf_params *p, const char *source, diagnostics *diag)
{
    const apf_layout *g = &p->layout;
    if (layout_checked_count(p, source, diag) < 0 || allocate(p, g->count, source, diag) != 0) return -1;
    for (long k = 0; k < g->count; ++k)
        layout_position(g, k, p->robots[k].position);
    return 0;
}

/* ------------------------------------------------------------------------------------ */
/* The random layout, tile by tile (README: the same robots on any number of ranks)      */
/* ------------------------------------------------------------------------------------ */

static int compare_remainders(const void *a, const void *b)
{
    const long *x = a, *y = b; /* (remainder, tile): larger remainders first, then lower tiles */
    if (x[0] != y[0]) return x[0] > y[0] ? -1 : 1;
    return (x[1] > y[1]) - (x[1] < y[1]);
}

/* The sample points of a tile inside the disc (its weight). */
static long tile_weight(const apf_layout *g, const layout_tiles *tiles, long tx, long ty)
{
    const double R = g->radius, cx = g->center[0], cy = g->center[1], T = tiles->side, step = T / LAYOUT_TILE_SAMPLES;
    const double x0 = tiles->x0 + (double)tx * T, y0 = tiles->y0 + (double)ty * T;
    long weight = 0;
    for (int j = 0; j < LAYOUT_TILE_SAMPLES; ++j)
        for (int i = 0; i < LAYOUT_TILE_SAMPLES; ++i) {
            double ex = x0 + (i + 0.5) * step - cx, ey = y0 + (j + 0.5) * step - cy;
            weight += ex * ex + ey * ey <= R * R;
        }
    return weight;
}

/* tiles->first[0 .. count) holds each tile's weight (its sample points in the region):
 * each becomes the tile's first robot, the counts shared out by the largest remainders.
 * Returns 0, or -1 (memory; the tiles destroyed). */
static int share_out(const apf_layout *g, layout_tiles *tiles, long count)
{
    long(*remainders)[2] = malloc(((size_t)count + 1) * sizeof *remainders);
    if (!remainders) {
        layout_tiles_destroy(tiles);
        return -1;
    }
    long total = 0; /* sample points in the region over all tiles; count x weight < 2^63 */
    for (long t = 0; t < count; ++t)
        total += tiles->first[t];
    long given = 0;
    for (long t = 0; t < count; ++t) { /* largest remainders: the counts sum to count */
        long share = total > 0 ? g->count * tiles->first[t] / total : 0;
        /* a tile without sample points in the region gets none (the leftover is below the
           number of tiles with some) */
        remainders[t][0] = total > 0 && tiles->first[t] > 0 ? g->count * tiles->first[t] % total : -1;
        remainders[t][1] = t;
        tiles->first[t] = share;
        given += share;
    }
    qsort(remainders, (size_t)count, sizeof *remainders, compare_remainders);
    for (long k = 0; k < g->count - given; ++k)
        tiles->first[remainders[k][1]]++;
    free(remainders);
    long start = 0; /* counts -> each tile's first robot */
    for (long t = 0; t <= count; ++t) {
        long c = t < count ? tiles->first[t] : 0;
        tiles->first[t] = start;
        start += c;
    }
    return 0;
}

int layout_tiles_plan(const apf_layout *g, layout_tiles *tiles)
{
    memset(tiles, 0, sizeof *tiles);
    const double R = g->radius, N = (double)g->count;
    double wide = fmax(g->min_separation, sqrt(LAYOUT_TILE_ROBOTS * PI * R * R / N));
    double across = floor(2 * R / wide);
    tiles->m = across >= 1 ? (long)fmin(across, 65536) : 1; /* 2^32 tiles at most */
    tiles->side = 2 * R / (double)tiles->m;
    tiles->x0 = g->center[0] - R;
    tiles->y0 = g->center[1] - R;
    tiles->dimension = 2;
    long count = tiles->m * tiles->m;
    tiles->first = malloc(((size_t)count + 1) * sizeof *tiles->first);
    if (!tiles->first) return -1;
    for (long t = 0; t < count; ++t)
        tiles->first[t] = tile_weight(g, tiles, t % tiles->m, t / tiles->m);
    return share_out(g, tiles, count);
}

void layout_tiles_destroy(layout_tiles *tiles)
{
    free(tiles->first);
    memset(tiles, 0, sizeof *tiles);
}

int layout_tile_color(const layout_tiles *tiles, long t)
{
    if (tiles->dimension == 3) /* the parities of (tx, ty, tz) */
        return (int)(t % tiles->m % 2 + 2 * (t / tiles->m % tiles->m % 2) + 4 * (t / (tiles->m * tiles->m) % 2));
    return (int)(t % tiles->m % 2 + 2 * (t / tiles->m % 2));
}

long layout_tile_count(const layout_tiles *tiles)
{
    return tiles->dimension == 3 ? tiles->m * tiles->m * tiles->m : tiles->m * tiles->m;
}

int layout_tile_colors(const layout_tiles *tiles) { return tiles->dimension == 3 ? 8 : 4; }

/* The sample points of a 3-D tile inside the region (its weight): all of a box's; a ball's
 * tile wholly inside (its farthest corner within R) or wholly outside (its nearest point
 * beyond R) is known without its samples, the ones the surface crosses are counted. */
static long tile_weight_3d(const apf_layout *g, const layout_tiles *tiles, long tx, long ty, long tz)
{
    const long all = (long)LAYOUT_TILE_SAMPLES * LAYOUT_TILE_SAMPLES * LAYOUT_TILE_SAMPLES;
    if (g->region == REGION_BOX) return all;
    const double R = g->radius, T = tiles->side, step = T / LAYOUT_TILE_SAMPLES;
    const double lo[3] = {tiles->x0 + (double)tx * T, tiles->y0 + (double)ty * T, tiles->z0 + (double)tz * T};
    double near2 = 0, far2 = 0;
    for (int a = 0; a < 3; ++a) {
        double below = g->center[a] - lo[a], above = lo[a] + T - g->center[a]; /* the centre's distances to the faces */
        double near = below < 0 ? -below : above < 0 ? -above : 0, far = fmax(fabs(below), fabs(above));
        near2 += near * near;
        far2 += far * far;
    }
    if (far2 <= R * R) return all;
    if (near2 > R * R) return 0;
    long weight = 0;
    for (int k = 0; k < LAYOUT_TILE_SAMPLES; ++k)
        for (int j = 0; j < LAYOUT_TILE_SAMPLES; ++j)
            for (int i = 0; i < LAYOUT_TILE_SAMPLES; ++i) {
                double ex = lo[0] + (i + 0.5) * step - g->center[0], ey = lo[1] + (j + 0.5) * step - g->center[1];
                double ez = lo[2] + (k + 0.5) * step - g->center[2];
                weight += ex * ex + ey * ey + ez * ez <= R * R;
            }
    return weight;
}

int layout_tiles_plan_3d(const apf_layout *g, layout_tiles *tiles)
{
    memset(tiles, 0, sizeof *tiles);
    const double R = g->radius, N = (double)g->count;
    const double volume = g->region == REGION_BOX ? 8 * R * R * R : 4.0 / 3.0 * PI * R * R * R;
    double wide = fmax(g->min_separation, cbrt(LAYOUT_TILE_ROBOTS * volume / N));
    double across = floor(2 * R / wide);
    tiles->m = across >= 1 ? (long)fmin(across, 1024) : 1; /* 2^30 tiles at most */
    tiles->side = 2 * R / (double)tiles->m;
    tiles->x0 = g->center[0] - R;
    tiles->y0 = g->center[1] - R;
    tiles->z0 = g->center[2] - R;
    tiles->dimension = 3;
    const long m = tiles->m, count = m * m * m;
    tiles->first = malloc(((size_t)count + 1) * sizeof *tiles->first);
    if (!tiles->first) return -1;
    for (long t = 0; t < count; ++t)
        tiles->first[t] = tile_weight_3d(g, tiles, t % m, t / m % m, t / (m * m));
    return share_out(g, tiles, count);
}

/* layout_tile_place in 3-D: tile t's robots (3 doubles each) in its cube, within the ball
 * (region "ball"), min_separation from the robots before them in the tile and from its 26
 * neighbours' placed before (earlier colours). */
static long tile_place_3d(const apf_layout *g, const layout_tiles *tiles, long t, layout_tile_robots robots_of,
                          void *context, double *xyz)
{
    const long m = tiles->m, tile[3] = {t % m, t / m % m, t / (m * m)}, n = tiles->first[t + 1] - tiles->first[t];
    const double R = g->radius, T = tiles->side, d = g->min_separation, d2 = d * d, *c = g->center;
    const double corner[3] = {tiles->x0, tiles->y0, tiles->z0};
    const double lo[3] = {corner[0] + (double)tile[0] * T, corner[1] + (double)tile[1] * T,
                          corner[2] + (double)tile[2] * T};
    const bool ball = g->region != REGION_BOX;
    const double *near_xyz[26];
    long near_count[26], near_tiles = 0;
    double near_box[26][6]; /* a neighbour's cube grown by d: a candidate outside is farther than d */
    for (long dz = -1; dz <= 1 && d > 0; ++dz)
        for (long dy = -1; dy <= 1; ++dy)
            for (long dx = -1; dx <= 1; ++dx) {
                const long other[3] = {tile[0] + dx, tile[1] + dy, tile[2] + dz};
                if ((dx == 0 && dy == 0 && dz == 0) || other[0] < 0 || other[1] < 0 || other[2] < 0 ||
                    other[0] >= m || other[1] >= m || other[2] >= m)
                    continue;
                long count = 0;
                const double *placed = robots_of(context, (other[2] * m + other[1]) * m + other[0], &count);
                if (!placed || count == 0) continue;
                near_xyz[near_tiles] = placed;
                near_count[near_tiles] = count;
                for (int a = 0; a < 3; ++a) {
                    near_box[near_tiles][a] = corner[a] + (double)other[a] * T - d;
                    near_box[near_tiles][3 + a] = corner[a] + (double)other[a] * T + T + d;
                }
                ++near_tiles;
            }
    layout_rng rng;
    layout_rng_seed(&rng, (uint64_t)g->seed + APF_SPLITMIX_GAMMA * (uint64_t)(t + 1));
    for (long k = 0; k < n; ++k) {
        long attempts = 0;
        for (;;) {
            if (attempts++ == LAYOUT_RANDOM_ATTEMPTS) return k;
            double x = lo[0] + T * layout_rng_uniform(&rng);
            double y = lo[1] + T * layout_rng_uniform(&rng);
            double z = lo[2] + T * layout_rng_uniform(&rng);
            double ex = x - c[0], ey = y - c[1], ez = z - c[2];
            if (ball && ex * ex + ey * ey + ez * ez > R * R) continue;
            bool near = false;
            for (long j = 0; j < k && d > 0 && !near; ++j) {
                double fx = x - xyz[3 * j], fy = y - xyz[3 * j + 1], fz = z - xyz[3 * j + 2];
                near = fx * fx + fy * fy + fz * fz < d2;
            }
            for (long b = 0; b < near_tiles && !near; ++b) {
                const double *box = near_box[b];
                if (x < box[0] || y < box[1] || z < box[2] || x > box[3] || y > box[4] || z > box[5]) continue;
                for (long j = 0; j < near_count[b] && !near; ++j) {
                    const double *q = near_xyz[b] + 3 * j;
                    double fx = x - q[0], fy = y - q[1], fz = z - q[2];
                    near = fx * fx + fy * fy + fz * fz < d2;
                }
            }
            if (near) continue;
            xyz[3 * k] = x;
            xyz[3 * k + 1] = y;
            xyz[3 * k + 2] = z;
            break;
        }
    }
    return n;
}

long layout_tile_place(const apf_layout *g, const layout_tiles *tiles, long t, layout_tile_robots robots_of,
                       void *context, double *xy)
{
    if (tiles->dimension == 3) return tile_place_3d(g, tiles, t, robots_of, context, xy);
    const long m = tiles->m, tx = t % m, ty = t / m, n = tiles->first[t + 1] - tiles->first[t];
    const double R = g->radius, cx = g->center[0], cy = g->center[1], T = tiles->side;
    const double x0 = tiles->x0 + (double)tx * T, y0 = tiles->y0 + (double)ty * T, d = g->min_separation, d2 = d * d;
    /* the neighbours placed before (earlier colours) */
    const double *near_xy[9];
    long near_count[9], near_tiles = 0;
    double near_box[9][4];
    for (long dy = -1; dy <= 1 && d > 0; ++dy)
        for (long dx = -1; dx <= 1; ++dx) {
            long nx = tx + dx, ny = ty + dy;
            if ((dx == 0 && dy == 0) || nx < 0 || ny < 0 || nx >= m || ny >= m) continue;
            long count = 0;
            const double *placed = robots_of(context, ny * m + nx, &count);
            if (!placed || count == 0) continue;
            near_xy[near_tiles] = placed;
            near_count[near_tiles] = count;
            double bx = tiles->x0 + (double)nx * T, by = tiles->y0 + (double)ny * T;
            near_box[near_tiles][0] = bx - d, near_box[near_tiles][1] = by - d;
            near_box[near_tiles][2] = bx + T + d, near_box[near_tiles][3] = by + T + d;
            ++near_tiles;
        }
    layout_rng rng;
    layout_rng_seed(&rng, (uint64_t)g->seed + APF_SPLITMIX_GAMMA * (uint64_t)(t + 1));
    for (long k = 0; k < n; ++k) {
        long attempts = 0;
        for (;;) {
            if (attempts++ == LAYOUT_RANDOM_ATTEMPTS) return k;
            double x = x0 + T * layout_rng_uniform(&rng);
            double y = y0 + T * layout_rng_uniform(&rng);
            double ex = x - cx, ey = y - cy;
            if (ex * ex + ey * ey > R * R) continue;
            bool near = false;
            for (long j = 0; j < k && d > 0 && !near; ++j) {
                double fx = x - xy[2 * j], fy = y - xy[2 * j + 1];
                near = fx * fx + fy * fy < d2;
            }
            for (long b = 0; b < near_tiles && !near; ++b) {
                const double *box = near_box[b];
                if (x < box[0] || y < box[1] || x > box[2] || y > box[3]) continue; /* farther than d */
                for (long j = 0; j < near_count[b] && !near; ++j) {
                    double fx = x - near_xy[b][2 * j], fy = y - near_xy[b][2 * j + 1];
                    near = fx * fx + fy * fy < d2;
                }
            }
            if (near) continue;
            xy[2 * k] = x;
            xy[2 * k + 1] = y;
            break;
        }
    }
    return n;
}

void layout_random_failure(const apf_params *p, const char *source, long placed, diagnostics *diag)
{
    const apf_layout *g = &p->layout;
    double d = g->min_separation;
    if (p->dimension == 3) { /* random close packing fills about 64 % of the volume with balls of diameter d */
        bool box = g->region == REGION_BOX;
        double volume = box ? 8 * g->radius * g->radius * g->radius : 4.0 / 3.0 * PI * pow(g->radius, 3);
        diagnostics_add_at(diag, source, g->head.line, "robots",
                           "layout \"random\" placed only %ld of %ld robots: %d candidates in a row were "
                           "outside the %s or closer than min_separation = %g to a placed robot (a %s of %s %g "
                           "holds roughly %.0f robots at that separation; enlarge radius or reduce count or "
                           "min_separation)",
                           placed, g->count, LAYOUT_RANDOM_ATTEMPTS, box ? "box" : "ball", d, box ? "box" : "ball",
                           box ? "half-side" : "radius", g->radius, d > 0 ? 0.64 * volume / (PI * d * d * d / 6) : 0.0);
        return;
    }
    diagnostics_add_at(diag, source, g->head.line, "robots",
                       "layout \"random\" placed only %ld of %ld robots: %d candidates in a row were "
                       "outside the disc or closer than min_separation = %g to a placed robot (a disc "
                       "of radius %g holds roughly %.0f robots at that separation; enlarge radius or "
                       "reduce count or min_separation)",
                       placed, g->count, LAYOUT_RANDOM_ATTEMPTS, d, g->radius,
                       d > 0 ? 0.9069 * g->radius * g->radius / (0.25 * d * d) : 0.0);
}

/* The whole swarm's tiles on one rank: robots of tile t at xy + 2 first[t]. */
typedef struct whole_tiles {
    const layout_tiles *tiles;
    const double *xy;
    const long *placed; /* per tile: 0 until placed */
    size_t stride;      /* doubles a robot: 2, 3-D 3 */
} whole_tiles;

static const double *whole_robots_of(void *context, long t, long *count)
{
    const whole_tiles *w = context;
    *count = w->placed[t];
    return w->xy + w->stride * (size_t)w->tiles->first[t];
}

/* The random layout, whole: the tiles of each colour in order (4 colours of m^2 tiles in
 * the plane, 8 of m^3 in 3-D: layout_tile_colors, layout_tile_count). */
static int make_random(apf_params *p, const char *source, diagnostics *diag)
{
    const apf_layout *g = &p->layout;
    const int d = p->dimension == 3 ? 3 : 2;
    if (layout_checked_count(p, source, diag) < 0 || allocate(p, g->count, source, diag) != 0 ||
        (d == 3 && allocate_z(p, g->count, source, diag) != 0))
        return -1;
    layout_tiles tiles = {0};
    double *q = malloc((size_t)d * (size_t)g->count * sizeof *q);
    long *placed = NULL;
    if (!q || (d == 3 ? layout_tiles_plan_3d(g, &tiles) : layout_tiles_plan(g, &tiles)) != 0 ||
        !(placed = calloc((size_t)layout_tile_count(&tiles), sizeof *placed))) {
        diagnostics_add_at(diag, source, g->head.line, "robots", "out of memory (%ld robots)", g->count);
        free(q);
        if (tiles.first) layout_tiles_destroy(&tiles);
        return -1;
    }
    whole_tiles whole = {&tiles, q, placed, (size_t)d};
    long done = 0, count = layout_tile_count(&tiles);
    int status = 0;
    for (int color = 0; color < layout_tile_colors(&tiles) && status == 0; ++color)
        for (long t = 0; t < count && status == 0; ++t) {
            if (layout_tile_color(&tiles, t) != color) continue;
            long n = tiles.first[t + 1] - tiles.first[t];
            long got = layout_tile_place(g, &tiles, t, whole_robots_of, &whole, q + (size_t)d * (size_t)tiles.first[t]);
            placed[t] = got;
            done += got;
            if (got < n) {
                layout_random_failure(p, source, done, diag);
                status = -1;
            }
        }
    for (long k = 0; k < g->count && status == 0; ++k) {
        p->robots[k].position[0] = q[(size_t)d * (size_t)k];
        p->robots[k].position[1] = q[(size_t)d * (size_t)k + 1];
        if (d == 3) p->robots_z[k].position = q[3 * (size_t)k + 2];
    }
    free(q);
    free(placed);
    layout_tiles_destroy(&tiles);
    return status;
}

/* ------------------------------------------------------------------------------------ */
/* The CSV file                                                                          */
/* ------------------------------------------------------------------------------------ */

/* z and vz last: a 2-D file knows the first six only */
enum { COLUMN_NAME, COLUMN_X, COLUMN_Y, COLUMN_VX, COLUMN_VY, COLUMN_MASS, COLUMN_Z, COLUMN_VZ, COLUMN_COUNT = LAYOUT_CSV_COLUMNS };
static const char *const column_names[COLUMN_COUNT] = {"name", "x", "y", "vx", "vy", "mass", "z", "vz"};

/* The next field of a line, trimmed of blanks; *cursor moves past its comma. */
static char *next_field(char **cursor, bool *more)
{
    char *field = *cursor, *comma = strchr(field, ',');
    *more = comma != NULL;
    if (comma) {
        *comma = '\0';
        *cursor = comma + 1;
    } else {
        *cursor = field + strlen(field);
    }
    while (*field == ' ' || *field == '\t')
        ++field;
    size_t length = strlen(field);
    while (length > 0 && (field[length - 1] == ' ' || field[length - 1] == '\t'))
        field[--length] = '\0';
    return field;
}

static void file_path(const apf_params *p, char *path, size_t size)
{
    const char *given = p->layout.path;
    const char *slash = strrchr(p->config_path, '/');
    if (given[0] == '/' || !slash)
        snprintf(path, size, "%s", given);
    else
        snprintf(path, size, "%.*s/%s", (int)(slash - p->config_path), p->config_path, given);
}

/* A line (without its '\n') is blank when only blanks remain once one '\r' is cut. */
static bool blank_line(const char *line, size_t length)
{
    if (length > 0 && line[length - 1] == '\r') --length;
    for (size_t i = 0; i < length; ++i)
        if (line[i] != ' ' && line[i] != '\t') return false;
    return true;
}

/* Bytes [begin, end) of the file into text (room for end - begin + 1: NUL-terminated). */
static int read_range(FILE *file, long begin, long end, char *text)
{
    size_t n = (size_t)(end - begin);
    if (fseeko(file, (off_t)begin, SEEK_SET) != 0 || fread(text, 1, n, file) != n) return -1;
    text[n] = '\0';
    return 0;
}

static void cannot_read(const apf_params *p, const char *source, const char *path, int error, diagnostics *diag)
{
    diagnostics_add_at(diag, source, p->layout.head.line, "robots.path", "cannot read the robots file %s: %s", path,
                       strerror(error ? error : EIO));
}

static int parse_header(layout_csv *csv, char *line, diagnostics *diag)
{
    const bool space = csv->dimension == 3;
    const int known = space ? COLUMN_COUNT : COLUMN_Z; /* the plane's file has no z, vz */
    int column_of[COLUMN_COUNT];
    for (int c = 0; c < COLUMN_COUNT; ++c)
        column_of[c] = -1;
    bool more = true;
    for (char *cursor = line; more;) {
        char *field = next_field(&cursor, &more);
        int c = 0;
        while (c < known && strcmp(field, column_names[c]) != 0)
            ++c;
        if (c == known || column_of[c] >= 0 || csv->n_columns == known) {
            diagnostics_add(diag, "%s:1: expected a header of the columns %s (each once), got \"%s\" as column %d",
                            csv->path,
                            space ? "name,x,y,z and optionally vx,vy,vz,mass (simulation.dimension = 3)"
                                  : "name,x,y and optionally vx,vy,mass",
                            field, csv->n_columns + 1);
            return -1;
        }
        column_of[c] = csv->n_columns;
        csv->columns[csv->n_columns++] = c;
    }
    bool velocity_all_or_none = (column_of[COLUMN_VX] < 0) == (column_of[COLUMN_VY] < 0) &&
                                (!space || (column_of[COLUMN_VX] < 0) == (column_of[COLUMN_VZ] < 0));
    if (column_of[COLUMN_NAME] < 0 || column_of[COLUMN_X] < 0 || column_of[COLUMN_Y] < 0 ||
        (space && column_of[COLUMN_Z] < 0) || !velocity_all_or_none) {
        diagnostics_add(diag, "%s:1: expected a header with the columns %s", csv->path,
                        space ? "name, x, y and z (and vx, vy and vz together; simulation.dimension = 3)"
                              : "name, x and y (and vx with vy)");
        return -1;
    }
    return 0;
}

int layout_csv_open(const apf_params *p, const char *source, layout_csv *csv, diagnostics *diag)
{
    memset(csv, 0, sizeof *csv);
    csv->dimension = p->dimension == 3 ? 3 : 2;
    file_path(p, csv->path, sizeof csv->path);
    errno = 0;
    csv->file = fopen(csv->path, "rb");
    bool readable = csv->file && fseeko(csv->file, 0, SEEK_END) == 0 && (csv->size = (long)ftello(csv->file)) >= 0 &&
                    fseeko(csv->file, 0, SEEK_SET) == 0;
    char *line = NULL;
    size_t capacity = 0;
    ssize_t length = readable ? getline(&line, &capacity, csv->file) : -1;
    if (readable && length < 0) {
        readable = !ferror(csv->file); /* at the end: an empty file, an empty header */
        length = 0;
    }
    int status = -1;
    if (!readable) {
        cannot_read(p, source, csv->path, errno, diag);
    } else if (memchr(line ? line : "", '\0', (size_t)length)) {
        diagnostics_add_at(diag, source, p->layout.head.line, "robots.path", "%s: not a text file", csv->path);
    } else {
        csv->header_end = (long)length;
        char empty[1] = "", *header = line ? line : empty;
        if (length > 0 && header[length - 1] == '\n') header[--length] = '\0';
        if (length > 0 && header[length - 1] == '\r') header[--length] = '\0';
        status = parse_header(csv, header, diag);
    }
    free(line);
    if (status != 0) layout_csv_close(csv);
    return status;
}

void layout_csv_close(layout_csv *csv)
{
    if (csv->file) fclose(csv->file);
    csv->file = NULL;
}

int layout_csv_line_start(const layout_csv *csv, const apf_params *p, const char *source, long at, long *start,
                          diagnostics *diag)
{
    if (at <= csv->header_end) {
        *start = csv->header_end;
        return 0;
    }
    char chunk[4097];
    for (long from = at - 1; from < csv->size;) {
        long n = csv->size - from < 4096 ? csv->size - from : 4096;
        errno = 0;
        if (read_range(csv->file, from, from + n, chunk) != 0) {
            cannot_read(p, source, csv->path, errno, diag);
            return -1;
        }
        const char *newline = memchr(chunk, '\n', (size_t)n);
        if (newline) {
            *start = from + (long)(newline - chunk) + 1;
            return 0;
        }
        from += n;
    }
    *start = csv->size;
    return 0;
}

char *layout_csv_read(const layout_csv *csv, const apf_params *p, const char *source, long begin, long end,
                      diagnostics *diag)
{
    char *text = malloc((size_t)(end - begin) + 1);
    if (!text) {
        diagnostics_add_at(diag, source, p->layout.head.line, "robots", "out of memory (%ld bytes of %s)",
                           end - begin, csv->path);
        return NULL;
    }
    errno = 0;
    if (read_range(csv->file, begin, end, text) != 0) {
        cannot_read(p, source, csv->path, errno, diag);
    } else if (memchr(text, '\0', (size_t)(end - begin))) {
        diagnostics_add_at(diag, source, p->layout.head.line, "robots.path", "%s: not a text file", csv->path);
    } else {
        return text;
    }
    free(text);
    return NULL;
}

void layout_csv_count(const char *text, size_t length, long *rows, long *newlines)
{
    *rows = *newlines = 0;
    for (const char *line = text, *end = text + length; line < end;) {
        const char *newline = memchr(line, '\n', (size_t)(end - line));
        size_t n = newline ? (size_t)(newline - line) : (size_t)(end - line);
        *rows += !blank_line(line, n);
        *newlines += newline != NULL;
        line += n + 1;
    }
}

long layout_csv_rows_up_to(const layout_csv *csv, long wanted)
{
    if (fseeko(csv->file, (off_t)csv->header_end, SEEK_SET) != 0) return -1;
    char *line = NULL;
    size_t capacity = 0;
    long rows = 0;
    ssize_t length;
    while (rows < wanted && (length = getline(&line, &capacity, csv->file)) >= 0) {
        if (length > 0 && line[length - 1] == '\n') --length;
        rows += !blank_line(line, (size_t)length);
    }
    bool failed = ferror(csv->file);
    free(line);
    return failed ? -1 : rows;
}

/* One row into robot (the layout's velocity and mass unless columns); false if bad (its
 * message in diag). */
static bool parse_row(const layout_csv *csv, const apf_layout *g, char *line, long number, apf_robot *robot,
                      apf_robot_z *robot_z, diagnostics *diag)
{
    const int n_columns = csv->n_columns;
    double unused_z[2];
    robot->velocity[0] = g->velocity[0];
    robot->velocity[1] = g->velocity[1];
    if (robot_z) *robot_z = (apf_robot_z){.velocity = g->velocity[2]};
    robot->mass = g->mass;
    robot->body_radius = g->body_radius;
    robot->model = g->model;
    robot->line = (int)number;
    int fields = 0;
    bool more = true;
    for (char *cursor = line; more;) {
        char *field = next_field(&cursor, &more);
        if (fields == n_columns) {
            fields++;
            break;
        }
        int c = csv->columns[fields++];
        if (c == COLUMN_NAME) {
            if (strlen(field) >= APF_NAME_MAX || !params_name_is_safe(field)) {
                diagnostics_add(diag, "%s:%ld: name: expected 1 to %d letters, digits, '_', '-' or '.', got \"%s\"",
                                csv->path, number, APF_NAME_MAX - 1, field);
                return false;
            }
            memcpy(robot->name, field, strlen(field) + 1);
            continue;
        }
        char *end;
        errno = 0;
        double value = strtod(field, &end);
        if (end == field || *end || !isfinite(value) || (c == COLUMN_MASS && !(value > 0))) {
            diagnostics_add(diag, "%s:%ld: %s: expected %s, got \"%s\"", csv->path, number, column_names[c],
                            c == COLUMN_MASS ? "a number > 0" : "a finite number", field);
            return false;
        }
        double *slot[] = {[COLUMN_X] = &robot->position[0], [COLUMN_Y] = &robot->position[1],
                          [COLUMN_VX] = &robot->velocity[0], [COLUMN_VY] = &robot->velocity[1],
                          [COLUMN_MASS] = &robot->mass,
                          [COLUMN_Z] = robot_z ? &robot_z->position : &unused_z[0],
                          [COLUMN_VZ] = robot_z ? &robot_z->velocity : &unused_z[1]};
        *slot[c] = value;
    }
    if (fields != n_columns) {
        bool many = fields > n_columns;
        diagnostics_add(diag, "%s:%ld: expected %d comma-separated fields (as the header), got %s%d", csv->path,
                        number, n_columns, many ? "more than " : "", many ? n_columns : fields);
        return false;
    }
    return true;
}

long layout_csv_parse_3d(const layout_csv *csv, const apf_layout *g, char *text, size_t length, long first_line,
                         long first_index, apf_robot *robot, apf_robot_z *robot_z, long *n_out, diagnostics *diag)
{
    long errors = 0, n = 0, number = first_line - 1;
    for (char *line = text, *end_of_line; line < text + length; line = end_of_line + 1) {
        ++number;
        end_of_line = memchr(line, '\n', (size_t)(text + length - line));
        if (!end_of_line) end_of_line = text + length;
        *end_of_line = '\0';
        if (blank_line(line, (size_t)(end_of_line - line))) continue;
        if (end_of_line > line && end_of_line[-1] == '\r') end_of_line[-1] = '\0';
        if (first_index + n >= APF_ROBOTS_MAX) {
            diagnostics_add(diag, "%s:%ld: more than %" PRId64 " robots", csv->path, number, APF_ROBOTS_MAX);
            ++errors;
            break;
        }
        if (!parse_row(csv, g, line, number, &robot[n], robot_z ? &robot_z[n] : NULL, diag) && ++errors >= LAYOUT_CSV_REPORTS) {
            diagnostics_add(diag, "%s: stopped after %ld bad lines", csv->path, errors);
            break;
        }
        ++n;
    }
    *n_out = n;
    return errors;
}

long layout_csv_parse(const layout_csv *csv, const apf_layout *g, char *text, size_t length, long first_line,
                      long first_index, apf_robot *robot, long *n_out, diagnostics *diag)
{
    return layout_csv_parse_3d(csv, g, text, length, first_line, first_index, robot, NULL, n_out, diag);
}

void layout_csv_absolute(apf_params *p, const layout_csv *csv)
{
    /* run.cfg lives elsewhere: it names the file by its absolute path, so a rerun finds it */
    char *absolute = realpath(csv->path, NULL);
    if (absolute && strlen(absolute) < sizeof p->layout.path) memcpy(p->layout.path, absolute, strlen(absolute) + 1);
    free(absolute);
}

int layout_file_has_rows(apf_params *p, const char *source, long wanted, diagnostics *diag)
{
    layout_csv csv;
    if (layout_csv_open(p, source, &csv, diag) != 0) return -1;
    errno = 0;
    long rows = layout_csv_rows_up_to(&csv, wanted);
    if (rows < 0) cannot_read(p, source, csv.path, errno, diag);
    layout_csv_close(&csv);
    return rows < 0 ? -1 : rows >= wanted;
}

static int make_file(apf_params *p, const char *source, diagnostics *diag)
{
    layout_csv csv;
    if (layout_csv_open(p, source, &csv, diag) != 0) return -1;
    char *text = layout_csv_read(&csv, p, source, csv.header_end, csv.size, diag);
    int status = -1;
    long rows = 0, newlines = 0, n = 0;
    size_t length = (size_t)(csv.size - csv.header_end);
    if (text) layout_csv_count(text, length, &rows, &newlines);
    if (text && layout_whole_check(p, source, rows, diag) != 0) {
        free(text);
        layout_csv_close(&csv);
        return -1;
    }
    if (text && !(p->robots = calloc((size_t)rows + 1, sizeof *p->robots)))
        diagnostics_add_at(diag, source, p->layout.head.line, "robots", "out of memory (%ld rows)", rows);
    if (text && p->robots && csv.dimension == 3 && !(p->robots_z = calloc((size_t)rows + 1, sizeof *p->robots_z))) {
        diagnostics_add_at(diag, source, p->layout.head.line, "robots", "out of memory (%ld rows)", rows);
        free(p->robots);
        p->robots = NULL;
    }
    if (text && p->robots) {
        long errors = layout_csv_parse_3d(&csv, &p->layout, text, length, 2, 0, p->robots, p->robots_z, &n, diag);
        layout_csv_absolute(p, &csv);
        if (errors == 0 && n == 0) {
            diagnostics_add(diag, "%s: expected at least one robot after the header", csv.path);
            ++errors;
        }
        p->n_robots = n;
        status = errors ? -1 : 0;
    }
    free(text);
    layout_csv_close(&csv);
    return status;
}

int layout_generate(apf_params *params, const char *source, diagnostics *diag)
{
    free(params->robots);
    params->robots = NULL;
    free(params->robots_z);
    params->robots_z = NULL;
    params->n_robots = 0;
    switch (params->layout.kind) {
    case LAYOUT_GRID:
        return params->dimension == 3 ? make_closed_form_3d(params, source, diag) : make_grid(params, source, diag);
    case LAYOUT_POLYGON:
        return params->dimension == 3 ? make_closed_form_3d(params, source, diag) : make_polygon(params, source, diag);
    case LAYOUT_RANDOM:
        return make_random(params, source, diag);
    default:
        return make_file(params, source, diag);
    }
}
