"""Choosing the run's ROS_DOMAIN_ID (tref6_ros.system.processes): no two runs share one."""

import socket
import subprocess
import sys

import pytest

from tref6_ros.system import processes as domain

# Ids outside 1..101, so these claims never meet the test run's own domain.
IDS = range(150, 152)
HOLDER = (
    "import sys, time\n"
    "from tref6_ros.system import processes as domain\n"
    "domain.DOMAIN_IDS = range(150, 152)\n"
    "domain.bound_domain_ids = set\n"
    "print(domain.claim_domain_id(), flush=True)\n"
    "time.sleep(60)\n"
)


@pytest.fixture(autouse=True)
def own_claims(monkeypatch):
    """This test's claims, released at its end (a run keeps its own until it exits)."""
    claims = []
    monkeypatch.setattr(domain, "_claims", claims)
    yield
    for handle in claims:
        handle.close()


def test_a_domain_held_by_another_process_is_not_handed_out(monkeypatch):
    monkeypatch.setattr(domain, "DOMAIN_IDS", IDS)
    monkeypatch.setattr(domain, "bound_domain_ids", set)
    holder = subprocess.Popen([sys.executable, "-c", HOLDER], stdout=subprocess.PIPE, text=True)
    try:
        held = int(holder.stdout.readline())
        assert held in IDS
        mine = domain.claim_domain_id()
        assert mine in IDS and mine != held
    finally:
        holder.kill()
        holder.wait()
    # the holder's lock went with it: its domain can be claimed again
    assert domain.claim_domain_id() == held


def test_a_domain_with_bound_fast_dds_ports_is_skipped(monkeypatch):
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        sock.bind(("127.0.0.1", 7400 + 250 * 97))
    except OSError:
        pytest.skip("port 31650 is in use here")
    try:
        assert 97 in domain.bound_domain_ids()
        monkeypatch.setattr(domain, "DOMAIN_IDS", [97, 151])
        assert domain.claim_domain_id() == 151
    finally:
        sock.close()
