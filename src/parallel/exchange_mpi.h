/* The MPI communicator behind an apf_comm, for the one adapter that must hand it to a
 * library (SUNDIALS' NVECTOR_PARALLEL, integrator_arkode.c). Everything else talks to
 * other ranks through exchange.h. */
#ifndef APFSIM_EXCHANGE_MPI_H
#define APFSIM_EXCHANGE_MPI_H

#include "parallel/exchange.h"

#include <mpi.h>

MPI_Comm exchange_mpi_comm(const apf_comm *c);

#endif
