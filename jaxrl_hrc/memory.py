"""Memory preflight: estimate device bytes per batch element before compiling."""
from __future__ import annotations

import jax
import numpy as np

# carry in + carry out (donated, so usually aliased) + scan temporaries: a rough factor
PEAK_FACTOR = 3.0


def tree_bytes(tree) -> int:
    return int(sum(np.prod(x.shape) * np.dtype(x.dtype).itemsize for x in jax.tree_util.tree_leaves(tree)))


def free_device_bytes(device=None) -> int:
    """Free memory on ``device`` (GPU: allocator limit minus in use; CPU: available RAM)."""
    device = device or jax.local_devices()[0]
    stats = None
    try:
        stats = device.memory_stats()
    except (AttributeError, RuntimeError, NotImplementedError):
        stats = None
    if stats and "bytes_limit" in stats:
        return int(stats["bytes_limit"] - stats.get("bytes_in_use", 0))
    import psutil

    return int(psutil.virtual_memory().available)


class MemoryError_(RuntimeError):
    """The batch cannot fit even one element per device."""


def plan_groups(batch_size: int, bytes_per_element: int, n_devices: int, free_bytes: int,
                max_per_group: int = 0, usable_fraction: float = 0.6) -> list[tuple[int, int]]:
    """Split ``batch_size`` elements into sequential ``(start, stop)`` groups that fit.

    ``free_bytes`` is per device; each device holds ``group / n_devices`` elements. Groups are
    balanced (only the last may be smaller, and the sweep pads it to the others' shape), so every
    group runs the same compiled program: 20 seeds with room for 18 become 10 + 10, not 18 + 2, which would
    compile a second program and run 2 seeds as slowly as 18 on a GPU.
    """
    need = bytes_per_element * PEAK_FACTOR
    per_device = int(free_bytes * usable_fraction // max(need, 1))
    if per_device < 1:
        raise MemoryError_(
            f"memory preflight: one batch element needs about {need / 2**20:.1f} MiB "
            f"(carry {bytes_per_element / 2**20:.1f} MiB x {PEAK_FACTOR}), but the device has "
            f"{free_bytes / 2**20:.1f} MiB free; reduce the static sizes (tables, buffers, envs)"
        )
    group = per_device * n_devices
    if max_per_group:
        group = min(group, max_per_group)
    group = max(1, min(group, batch_size))
    n_groups = -(-batch_size // group)
    # the balanced size, rounded up to whole rows per device (never above the size that fits)
    balanced = -(-batch_size // n_groups)
    group = min(group, -(-balanced // n_devices) * n_devices)
    return [(s, min(s + group, batch_size)) for s in range(0, batch_size, group)]
