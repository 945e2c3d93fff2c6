/* Generated robots (robots = { layout = ...; }): grid, polygon, random disc, CSV file; in
 * 3-D (simulation.dimension = 3) the grid with layers, the polygon in the plane z = center
 * z, random in a ball or a cube, a CSV file with a z column (their z in params->robots_z).
 * Robots are named r<k> (file: the names in the file) and numbered in the order given in
 * README's configuration reference. The random layout uses xoshiro256** (Blackman and
 * Vigna) seeded through splitmix64, both written from their published definitions, so
 * the same seed gives the same robots on every machine. */
#ifndef APFSIM_LAYOUT_H
#define APFSIM_LAYOUT_H

#include "base/diagnostics.h"
#include "base/params.h"

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

/* Candidates drawn for one robot of the random layout before it is declared unplaceable. */
enum { LAYOUT_RANDOM_ATTEMPTS = 100000 };

/* Fills params->robots (n_robots) from params->layout. source names the config file for
 * messages; a file layout's path is relative to params->config_path's directory.
 * Returns 0, or -1 with every problem in diag. */
int layout_generate(apf_params *params, const char *source, diagnostics *diag);

/* The layout's robot count (-1 for a file: known once read). */
apf_index layout_count(const apf_layout *layout);
/* The count of a grid, polygon or random layout, checked against 1 .. APF_ROBOTS_MAX:
 * the count, or -1 with the problem in diag. */
apf_index layout_checked_count(const apf_params *params, const char *source, diagnostics *diag);
/* Whether count robots fit a whole swarm (APF_WHOLE_ROBOTS_MAX): 0, or -1 with a message
 * naming the limit and the spread layouts in diag. */
int layout_whole_check(const apf_params *params, const char *source, apf_index count, diagnostics *diag);
/* Robot k's position of a closed-form layout, before start = { ... }. */
void layout_position(const apf_layout *layout, apf_index k, double q[2]);
/* The same in 3-D (grid with layers, polygon in the plane z = center z): q = (x, y, z). */
void layout_position_3d(const apf_layout *layout, apf_index k, double q[3]);
/* The z of a 3-D layout's centre (grid: the middle of its layers; polygon, random: center
 * z), moved by start.offset: a robot's offset goal is potential.target + (q0 - centre). */
double layout_centre_z(const apf_params *params);
/* start = { offset; rotation; } on one position: turned by start_rotation about centroid
 * (the robots' mean position, summed in index order; unused when the rotation is 0), then
 * moved by start_offset. */
void layout_start_move(const apf_params *params, const double centroid[2], double q[2]);
/* Adds count positions to sum[0..1] in order, the first at first, each stride bytes after
 * the one before (a field of an array of structs): start's centroid is the sum of the
 * robots' positions in index order over their count, whether one rank sums them all or
 * each rank its block after the ranks below it (the same additions either way). */
void layout_sum_positions(double sum[2], const double *first, size_t stride, long count);

/* The CSV file layout in pieces a rank can run on its part of the file (parallel/spread.c
 * reads a byte range on each rank; make_file reads it whole through the same pieces). */
enum { LAYOUT_CSV_COLUMNS = 8, LAYOUT_CSV_REPORTS = 20 /* bad lines reported, then it stops */ };
typedef struct layout_csv {
    char path[2 * APF_PATH_MAX]; /* as opened (relative to the configuration's folder): messages */
    FILE *file;
    long size;                   /* bytes */
    long header_end;             /* the byte after line 1 (and its '\n') */
    int n_columns;
    int dimension;               /* 3: the columns z (and vz) of a 3-D run */
    int columns[LAYOUT_CSV_COLUMNS]; /* the column (name, x, y, vx, vy, mass, z, vz) of each field */
} layout_csv;
/* Opens params->layout.path and reads line 1, the header (every rank reads it itself: it
 * is small). Returns 0, or -1 with the problem in diag (nothing to close then). */
int layout_csv_open(const apf_params *params, const char *source, layout_csv *csv, diagnostics *diag);
void layout_csv_close(layout_csv *csv);
/* The start of the first line at or after byte at: after the first '\n' at or after
 * at - 1, and never before the rows (header_end); size if none. Reads from at - 1 to that
 * '\n' only. 0, or -1 with the problem in diag. */
int layout_csv_line_start(const layout_csv *csv, const apf_params *params, const char *source, long at, long *start,
                          diagnostics *diag);
/* Bytes [begin, end) of the file, NUL-terminated, to free; NULL with the problem in diag
 * (unreadable, out of memory, or not text). */
char *layout_csv_read(const layout_csv *csv, const apf_params *params, const char *source, long begin, long end,
                      diagnostics *diag);
