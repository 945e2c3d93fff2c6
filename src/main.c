/* apfsim: the program (run/program.h), with the standard duties only. */
#include "run/program.h"

#include <stddef.h>

int main(int argc, char **argv) { return program_main(argc, argv, NULL, NULL); }
