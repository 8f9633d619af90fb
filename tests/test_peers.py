"""The peers of benchmarks/peers.py solve the fast path's problem: same first inputs.

do-mpc and casadi are optional extras (``pip install -e .[peers]``); CI does not install
them, so their tests skip with a reason, and the rest of this file (the benchmark's own
QP, the skipping itself) runs everywhere. Correctness only: no time is asserted.
"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location("peers_benchmark", ROOT / "benchmarks" / "peers.py")
peers = importlib.util.module_from_spec(_spec)
sys.modules[_spec.name] = peers  # its dataclasses look themselves up there
_spec.loader.exec_module(peers)

STEPS = 40  # the first reference change (at step 30) is inside
EXTRA = "an optional extra (pip install -e .[peers]); CI does not install it"


@pytest.fixture(scope="module")
def ctrl():
    return peers.fast_path()


@pytest.fixture(scope="module")
def rec(ctrl):
    return peers.record(ctrl, STEPS)


def _first_inputs(solver, rec) -> np.ndarray:
    return np.array([solver.step(rec.x_hat[k], rec.u_prev[k], rec.preview[k])
                     for k in range(len(rec.u))])


def test_the_limits_bind_in_the_compared_steps(rec):
    assert np.isclose(np.abs(rec.u).max(), peers.TORQUE_LIMIT)
    assert np.isclose(np.abs(np.diff(rec.u, axis=0)).max(), 1.5)


def test_the_condensed_qp_given_to_the_peers_is_the_fast_paths(ctrl, rec):
    """DAQP (a requirement) on the benchmark's own QP gives the fast path's inputs."""
    import daqp

    H, G, lim = peers.condensed_qp(ctrl)
    n = H.shape[0]
    for k in range(len(rec.u)):
        g = G @ np.concatenate([rec.x_hat[k], rec.u_prev[k], rec.preview[k].ravel()])
        lbx, ubx, T_m, lbg, ubg = lim(rec.u_prev[k])
        A = np.vstack([np.eye(n), T_m])
        z, _, flag, _ = daqp.solve(H, g, A, np.r_[ubx, ubg], np.r_[lbx, lbg],
                                   np.zeros(2 * n, dtype=np.int32))
        assert flag == 1
        np.testing.assert_allclose(rec.u_prev[k] + z[:3], rec.u[k], rtol=0, atol=1e-7)


@pytest.mark.parametrize("buffer", [False, True], ids=["call", "buffer"])
def test_casadi_qpsol_first_inputs_agree(ctrl, rec, buffer):
    pytest.importorskip("casadi", reason=f"casadi is {EXTRA}")
    u0 = _first_inputs(peers.CasadiQP(ctrl, buffer=buffer), rec)
    np.testing.assert_allclose(u0, rec.u, rtol=0, atol=1e-7)


def test_do_mpc_first_inputs_agree(ctrl, rec):
    """At a tight IPOPT tolerance do-mpc finds the fast path's inputs to 1e-7; at its
    default tolerance to about 1e-5 (IPOPT's interior-point accuracy, reported by the
    benchmark), so it is the same problem."""
    pytest.importorskip("do_mpc", reason=f"do-mpc is {EXTRA}")
    tight = _first_inputs(peers.DoMPC(ctrl, tol=1e-10), rec)
    np.testing.assert_allclose(tight, rec.u, rtol=0, atol=1e-7)
    default = _first_inputs(peers.DoMPC(ctrl), rec)
    np.testing.assert_allclose(default, rec.u, rtol=0, atol=1e-4)


def test_a_missing_peer_is_skipped_with_one_line(monkeypatch, capsys):
    monkeypatch.setattr(peers, "available", lambda module: False)
    res = peers.run(n_steps=5, repeats=1)
    assert len(res["skipped"]) == len(peers.PEERS)
    assert all("not installed" in line and "skipped" in line for line in res["skipped"])
    assert not set(peers.PEERS) & set(res)
    assert peers.main(["--quick"]) == 0
    out = capsys.readouterr().out
    assert out.count("not installed") == len(peers.PEERS)
    assert "LinearMPC qp (fast path)" in out
