"""shapebreeder: breed vertex-shader deformations of 3D models with interactive GP."""

import os

# One BLAS thread per process, set before numpy loads: the engine's matrix
# products are small, so threads only add overhead, and a server already runs a
# process per core.  On a loaded 2-core machine a guided step took 1-2 s of wall
# time with OpenBLAS's threads and 0.3-0.4 s without (docs/design-notes.md).
for _name in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_name, "1")

__version__ = "0.1.0"
