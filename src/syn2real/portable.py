"""Portable numerics for the stages that write data: the same bytes on every x86-64 CPU.

numpy (1.x) sends its float loops (exp, log, sin, arctan, ...) to AVX-512 kernels where the CPU has them; those
round in the last bit differently from the AVX2 and baseline ones. Such differences changed which pixels hold a
lidar point, so the embedded world rendered on an AVX-512 CPU differed from the one an AVX2-only CPU renders: in
the RobotCar-like preset about 12 % of the points of every sparse depth map (all 1,040 lidar maps, all 120 oracle
depths) sat elsewhere, and image pixels differed by 1 in both presets. The ground truth of the test split
then depended on the machine. With numpy's AVX-512 family disabled, an AVX-512 CPU renders and pairs the AVX2
CPU's world byte for byte (reports/benchmarks/portable_world.md).

Used by `cli.main` for `DATA_COMMANDS`, before numpy is imported; a stage called in-process (tests) renders with
whatever numpy loaded first.
"""

from __future__ import annotations

import sys
from collections.abc import Mapping, MutableMapping

DATA_COMMANDS = ("generate", "pair")
NUMPY_AVX512 = ("AVX512F", "AVX512CD", "AVX512_KNL", "AVX512_KNM", "AVX512_SKX", "AVX512_CLX", "AVX512_CNL",
                "AVX512_ICL")
NUMPY_ENV = "NPY_DISABLE_CPU_FEATURES"
PORTABLE_VALUE = " ".join(NUMPY_AVX512)


def use_portable_numpy(environ: MutableMapping[str, str], loaded: Mapping[str, object] = sys.modules) -> bool:
    """Disable numpy's AVX-512 kernels for this process, unless the user chose numpy's features.

    Args:
        environ: the process environment (`os.environ`), changed in place.
        loaded: the loaded modules; numpy reads the variable once, when it is imported.

    Returns:
        True when the portable kernels will be in force: numpy is not loaded yet and the variable is ours.
    """
    if NUMPY_ENV in environ:  # the user's own choice (also an empty one) wins
        return environ[NUMPY_ENV] == PORTABLE_VALUE
    if "numpy" in loaded:
        return False
    environ[NUMPY_ENV] = PORTABLE_VALUE
    return True
