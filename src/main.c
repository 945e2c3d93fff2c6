/* apfsim: the program (program/program.h) with nothing added. */
#include "program/program.h"

#include <stddef.h>

int main(int argc, char **argv) { return program_main(argc, argv, NULL, NULL); }
