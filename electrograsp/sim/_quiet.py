"""Import pybullet without its banner on our stdout, and flush C stdio when capturing native output.

pybullet prints ``pybullet build time: ...`` with C ``printf`` when imported; the text sits in the C
library's stdout buffer and reaches the terminal whenever that is flushed (often at exit), after and
inside machine-readable output such as ``--json``. Importing it here first, with file descriptor 1 on
/dev/null and the C buffers flushed before it is restored, keeps it off; later ``import pybullet``
statements anywhere find the module loaded.
"""

from __future__ import annotations

import contextlib
import os
import sys

__all__ = ["flush_native_stdio", "import_pybullet_quietly"]


def flush_native_stdio() -> None:
    """Flush the C library's stdio buffers, so what C code printed reaches the file descriptors now."""
    import ctypes

    with contextlib.suppress(OSError, AttributeError, TypeError):
        ctypes.CDLL(None).fflush(None)


def import_pybullet_quietly():
    """``import pybullet`` with the banner discarded; returns the module."""
    if "pybullet" in sys.modules:
        return sys.modules["pybullet"]
    with contextlib.suppress(AttributeError, ValueError, OSError):
        sys.stdout.flush()
    try:
        saved = [os.dup(1), os.dup(2)]
    except OSError:  # no stdout or stderr descriptor at all: nothing to protect
        import pybullet

        return pybullet
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, 1)
        os.dup2(devnull, 2)
        import pybullet

        flush_native_stdio()
    finally:
        os.dup2(saved[0], 1)
        os.dup2(saved[1], 2)
        os.close(saved[0])
        os.close(saved[1])
        os.close(devnull)
    return pybullet
