"""``python -m ma1400_ik.kinematics --compile``: compile the numba kernels ahead of use."""

import sys

from .kernels import main

sys.exit(main())
