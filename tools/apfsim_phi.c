/* apfsim_phi CONFIG: reads "x y" lines from stdin, prints "x y phi" (%.17g) per line,
 * with the run's own potential code (phi = 1 outside free space for the navigation
 * function). The plotting tests use it to check their numpy potential. */
#include "config/config.h"
#include "model/potential.h"

#include <stdio.h>

int main(int argc, char **argv)
{
    if (argc != 2) {
        fprintf(stderr, "usage: apfsim_phi CONFIG < points   (lines \"x y\"; prints \"x y phi\")\n");
        return 2;
    }
    diagnostics diag;
    diagnostics_init(&diag);
    apf_params params;
    int status = config_load(argv[1], NULL, 0, &params, &diag);
    if (status != 0) {
        diagnostics_print(&diag, stderr);
        diagnostics_destroy(&diag);
        params_destroy(&params);
        return 1;
    }
    diagnostics_destroy(&diag);
    potential pot;
    if (potential_init(&pot, &params) != 0) {
        fprintf(stderr, "apfsim_phi: out of memory\n");
        params_destroy(&params);
        return 1;
    }
    double q[2];
    int fields;
    while ((fields = scanf("%lf %lf", &q[0], &q[1])) == 2)
        printf("%.17g %.17g %.17g\n", q[0], q[1], potential_phi(&pot, q));
    if (fields != EOF) {
        fprintf(stderr, "apfsim_phi: expected lines of two numbers \"x y\"\n");
        status = 1;
    }
    potential_destroy(&pot);
    params_destroy(&params);
    return status;
}
