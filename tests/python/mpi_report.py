"""tests/python's ending: every rank's problems gathered, rank 0 prints the test's line
("PREFIX, N problems on P ranks") and each problem with its rank, every rank exits 1 if
any rank found one."""
import sys


def finish(comm, problems, prefix):
    everyone = comm.allgather(problems)
    if comm.rank == 0:
        count = sum(len(p) for p in everyone)
        print(f"{prefix}, {count} problems on {comm.size} ranks")
        for rank, mine in enumerate(everyone):
            for p in mine:
                print(f"FAIL rank {rank}: {p}")
    sys.exit(1 if any(everyone) else 0)
