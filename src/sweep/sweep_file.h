/* A sweep file (apfsim --sweep SWEEP): its settings as read and checked, and the members
 * they stand for (docs/sweeps.md). Reading and checks: sweep_file.c; the members (axes
 * combined, random keys drawn): sweep_members.c. No MPI, no files written. */
#ifndef APFSIM_SWEEP_FILE_H
#define APFSIM_SWEEP_FILE_H

#include "base/diagnostics.h"
#include "base/params.h"

#include <stdbool.h>
#include <stddef.h>

/* The most members a sweep may have: each holds a row in memory on rank 0 (a few hundred
 * bytes), and sweep.csv is rewritten whole at the end. */
#define SWEEP_MEMBERS_MAX 1000000L

enum { SWEEP_KEY_MAX = 256, SWEEP_AXES_MAX = 16 };

typedef enum { SWEEP_KEEP_NONE, SWEEP_KEEP_SUMMARY, SWEEP_KEEP_ALL } sweep_keep;
typedef enum { SWEEP_PRODUCT, SWEEP_ZIP } sweep_combine;
typedef enum { SWEEP_LIST, SWEEP_LINEAR, SWEEP_LOG } sweep_spacing;

/* A key that varies: a setting of the run, as --set names it. */
typedef struct sweep_key {
    char key[SWEEP_KEY_MAX];
    int kind;  /* CONFIG_KEY_NUMBER, CONFIG_KEY_WHOLE or CONFIG_KEY_PAIR (config.h: a vector) */
    int width; /* numbers per value: 1, or the base's dimension for a vector ([x, y] or [x, y, z]) */
    int line;  /* of its group in the sweep file */
} sweep_key;

typedef struct sweep_axis {
    sweep_key k;
    int spacing;    /* sweep_spacing: values as listed, or from .. to in count steps */
    double from, to;
    long count;     /* values */
    double *values; /* count x width, owned */
} sweep_axis;

typedef struct sweep_random {
    sweep_key k;
    double lower[3], upper[3]; /* each drawn uniformly in [lower, upper) */
} sweep_random;

typedef struct sweep_spec {
    char path[APF_PATH_MAX]; /* the sweep file */
    int n_axes;
    sweep_axis *axes; /* owned */
    int combine;      /* sweep_combine */
    long samples;     /* members per point of the axes */
    long seed;        /* of the random keys' draws */
    int n_random;
    sweep_random *random; /* owned */
    long ranks_per_member;
    int ranks_per_member_line;
    int keep; /* sweep_keep */
    double arrival_radius;
    long points;  /* points of the axes (1 without axes) */
    long members; /* points x samples */
    int columns;  /* varied numbers per member: the axes' widths, then the random keys' */
} sweep_spec;

/* Reads and checks the sweep file at path; every key is checked against base (the base
 * case, loaded: it tells which settings and list items exist). Returns 0, or -1 with every
 * problem in diag (file, line, key, what was expected); spec is then safe to destroy. */
int sweep_read(const char *path, const apf_params *base, sweep_spec *spec, diagnostics *diag);
void sweep_destroy(sweep_spec *spec);

/* ---- the members (sweep_members.c) ---- */

/* Member k's varied numbers, spec->columns of them: each axis's value (a pair as two),
 * then each random key's draw. Depends on the spec and k only (not on the ranks, the
 * order members run in, or a resume). */
void sweep_member_values(const sweep_spec *spec, long member, double *values);
/* The names of the columns, "key" or "key[0]" and "key[1]" for a pair, in that order:
 * column c's name into buffer. */
void sweep_column_name(const sweep_spec *spec, int column, char *buffer, size_t size);
/* The --set texts of member k ("key=value", "key=[x, y]"), one per varied key, each in
 * sets[i] (SWEEP_SET_MAX bytes). Numbers as %.17g (whole settings as integers), so they
 * read back to the same doubles. Returns how many. */
enum { SWEEP_SET_MAX = SWEEP_KEY_MAX + 96 };
int sweep_member_sets(const sweep_spec *spec, const double *values, char (*sets)[SWEEP_SET_MAX]);
/* A number as the table and the --set texts write it: %.17g, with ".0" added to a
 * whole-valued double (libconfig reads "1" as an integer); whole settings as integers. */
void sweep_format_number(double value, bool whole, char *buffer, size_t size);

/* The random numbers: SplitMix64 (Steele, Lea and Flood 2014) started from
 * mix(seed XOR mix(member + 1)); the draw j of a member is its stream's output j as
 * (z >> 11) 2^-53 in [0, 1). */
double sweep_uniform(long seed, long member, int draw);

#endif
