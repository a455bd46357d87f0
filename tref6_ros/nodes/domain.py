"""Choosing a ROS_DOMAIN_ID that no other run on this machine uses.

Imports nothing from ROS, so the tests' conftest can pick the run's domain before any
ROS library loads (the core's tests run without ROS).
"""

from __future__ import annotations

import fcntl
import os
import random
import tempfile
from collections.abc import Sequence
from pathlib import Path
from typing import IO

# Domain ids whose Fast DDS ports (7400 + 250 d ...) stay clear of Linux's ephemeral range.
DOMAIN_IDS = range(1, 102)
_claims: list[IO[str]] = []


def bound_domain_ids() -> set[int]:
    """Domains with a bound Fast DDS port, read from ``/proc/net/udp{,6}`` (empty if unreadable)."""
    used: set[int] = set()
    for table in ("/proc/net/udp", "/proc/net/udp6"):
        try:
            lines = Path(table).read_text().splitlines()[1:]
        except OSError:
            continue
        for line in lines:
            port = int(line.split()[1].rsplit(":", 1)[1], 16)
            if port >= 7400:
                used.add((port - 7400) // 250)
    return used


def _lock(domain: int) -> bool:
    """Take this process's claim on ``domain``; False if another process holds it."""
    path = os.path.join(tempfile.gettempdir(), f"tref6_ros_domain_{domain}.lock")
    handle = open(path, "a")  # noqa: SIM115 -- kept open: the lock lasts as long as the process
    try:
        fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        handle.close()
        return False
    _claims.append(handle)
    return True


def claim_domain_id(exclude: Sequence[int] | None = None) -> int:
    """A domain in 1..101 that nobody has bound ports on and no other claimant holds.

    ``exclude`` defaults to this process's own ROS_DOMAIN_ID (a runner's children get a
    domain of their own).

    The claim is an exclusive lock on a file in the temporary directory, held until the
    process exits (its children inherit the domain through the environment): two runs
    started at the same moment, before either has opened a port, still get different
    domains. When every domain is taken, a random unbound one (or any) is returned rather
    than none.
    """
    if exclude is None:
        exclude = [int(os.environ.get("ROS_DOMAIN_ID", "0"))]
    ids = [d for d in DOMAIN_IDS if d not in set(exclude)] or list(DOMAIN_IDS)
    random.SystemRandom().shuffle(ids)
    bound = bound_domain_ids()
    unbound = [d for d in ids if d not in bound]
    for domain in unbound:
        if _lock(domain):
            return domain
    return (unbound or ids)[0]
