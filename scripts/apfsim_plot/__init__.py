"""apfsim_plot: reading apfsim runs (text or HDF5) and drawing their figures.

    python -m apfsim_plot COMMAND ...     (COMMAND: trajectories, formation, potential,
                                           animate, compare, energy; --help on each)

Modules: reader (open_run: both output formats, lazy HDF5 reads; read_diagnostics:
diagnostics.dat), params (the resolved configuration, no defaults of its own), model
(phi, clearances, extents), scene (the shared plane drawing), cli (errors, warnings,
output checks), and one module per command.
"""

__version__ = "0.1.0"
