"""Finds a Python with numpy and matplotlib for the bench charts, before either is imported.

`tofpipe bench` runs `python3 tools/bench/charts.py DIR`. On a machine where `python3` on PATH
is not Debian's (pyenv, a virtualenv) the Debian packages python3-numpy and python3-matplotlib
that scripts/install-deps installs are invisible to it. Then, once, we re-run the same command
under /usr/bin/python3 if that one has both; otherwise we exit with code 3 and say what to install.
"""

import os
import subprocess
import sys

EXIT_MISSING_PACKAGES = 3
DEBIAN_PYTHON = "/usr/bin/python3"
_REEXEC_FLAG = "TOFPIPE_BENCH_PYTHON_REEXEC"


def require_numpy_matplotlib():
    try:
        import matplotlib  # noqa: F401
        import numpy  # noqa: F401

        return
    except ImportError as e:
        missing = e.name or "numpy/matplotlib"
    here = os.path.realpath(sys.executable or "")
    if (
        not os.environ.get(_REEXEC_FLAG)
        and os.access(DEBIAN_PYTHON, os.X_OK)
        and os.path.realpath(DEBIAN_PYTHON) != here
        and subprocess.run(
            [DEBIAN_PYTHON, "-c", "import numpy, matplotlib"], capture_output=True
        ).returncode
        == 0
    ):
        print(
            f"note: {sys.executable} lacks {missing}; re-running under {DEBIAN_PYTHON}",
            file=sys.stderr,
        )
        os.environ[_REEXEC_FLAG] = "1"
        os.execv(DEBIAN_PYTHON, [DEBIAN_PYTHON] + sys.argv)
    print(
        f"error: Python module '{missing}' is missing for {sys.executable}: install the Debian "
        "packages python3-numpy python3-matplotlib (scripts/install-deps)",
        file=sys.stderr,
    )
    sys.exit(EXIT_MISSING_PACKAGES)
