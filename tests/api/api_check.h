/* The API tests' frame: MPI started and ended as exchange.c does it under the sanitizers,
 * and a failed condition counted and named on stderr with the rank. */
#ifndef APFSIM_TESTS_API_CHECK_H
#define APFSIM_TESTS_API_CHECK_H

#include <mpi.h>
#include <stdio.h>
#if defined(__SANITIZE_ADDRESS__)
#include <sanitizer/lsan_interface.h>
#endif

static int failures, rank;

static void check(const char *what, int ok)
{
    if (!ok) {
        ++failures;
        fprintf(stderr, "rank %d: FAIL: %s\n", rank, what);
    }
}

/* MPI_Init with its own allocations untracked (they are MPI's, as exchange_start leaves
 * them), and this process's rank. */
static void api_test_init(int *argc, char ***argv)
{
#if defined(__SANITIZE_ADDRESS__)
    __lsan_disable();
#endif
    MPI_Init(argc, argv);
#if defined(__SANITIZE_ADDRESS__)
    __lsan_enable();
#endif
    MPI_Comm_rank(MPI_COMM_WORLD, &rank);
}

/* The failures summed over the ranks ("NAME: N failures" on rank 0's stdout), the leak
 * check before MPI_Finalize (after it Open MPI's unloaded components leave allocations of
 * no module that tests/lsan.supp could name), MPI_Finalize. Returns the sum. */
static int api_test_end(const char *name)
{
    int all = 0;
    MPI_Allreduce(&failures, &all, 1, MPI_INT, MPI_SUM, MPI_COMM_WORLD);
    if (rank == 0) printf("%s: %d failures\n", name, all);
#if defined(__SANITIZE_ADDRESS__)
    __lsan_do_leak_check();
#endif
    MPI_Finalize();
    return all;
}

#endif
