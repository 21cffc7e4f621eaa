"""Running robocue writes nothing into its source tree: the compiled functions' cache goes to
the user's cache folder."""

import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_the_compiled_functions_cache_in_the_users_cache_folder(tmp_path):
    code = ("from pipeline.tuning import kernels\n"
            "import robot.motion.spline_tracking as spline\n"
            "print(kernels.sos_batch._cache._cache_path)\n"
            "print(spline.follow_spline._cache._cache_path)\n")
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    env["XDG_CACHE_HOME"] = str(tmp_path)
    result = subprocess.run([sys.executable, "-c", code], cwd=ROOT, env=env,
                            capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    paths = [Path(line) for line in result.stdout.split()]
    assert len(paths) == 2
    assert all(tmp_path / "robocue" / "numba" in path.parents for path in paths)
