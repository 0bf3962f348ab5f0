"""Checks at the boundary: a learner's bad input becomes a ValueError that names the
parameter, the value it got and the range it allows.

Nothing here imports from the rest of tdlib, so every room may use it.
"""

from __future__ import annotations

import math

import numpy as np
from numba.extending import register_jitable


def check_in_range(
    name: str,
    value: float,
    low: float,
    high: float,
    *,
    low_open: bool = False,
    high_open: bool = False,
) -> float:
    """Return ``value`` as a float if it lies in the interval, else raise ``ValueError``.

    Args:
        name: the parameter's name as the learner typed it (``"alpha"``).
        value: the value passed.
        low, high: the interval's ends.
        low_open, high_open: whether the ends are excluded.

    Returns:
        ``float(value)``.

    Raises:
        ValueError: naming the parameter, the value and the allowed interval.
    """
    interval = f"{'(' if low_open else '['}{low:g}, {high:g}{')' if high_open else ']'}"
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number in {interval}, got {value!r}") from None
    too_low = x <= low if low_open else x < low
    too_high = x >= high if high_open else x > high
    if math.isnan(x) or too_low or too_high:
        raise ValueError(f"{name} must be in {interval}, got {value!r}")
    return x


def check_alpha(alpha: float) -> float:
    """The step size: ``alpha`` in (0, 1]."""
    return check_in_range("alpha", alpha, 0.0, 1.0, low_open=True)


def check_gamma(gamma: float) -> float:
    """The discount factor: ``gamma`` in [0, 1]."""
    return check_in_range("gamma", gamma, 0.0, 1.0)


def check_index(name: str, value: object, n: int) -> int:
    """Return ``value`` as an int if it is an integer in ``[0, n)``, else raise ``ValueError``."""
    if isinstance(value, bool) or not _is_integer(value) or not 0 <= int(value) < n:
        raise ValueError(f"{name} must be an integer in [0, {n - 1}], got {value!r}")
    return int(value)


def check_positive_int(name: str, value: object) -> int:
    """Return ``value`` as an int if it is an integer >= 1, else raise ``ValueError``."""
    if isinstance(value, bool) or not _is_integer(value) or int(value) < 1:
        raise ValueError(f"{name} must be an integer >= 1, got {value!r}")
    return int(value)


def _is_integer(value: object) -> bool:
    try:
        return int(value) == value  # type: ignore[call-overload]
    except (TypeError, ValueError):
        return False


@register_jitable
def all_finite(x: np.ndarray) -> bool:
    """Whether every entry of the vector ``x`` (shape ``(n,)``) is finite; numba compiles it."""
    for i in range(x.shape[0]):
        if not math.isfinite(x[i]):
            return False
    return True


GIB = 2**30


def memory_available() -> int | None:
    """Bytes this process can still allocate: the least of the memory the machine has
    available (``MemAvailable``), what the address-space limit (``ulimit -v``) leaves, and
    what the process's cgroup limit leaves (a JupyterHub spawner's per-user limit is one);
    None where none of them can be read (not Linux)."""
    import os
    import resource

    found = []
    try:
        with open("/proc/meminfo") as f:
            found += [int(line.split()[1]) * 1024 for line in f if line.startswith("MemAvailable:")]
    except OSError:
        pass
    soft, _ = resource.getrlimit(resource.RLIMIT_AS)
    if soft != resource.RLIM_INFINITY:
        try:
            with open("/proc/self/statm") as f:
                used = int(f.read().split()[0]) * os.sysconf("SC_PAGE_SIZE")
        except OSError:
            used = 0
        found.append(soft - used)
    found += _cgroup_room()
    return min(found) if found else None


def _cgroup_room() -> list[int]:
    """[limit - usage] of the process's cgroup (v2) when it has a memory limit, else []."""
    try:
        with open("/proc/self/cgroup") as f:
            path = next(line.split(":", 2)[2].strip() for line in f if line.startswith("0::"))
        folder = f"/sys/fs/cgroup{path}"
        with open(f"{folder}/memory.max") as f:
            limit = f.read().strip()
        with open(f"{folder}/memory.current") as f:
            current = int(f.read())
    except (OSError, StopIteration, ValueError):
        return []
    return [] if limit == "max" else [int(limit) - current]
