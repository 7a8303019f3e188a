"""Shared fixtures for the end-to-end tests of dem2d.

The binary is ``$DEM2D`` if set, else ``<repo>/build/dem2d``. ``make test``
runs the hostile-input tests a second time on the sanitizer build
(``DEM2D=build-asan/dem2d DEM2D_SANITIZED=1``); tests that cannot run under
AddressSanitizer (an address-space limit, timings) skip themselves there
with ``@needs_plain_build``. A missing binary
fails the tests that need it (it never skips them): build it first with
``meson setup build && meson compile -C build``.
"""
import os
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent


SANITIZED = bool(os.environ.get("DEM2D_SANITIZED"))

#: for tests that cannot run under AddressSanitizer (RLIMIT_AS: ASan maps
#: terabytes of shadow memory), run on the plain build only
needs_plain_build = pytest.mark.skipif(SANITIZED, reason="RLIMIT_AS and ASan do not mix")


def dem2d_path():
    """Path of the dem2d binary under test (not checked for existence)."""
    return Path(os.environ.get("DEM2D") or REPO / "build" / "dem2d").resolve()


@pytest.fixture(scope="session")
def dem2d():
    """Path of the dem2d binary; fails the test if it is missing."""
    path = dem2d_path()
    if not (path.is_file() and os.access(path, os.X_OK)):
        pytest.fail(f"dem2d binary not found at {path}: build it with "
                    "`meson setup build && meson compile -C build` "
                    "or set DEM2D", pytrace=False)
    return path


@pytest.fixture
def run_dem2d(dem2d):
    """A function ``run_dem2d(args, cwd, timeout=600)`` that runs dem2d.

    ``args`` are the command-line arguments after the binary (str or Path);
    returns the ``subprocess.CompletedProcess`` with text stdout and stderr.
    """
    def run(args, cwd, timeout=600):
        return subprocess.run([str(dem2d), *map(str, args)], cwd=cwd,
                              capture_output=True, text=True, timeout=timeout)
    return run
