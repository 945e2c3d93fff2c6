/* Command-line parsing (see cli.h). --help prints the settings table too. */
#define _POSIX_C_SOURCE 200809L
#include "config/cli.h"

#include "config/config.h"
#include "base/diagnostics.h"

#include <getopt.h>
#include <stdlib.h>
#include <string.h>

#ifndef APFSIM_VERSION
#define APFSIM_VERSION "unknown"
#endif

void cli_print_usage(FILE *stream)
{
    fputs("Usage: apfsim [options] CONFIG\n"
          "       mpirun -np P apfsim [options] CONFIG   (1 <= P <= number of robots)\n"
          "       apfsim [options] --restart CHECKPOINT [CONFIG]\n"
          "       mpirun -np P apfsim --sweep SWEEP CONFIG [-o DIR] [--set KEY=VALUE ...] [--overwrite | --resume]\n"
          "\n"
          "Simulates a robot formation moving through an artificial potential field to a\n"
          "target (docs/model.md). CONFIG is a libconfig file (see configs/).\n"
          "\n"
          "Options:\n"
          "  -o, --output DIR     write the results to DIR (overrides simulation.output_dir)\n"
          "  -s, --set KEY=VALUE  override one setting of CONFIG, e.g. --set simulation.steps=32000\n"
          "                       (repeatable; strings may be given bare: --set control.law=gradient;\n"
          "                       list items by index: --set robots[1].mass=2, "
          "potential.obstacles[0].radius=1)\n"
          "  -c, --check          validate CONFIG, print the resolved settings, run nothing\n"
          "  -q, --quiet          no progress and no text summary (errors are still printed;\n"
          "                       DIR/summary.json is still written)\n"
          "      --overwrite      replace an earlier run in the output directory (refused without it)\n"
          "      --restart CHECKPOINT\n"
          "                       continue the run saved in CHECKPOINT (DIR/checkpoint.bin), on any\n"
          "                       number of ranks; its data files are continued. Without CONFIG the\n"
          "                       configuration stored in the checkpoint is used, in the checkpoint's\n"
          "                       directory (--set and -o still apply); with CONFIG it must be the same\n"
          "      --sweep SWEEP    run the members of the sweep file SWEEP (docs/sweeps.md): CONFIG with the\n"
          "                       --sets, then each member's values; writes DIR/sweep.csv (a row per member),\n"
          "                       DIR/sweep.json and DIR/run.cfg\n"
          "      --resume         with --sweep: run only the members missing from DIR/sweep.csv\n"
          "  -h, --help           this text\n"
          "  -V, --version        the version\n"
          "\n"
          "Output (docs/output.md): DIR/Robot<name>.dat per robot (rows t x vx y vy), or\n"
          "DIR/trajectory.h5 + DIR/trajectory.xdmf (simulation.output_format = \"hdf5\"); DIR/run.cfg,\n"
          "DIR/diagnostics.dat, DIR/summary.json; DIR/checkpoint.bin every simulation.checkpoint_every\n"
          "steps and at a clean stop.\n"
          "Exit status: 0 success, 1 invalid configuration or failed run, 2 bad command line,\n"
          "128 + N stopped cleanly by signal N (SIGINT, SIGTERM; a second signal stops at once).\n"
          "\n"
          "Settings (key, default, meaning):\n",
          stream);
    config_print_schema(stream);
}

cli_status cli_parse(int argc, char **argv, cli_options *options, cli_voice voice)
{
    memset(options, 0, sizeof *options);
    options->overrides = calloc((size_t)argc + 1, sizeof *options->overrides);
    if (!options->overrides) return CLI_USAGE_ERROR;
    static const struct option long_options[] = {{"output", required_argument, NULL, 'o'},
                                                 {"set", required_argument, NULL, 's'},
                                                 {"check", no_argument, NULL, 'c'},
                                                 {"quiet", no_argument, NULL, 'q'},
                                                 {"help", no_argument, NULL, 'h'},
                                                 {"version", no_argument, NULL, 'V'},
                                                 {"overwrite", no_argument, NULL, 'W'},
                                                 {"restart", required_argument, NULL, 'R'},
                                                 {"sweep", required_argument, NULL, 'S'},
                                                 {"resume", no_argument, NULL, 'U'},
                                                 {NULL, 0, NULL, 0}};
    opterr = 0;
    optind = 1;
    int option;
    bool speak = voice != CLI_SILENT; /* the errors */
    while ((option = getopt_long(argc, argv, ":o:s:cqhV", long_options, NULL)) != -1) {
        switch (option) {
        case 'o':
            options->output_dir = optarg;
            break;
        case 's':
            options->overrides[options->n_overrides++] = optarg;
            break;
        case 'c':
            options->check = true;
            break;
        case 'q':
            options->quiet = true;
            break;
        case 'W':
            options->overwrite = true;
            break;
        case 'R':
            options->restart_path = optarg;
            break;
        case 'S':
            options->sweep_path = optarg;
            break;
        case 'U':
            options->resume = true;
            break;
        case 'h':
            if (voice == CLI_SPEAK) cli_print_usage(stdout);
            return CLI_DONE;
        case 'V':
            if (voice == CLI_SPEAK) printf("apfsim %s\n", APFSIM_VERSION);
            return CLI_DONE;
        case ':':
            if (speak)
                fprintf(diagnostics_stream(), "apfsim: option %s needs a value (see apfsim --help)\n", argv[optind - 1]);
            return CLI_USAGE_ERROR;
        default:
            if (speak) fprintf(diagnostics_stream(), "apfsim: unknown option %s (see apfsim --help)\n", argv[optind - 1]);
            return CLI_USAGE_ERROR;
        }
    }
    if (options->restart_path && optind == argc) return CLI_RUN; /* the checkpoint's configuration */
    if (optind != argc - 1) {
        if (speak)
            fprintf(diagnostics_stream(), "apfsim: %s (see apfsim --help)\n",
                    optind >= argc ? "expected a CONFIG file" : "expected exactly one CONFIG file");
        return CLI_USAGE_ERROR;
    }
    options->config_path = argv[optind];
    if (options->resume && !options->sweep_path) {
        if (speak) fprintf(diagnostics_stream(), "apfsim: --resume continues a sweep: it needs --sweep SWEEP (see apfsim --help)\n");
        return CLI_USAGE_ERROR;
    }
    if (options->resume && options->overwrite) {
        if (speak) fprintf(diagnostics_stream(), "apfsim: --resume keeps the table, --overwrite replaces it: give one (see apfsim --help)\n");
        return CLI_USAGE_ERROR;
    }
    return CLI_RUN;
}

void cli_destroy(cli_options *options)
{
    free(options->overrides);
    memset(options, 0, sizeof *options);
}
