/* The command line: apfsim [options] CONFIG (see cli_print_usage). */
#ifndef APFSIM_CLI_H
#define APFSIM_CLI_H

#include <stdbool.h>
#include <stdio.h>

typedef struct cli_options {
    const char *config_path;
    const char *config_text;   /* the library API's configuration text in place of a file (NULL: none) */
    const char *config_source; /* the text's name in messages */
    const char *output_dir; /* -o DIR, or NULL */
    const char **overrides; /* --set KEY=VALUE, in order; owned array */
    int n_overrides;
    bool check; /* --check: validate and echo, run nothing */
    bool quiet; /* -q: no progress, no summary */
    bool overwrite;           /* --overwrite: replace an earlier run in the output directory */
    const char *restart_path; /* --restart CHECKPOINT: continue from it, or NULL */
    const char *sweep_path;   /* --sweep SWEEP: an ensemble of runs of CONFIG, or NULL */
    bool resume;              /* --resume: the sweep runs only the members missing from its table */
    bool no_files;            /* the library's apf_open_options.no_files: no directory, no file */
    /* the library API's controller (apf_open_options.controller), or NULL */
    const struct apf_controller_plugin *controller;
} cli_options;

typedef enum {
    CLI_RUN,        /* options parsed: go on */
    CLI_DONE,       /* --help or --version printed: exit 0 */
    CLI_USAGE_ERROR /* message printed: exit 2 */
} cli_status;

/* What cli_parse prints: nothing (the program's ranks but 0), its errors only (on
 * diagnostics_stream: the library's apf_open_args), or also --help's and --version's text
 * on stdout (the program's rank 0). */
typedef enum { CLI_SILENT, CLI_ERRORS, CLI_SPEAK } cli_voice;

/* Parses argv (permuting it, as getopt does), saying what voice allows. */
cli_status cli_parse(int argc, char **argv, cli_options *options, cli_voice voice);
void cli_destroy(cli_options *options);
void cli_print_usage(FILE *stream);

#endif
