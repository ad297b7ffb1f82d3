"""stemsweep sweep: the case grid, MPI hand-out and gather, checkpoint, cube writer and the
command line.  Knows MPI and files, no physics (that is ``kernel``)."""
