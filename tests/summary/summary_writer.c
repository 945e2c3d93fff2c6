/* Writes DIR/summary.json (argv[1]) from a summary whose strings hold what JSON must escape
 * (quotes, backslashes, newlines, tabs, control characters, UTF-8, bytes that are not
 * UTF-8) and whose numbers include NaN and infinities; check_summary.py "strings" then
 * reads it with json.load. No MPI: summary.c only formats. */
#include "base/params.h"
#include "io/summary.h"

#include <math.h>
#include <stdio.h>

int main(int argc, char **argv)
{
    if (argc != 2) {
        fprintf(stderr, "usage: summary_writer DIR\n");
        return 2;
    }
    static const double per_rank[2] = {1.5, NAN};
    static const long calls[2] = {3, 4};
    summary sm = {.version = "0.1.0",
                  .config_path = "dir with \"quotes\"/back\\slash/tab\there.cfg",
                  .robots = 2,
                  .ranks = 2,
                  .integrator = "rk4",
                  .coupling = "stage",
                  .h = NAN,
                  .exit_status = 1,
                  .failure = APF_FAIL_COLLISION,
                  .reason = "line one\nline \"two\"\r\x01\x1f\x7f caf\xc3\xa9 \xe2\x82\xac \xf0\x9f\x99\x82 "
                            "bad \xff\xc3 overlong \xc0\xaf surrogate \xed\xa0\x80 end",
                  .steps_done = 5,
                  .steps_planned = 10,
                  .t_start = 0,
                  .t_reached = 0.5,
                  .t_end = 1,
                  .wall = INFINITY,
                  .steps_per_second = -INFINITY,
                  .centroid = {0.1, -0.0},
                  .edge_error = {true, NAN, 0, NULL, 0, 0},
                  .obstacle_clearance = {true, 0.25, 1, "r\"1", 3, 0.3},
                  .integrator_name = "rk4",
                  .integrator_line = "5 steps",
                  .output_format = OUTPUT_NONE,
                  .output_dir = argv[1]};
    for (int i = 0; i < TIMER_COUNT; ++i) {
        sm.timer[i] = (summary_spread){1.5, 1.5, 1.5, per_rank};
        sm.timer_calls[i] = 4;
        sm.timer_calls_per_rank[i] = calls;
    }
    sm.edge_names[0] = "a";
    sm.edge_names[1] = "b";
    return summary_write_json(&sm) == 0 ? 0 : 1;
}
