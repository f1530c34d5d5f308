"""Compute threads of this process: torch's intra-op pool and OpenBLAS's own pool, together.

Debian's torch calls libblas.so.3 (OpenBLAS) for every GEMM; torch.set_num_threads does not
reach OpenBLAS, whose pool starts at OPENBLAS_NUM_THREADS (scripts/env.sh: 1) and is resized
by openblas_set_num_threads. The trainer runs on one thread while producers collect (the
simulators need the cores) and on `TrainerConfig.update_threads` during an update, when the
producers wait for the next version and both cores are free (docs/training.md, "Speed").
"""

from __future__ import annotations

import ctypes
from contextlib import contextmanager
from typing import Iterator, Optional

import torch

_openblas: Optional[ctypes.CDLL] = None
_looked = False


def _loaded_openblas() -> Optional[ctypes.CDLL]:
    """The OpenBLAS this process has loaded (found in /proc/self/maps), or None (another BLAS)."""
    global _openblas, _looked
    if not _looked:
        _looked = True
        with open("/proc/self/maps") as f:
            paths = {line.split()[-1] for line in f if "libopenblas" in line}
        for path in sorted(paths):
            lib = ctypes.CDLL(path)
            if hasattr(lib, "openblas_set_num_threads") and hasattr(lib, "openblas_get_num_threads"):
                lib.openblas_get_num_threads.restype = ctypes.c_int
                _openblas = lib
                break
    return _openblas


def set_compute_threads(n: int) -> None:
    if n < 1:
        raise ValueError(f"compute threads must be >= 1, got {n}")
    torch.set_num_threads(n)
    lib = _loaded_openblas()
    if lib is not None:
        lib.openblas_set_num_threads(ctypes.c_int(n))


def blas_threads() -> Optional[int]:
    """OpenBLAS's current thread count, None without OpenBLAS."""
    lib = _loaded_openblas()
    return None if lib is None else int(lib.openblas_get_num_threads())


@contextmanager
def compute_threads(n: int, after: int = 1) -> Iterator[None]:
    """n compute threads inside the block, `after` when it ends (also on an exception)."""
    set_compute_threads(n)
    try:
        yield
    finally:
        set_compute_threads(after)
