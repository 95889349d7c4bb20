"""The environment is the lock: every installed package at its locked version, and no other.

scripts/setup.sh installs requirements/lock.txt (hashes required, no dependency
resolution) and TuLiP from requirements/tulip.txt; a package that floats, or one
that the lock forgets, shows up here.
"""

from __future__ import annotations

import re
import sysconfig
from importlib import metadata
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PIN = re.compile(r"^([A-Za-z0-9_.\-]+)==([^\s;\\]+)", re.M)
NOT_LOCKED = {"pip", "reachavoid"}  # the venv's own installer, and this checkout (editable)


def _norm(name: str) -> str:
    return re.sub(r"[-_.]+", "-", name).lower()


def _pins(*files: str) -> dict[str, str]:
    pins = {}
    for f in files:
        pins.update({_norm(n): v for n, v in PIN.findall((ROOT / "requirements" / f).read_text())})
    return pins


def _locked() -> dict[str, str]:
    return _pins("lock.txt", "tulip.txt")


def test_every_installed_package_is_locked_at_its_version() -> None:
    locked = _locked()
    allowed = {**_pins("bench.txt"), **locked}  # make bench adds its own lock's packages
    # the venv's own site-packages: setuptools puts its vendored packages on sys.path once imported
    site = sorted({sysconfig.get_paths()["purelib"], sysconfig.get_paths()["platlib"]})
    installed = {_norm(d.metadata["Name"]): d.version for d in metadata.distributions(path=site)}
    floating = {n: v for n, v in installed.items()
                if n not in NOT_LOCKED and allowed.get(n) != v}
    assert not floating, f"installed but not at the locked version: {floating}"
    missing = sorted(set(locked) - set(installed))
    assert not missing, f"locked but not installed: {missing}"


def test_the_lock_pins_every_line_with_a_hash() -> None:
    for f in ("lock.txt", "tulip.txt", "bench.txt"):
        text = (ROOT / "requirements" / f).read_text()
        for block in re.split(r"\n(?=[A-Za-z0-9])", text):
            if PIN.match(block):
                assert "--hash=sha256:" in block, block.splitlines()[0]
