"""The robocue command line: one module per command family.

numpy's BLAS runs single-threaded in robocue's processes (unless the environment says
otherwise): the chain's matrices are small (the MPC's largest product is 360 × 126), and BLAS
threads spinning on a machine the bridge and the mock controller share cost more than they
give (the MPC's frame, profiled over 300 frames on 2 cores with another job running: 10.1 ms
with the threads, 4.2 ms without).
"""

import os

for _name in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_name, "1")
