"""Analysis of stemsweep results cubes (and case series files); never runs the kernel.

Scripts (``python -m analysis.<name> CUBE.nc [options]``, each with --json and --plot):
groups, transitions, momentum, damage, figures, design.  Shared modules: cube (loading,
checks, flag decoding), cli (command line, errors), report (tables, JSON), plotting.
"""
