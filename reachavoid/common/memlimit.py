"""The default memory limit: what this process may use without taking the machine.

The limit (docs/RESOURCES.md) is the smallest of

- the address-space limit (``ulimit -v``, soft ``RLIMIT_AS``) less the address
  space the process reserves beyond what it keeps resident (``VmSize - VmRSS``
  of ``/proc/self/status`` when the limit is read: thread stacks, allocator
  arenas, mapped libraries), since the estimates count resident bytes;
- the room under a container's memory limit: the cgroup ``memory.max`` (v2) or
  ``memory.limit_in_bytes`` (v1) of this process's cgroup and of every cgroup
  above it, less what each already uses, less the margin;
- the available memory (``MemAvailable`` of ``/proc/meminfo``) less the margin.

The margin is 10% of the reading or 1 GiB, whichever is larger: the
estimates are within 1.5x of the peak, and the machine (other processes, the
page cache the system needs) should not be driven into swapping or the OOM
killer by one run.
"""

from __future__ import annotations

import resource
from dataclasses import dataclass
from pathlib import Path

__all__ = ["Readings", "readings", "default_limit", "margin", "MARGIN_FRACTION", "MARGIN_MIN"]

MARGIN_FRACTION = 0.10
MARGIN_MIN = 1 << 30


@dataclass(frozen=True)
class Readings:
    """What the machine says (bytes; ``None``: no such limit or not readable)."""

    mem_available: int | None
    address_space: int | None
    reserved: int
    cgroup_room: int | None


def margin(reading: int) -> int:
    """What is kept free of a reading: 10% of it or 1 GiB, whichever is larger."""
    return max(int(MARGIN_FRACTION * reading), MARGIN_MIN)


def default_limit(r: Readings) -> int:
    """The smallest of the address-space room, the cgroup room and MemAvailable (module docstring)."""
    limits = []
    if r.address_space is not None:
        limits.append(r.address_space - r.reserved)
    if r.cgroup_room is not None:
        limits.append(r.cgroup_room - margin(r.cgroup_room))
    if r.mem_available is not None:
        limits.append(r.mem_available - margin(r.mem_available))
    return max(0, min(limits)) if limits else 1 << 62


def readings() -> Readings:
    """The current readings of ``/proc`` and the cgroup files."""
    soft, _ = resource.getrlimit(resource.RLIMIT_AS)
    address = int(soft) if soft not in (resource.RLIM_INFINITY, -1) and soft > 0 else None
    status = _kib_fields(Path("/proc/self/status"), ("VmSize:", "VmRSS:"))
    reserved = max(0, status.get("VmSize:", 0) - status.get("VmRSS:", 0))
    meminfo = _kib_fields(Path("/proc/meminfo"), ("MemAvailable:",))
    return Readings(meminfo.get("MemAvailable:"), address, reserved, cgroup_room())


def _kib_fields(path: Path, names: tuple[str, ...]) -> dict[str, int]:
    out = {}
    try:
        for line in path.read_text().splitlines():
            words = line.split()
            if len(words) >= 2 and words[0] in names:
                out[words[0]] = int(words[1]) * 1024
    except (OSError, ValueError):
        pass
    return out


def _cgroup_dirs() -> list[tuple[Path, str, str]]:
    """(folder, limit file, usage file) of this process's cgroup and its ancestors, v2 then v1."""
    try:
        lines = Path("/proc/self/cgroup").read_text().splitlines()
    except OSError:
        lines = []
    out = []
    for line in lines:
        parts = line.split(":", 2)
        if len(parts) != 3:
            continue
        if parts[0] == "0" and parts[1] == "":
            root, files = Path("/sys/fs/cgroup"), ("memory.max", "memory.current")
        elif "memory" in parts[1].split(","):
            root, files = Path("/sys/fs/cgroup/memory"), ("memory.limit_in_bytes", "memory.usage_in_bytes")
        else:
            continue
        rel = Path(parts[2].lstrip("/"))
        for sub in [rel, *rel.parents]:
            out.append((root / sub, *files))
    return out


def cgroup_room() -> int | None:
    """The least room (limit - usage) over the memory cgroups that hold this process, if any is limited."""
    rooms = []
    for folder, limit_file, usage_file in _cgroup_dirs():
        try:
            text = (folder / limit_file).read_text().strip()
            used = int((folder / usage_file).read_text().strip())
        except (OSError, ValueError):
            continue
        if text.isdigit() and int(text) < 1 << 60:
            rooms.append(max(0, int(text) - used))
    return min(rooms) if rooms else None