/* The robots (non-blank lines) and the '\n's of text[0 .. length). */
void layout_csv_count(const char *text, size_t length, long *rows, long *newlines);
/* The rows of text[0 .. length) (whole lines, the first of them line first_line of the
 * file, its first robot the file's robot first_index): robot[] gets them in order (room
 * for layout_csv_count's rows; the layout's velocity and mass unless columns), *n how
 * many; messages "PATH:LINE: ..." in diag, up to LAYOUT_CSV_REPORTS bad lines. Modifies
 * text. Returns the number of bad lines (0: every row made). */
long layout_csv_parse(const layout_csv *csv, const apf_layout *layout, char *text, size_t length, long first_line,
                      long first_index, apf_robot *robot, long *n, diagnostics *diag);
/* The same for a 3-D file (header name,x,y,z[,vx,vy,vz,mass]): robot_z[] gets each row's
 * z and vz (the layout's velocity z unless a vz column), in step with robot[]. */
long layout_csv_parse_3d(const layout_csv *csv, const apf_layout *layout, char *text, size_t length, long first_line,
                         long first_index, apf_robot *robot, apf_robot_z *robot_z, long *n, diagnostics *diag);
/* Up to wanted rows counted from the start (-1 if unreadable). */
long layout_csv_rows_up_to(const layout_csv *csv, long wanted);
/* params->layout.path becomes the file's absolute path (run.cfg lives elsewhere). */
void layout_csv_absolute(apf_params *params, const layout_csv *csv);
/* Whether the file has at least wanted rows (read up to them only: a spread swarm's
 * test): 1 or 0, or -1 with the problem in diag (unreadable file, bad header). */
int layout_file_has_rows(apf_params *params, const char *source, long wanted, diagnostics *diag);

/* The random layout, tile by tile (README): the square around the disc in m x m tiles of
 * side at least min_separation, about LAYOUT_TILE_ROBOTS robots each; tile t's count by
 * its share of LAYOUT_TILE_SAMPLES^2 sample points in the disc (largest remainders), its
 * robots numbered after the tiles before it, placed in four colours so that a tile sees
 * only its own stream and its neighbours of earlier colours: any rank can make any tile.
 * In 3-D the same over the cube around the ball (or the cube itself, region "box"): m^3
 * tiles, LAYOUT_TILE_SAMPLES^3 sample points each, eight colours, 26 neighbours, 3
 * doubles a robot. */
enum { LAYOUT_TILE_ROBOTS = 64, LAYOUT_TILE_SAMPLES = 16 };
typedef struct layout_tiles {
    long m;            /* tiles per side; tile t = ty m + tx (3-D: (tz m + ty) m + tx) */
    double side;       /* T = 2 radius / m */
    double x0, y0, z0; /* the corner of tile 0: center - radius (z0: 3-D) */
    int dimension;     /* 2, or 3: cubes */
    long *first;       /* m^2 (3-D: m^3) + 1: the index of each tile's first robot; owned */
} layout_tiles;
/* Returns 0, or -1 when out of memory. The plane's tiles; layout_tiles_plan_3d: cubes. */
int layout_tiles_plan(const apf_layout *layout, layout_tiles *tiles);
int layout_tiles_plan_3d(const apf_layout *layout, layout_tiles *tiles);
/* The number of tiles (m^2, 3-D m^3) and of colours (4, 3-D 8). */
long layout_tile_count(const layout_tiles *tiles);
int layout_tile_colors(const layout_tiles *tiles);
void layout_tiles_destroy(layout_tiles *tiles);
/* 0 .. 3 (3-D 0 .. 7): tiles of colour c are placed after those of colours < c. */
int layout_tile_color(const layout_tiles *tiles, long t);
/* The robots placed in tile t so far (count of them), or NULL when none or not held. */
typedef const double *(*layout_tile_robots)(void *context, long t, long *count);
/* Places tile t's robots (2 per robot into xy, 3-D 3) against its neighbours' (robots_of):
 * returns how many it placed (all, or fewer when a robot found no place). */
long layout_tile_place(const apf_layout *layout, const layout_tiles *tiles, long t, layout_tile_robots robots_of,
                       void *context, double *xy);
/* The message of a random layout that could not place its robots (placed: how many were). */
void layout_random_failure(const apf_params *params, const char *source, long placed, diagnostics *diag);

/* The generator of the random layout, exposed for tests. */
typedef struct layout_rng {
    uint64_t s[4];
} layout_rng;
void layout_rng_seed(layout_rng *rng, uint64_t seed);
uint64_t layout_rng_next(layout_rng *rng);
/* A double uniform in [0, 1): the top 53 bits of the next output times 2^-53. */
double layout_rng_uniform(layout_rng *rng);

#endif
