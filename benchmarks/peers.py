"""The peers a user would pick instead of deltalib's fast path, on the same problem.

Run from the repository root (the venv active; the peers are optional extras)::

    pip install -e .[peers]               # do-mpc and casadi, pinned in pyproject.toml
    python benchmarks/peers.py            # about a minute on a 2-core machine
    python benchmarks/peers.py --quick    # about 15 s

The problem is the one of ``benchmarks/mpc_step.py``: the paper's model with the book's
controller (:func:`deltalib.paper.controller`), prediction and control horizon
``p = m = 20``, the paper's torque-rate limit (1.5 N m per sample) and a torque limit
of 1 N m, which binds at the start of each reference step of the paper's Figure 6. The
fast path (``LinearMPC(backend="qp")``) runs that scenario in closed loop with the
sampled model; what each step saw (the filtered estimate, the last input, the
reference preview) is recorded, and each peer then solves the same problems:

* **do-mpc** (``do_mpc.controller.MPC``): the augmented model as a discrete do-mpc
  model with the previous input as an extra state, the MPC cost as its stage cost, the
  torque limit as input bounds and the rate limit as hard nonlinear constraints; its
  default IPOPT ``make_step`` (output silenced), warm-started by do-mpc from the last
  solution as usual;
* **casadi qpsol** (qpOASES) on the condensed QP in the moves (the same Hessian,
  linear term and limits as the fast path's plain condensing), called per step as
  ``solver(...)``, and through ``Function.buffer()`` (the cheapest way casadi offers
  to call a function from Python).

Each peer's first input is compared with the fast path's (the largest difference over
all steps is printed; the target is 1e-7 N m). Times are medians per step over all
calls, and ratios against the fast path measured in the same process and alternated
repetition by repetition: median over the repetitions, with the lowest and highest in
brackets. A peer that is not installed is skipped with one line saying so.
``tests/test_peers.py`` checks the first inputs; nothing here asserts a time.
"""

from __future__ import annotations

import argparse
import contextlib
import datetime
import gc
import importlib.util
import os
import platform
import statistics
import sys
import time
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import control as ct
import numpy as np
from numpy.typing import NDArray

import deltalib as dl
from deltalib import LinearMPC

__all__ = ["PEERS", "CasadiQP", "DoMPC", "HORIZON", "TORQUE_LIMIT", "PeerRecording",
           "available", "condensed_qp", "fast_path", "record", "run"]

#: Prediction and control horizon of the comparison.
HORIZON = 20
#: Torque limit in N m (the paper's controller uses 2.5; 1 binds at each step change).
TORQUE_LIMIT = 1.0


def available(module: str) -> bool:
    """Whether an optional peer (``"do_mpc"``, ``"casadi"``) is importable."""
    return importlib.util.find_spec(module) is not None


@contextlib.contextmanager
def _quiet():
    """Silence what compiled code prints to the process's stdout (qpOASES's banner)."""
    sys.stdout.flush()
    saved = os.dup(1)
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, 1)
        yield
    finally:
        os.dup2(saved, 1)
        os.close(saved)
        os.close(devnull)


def fast_path(horizon: int = HORIZON) -> LinearMPC:
    """The fast path of the comparison: the book's controller with ``p = m = horizon``."""
    return dl.paper.controller(horizon=horizon, control_horizon=horizon,
                               u_min=-TORQUE_LIMIT, u_max=TORQUE_LIMIT,
                               du_max=dl.paper.TORQUE_RATE_LIMIT)


@dataclass
class PeerRecording:
    """What each step of the fast path's closed loop saw, and its answer.

    Attributes
    ----------
    y, r, u : ndarray, shape (n, 3)
        Measurement (deg), reference at the step (deg) and the fast path's input (N m).
    x_hat : ndarray, shape (n, nx)
        The filtered estimate ``x(k|k)`` (plant and disturbance states).
    u_prev : ndarray, shape (n, 3)
        ``u(k-1)`` (N m).
    preview : ndarray, shape (n, p, 3)
        The reference preview ``r(k+1..k+p)`` (deg).
    """

    y: NDArray[np.float64]
    r: NDArray[np.float64]
    u: NDArray[np.float64]
    x_hat: NDArray[np.float64]
    u_prev: NDArray[np.float64]
    preview: NDArray[np.float64]


def record(ctrl: LinearMPC, n_steps: int = 120) -> PeerRecording:
    """Run ``ctrl`` in closed loop with the sampled paper model on Figure 6's reference."""
    sysd = ct.sample_system(dl.paper.paper_model(), ctrl.dt, method="zoh")
    A, B, C = (np.asarray(M, dtype=float) for M in (sysd.A, sysd.B, sysd.C))
    scenario = dl.paper.SCENARIOS["fig6"]
    ctrl.reset()
    x = np.zeros(A.shape[0])
    rows: dict[str, list] = {k: [] for k in PeerRecording.__dataclass_fields__}
    for k in range(n_steps):
        y = C @ x
        r = scenario.reference((k % 120) * ctrl.dt)
        u_prev = ctrl.last_input.copy()
        u = ctrl.step(y, r)
        sol = ctrl.last_solution
        for name, value in (("y", y), ("r", r), ("u", u), ("x_hat", sol.x_hat),
                            ("u_prev", u_prev), ("preview", sol.reference)):
            rows[name].append(np.array(value, dtype=float))
        x = A @ x + B @ u
    return PeerRecording(**{k: np.array(v) for k, v in rows.items()})


def condensed_qp(ctrl: LinearMPC):
    """The fast path's QP in the moves, ``min 0.5 dU^T H dU + g^T dU``, from public parts.

    Returns ``(H, G, lim)``: the Hessian ``H = 2 (Theta^T W_y^2 Theta + W_du^2)``, the map
    ``G`` with ``g = G @ [x_hat; u_prev; ref]`` (``ref`` the stacked preview), and a
    function ``lim(u_prev) -> (lbx, ubx, T_m, lbg, ubg)`` giving the move bounds and the
    input limits as rows ``lbg <= T_m dU <= ubg``. Deviations from the nominal point,
    which is zero for this controller.
    """
    pm = ctrl.prediction
    p, m, nu = ctrl.horizon, ctrl.control_horizon, ctrl.nu
    wy2 = np.tile(np.asarray(ctrl.output_weight, dtype=float) ** 2, p)
    wdu2 = np.tile(np.asarray(ctrl.rate_weight, dtype=float) ** 2, m)
    theta = pm.Theta
    H = 2.0 * (theta.T @ (wy2[:, None] * theta) + np.diag(wdu2))
    G = 2.0 * np.hstack([theta.T @ (wy2[:, None] * pm.Sx), theta.T @ (wy2[:, None] * pm.Su),
                         -theta.T * wy2[None, :]])
    T_m, Iu_m = pm.T[: m * nu], pm.Iu[: m * nu]
    dmax = np.tile(ctrl.du_max, m)
    umin = np.tile(ctrl.u_min - ctrl.u_nominal, m)
    umax = np.tile(ctrl.u_max - ctrl.u_nominal, m)

    def lim(u_prev: NDArray) -> tuple[NDArray, NDArray, NDArray, NDArray, NDArray]:
        base = Iu_m @ u_prev
        return -dmax, dmax, T_m, umin - base, umax - base

    return H, G, lim


class CasadiQP:
    """casadi's ``qpsol`` with qpOASES on the condensed QP (the moves as variables).

    The QP is written symbolically once, with ``[x_hat; u_prev; ref]`` and the input
    bounds as parameters; each :meth:`step` passes the numbers and returns the first
    input. With ``buffer=True`` the solver is called through ``Function.buffer()``
    (inputs written into preallocated memory, no argument parsing per call).
    """

    def __init__(self, ctrl: LinearMPC, *, buffer: bool = False):
        import casadi as cs

        H, G, lim = condensed_qp(ctrl)
        self.lim, self.nu = lim, ctrl.nu
        n, npar = H.shape[0], G.shape[1]
        z = cs.SX.sym("dU", n)
        par = cs.SX.sym("w", npar)
        cost = 0.5 * cs.mtimes([z.T, cs.DM(H), z]) + cs.mtimes((cs.DM(G) @ par).T, z)
        _, _, T_m, _, _ = lim(np.zeros(ctrl.nu))
        qp = {"x": z, "p": par, "f": cost, "g": cs.mtimes(cs.DM(T_m), z)}
        opts = {"printLevel": "none", "error_on_fail": False}
        with _quiet():  # qpOASES prints its licence when built and at the first solve
            self.solver = cs.qpsol("condensed", "qpoases", qp, opts)
        self._first = True
        self.n = n
        self.x0 = np.zeros(n)
        self.buffer = None
        if buffer:
            self.buffer, self._trigger = self.solver.buffer()
            names = self.solver.name_in()
            self._slots = {name: np.zeros(self.solver.size1_in(i)) for i, name in
                           enumerate(names)}
            for i, name in enumerate(names):
                self.buffer.set_arg(i, memoryview(self._slots[name]))
            self._out = np.zeros(n)
            self.buffer.set_res(self.solver.name_out().index("x"), memoryview(self._out))

    def step(self, x_hat: NDArray, u_prev: NDArray, preview: NDArray) -> NDArray:
        """The first input ``u(k) = u(k-1) + dU[0]`` for one recorded step."""
        w = np.concatenate([x_hat, u_prev, np.ravel(preview)])
        lbx, ubx, _, lbg, ubg = self.lim(u_prev)
        if self.buffer is not None:
            s = self._slots
            s["x0"][:] = self.x0
            s["p"][:] = w
            s["lbx"][:], s["ubx"][:], s["lbg"][:], s["ubg"][:] = lbx, ubx, lbg, ubg
            with _quiet() if self._first else contextlib.nullcontext():
                self._trigger()
            dU = self._out
        else:
            with _quiet() if self._first else contextlib.nullcontext():
                sol = self.solver(x0=self.x0, p=w, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg)
            dU = np.asarray(sol["x"]).ravel()
        self._first = False
        self.x0 = dU.copy()
        return u_prev + dU[: self.nu]


class DoMPC:
    """do-mpc's MPC on the same problem, solved by its default IPOPT ``make_step``.

    The model is the fast path's augmented model ``x+ = A x + B u`` (plant and
    disturbance states) with the previous input ``u_prev`` as three more states
    (``u_prev+ = u``). The stage cost at stage ``i`` is the MPC's cost of the output at
    ``i + 1`` (written through the model, ``y(i+1) = C (A x(i) + B u(i))``) and of the
    move ``u(i) - u_prev(i)``, with the reference ``r(k+i+1)`` as a time-varying
    parameter: over the horizon this is exactly the fast path's cost. The torque limit
    is a bound on ``u``, the rate limit two hard nonlinear constraints.
    """

    def __init__(self, ctrl: LinearMPC, *, tol: float | None = None):
        # do-mpc announces its optional features on import, warns that rterm is unset (the
        # moves are in the stage cost instead) and casadi warns about numpy calls inside
        # do-mpc: none of it concerns this problem
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            self._build(ctrl, tol)

    def _build(self, ctrl: LinearMPC, tol: float | None) -> None:
        import casadi as cs
        import do_mpc

        nx, nu, p = ctrl.nx, ctrl.nu, ctrl.horizon
        A, B, C = ctrl.A, ctrl.B, ctrl.C
        model = do_mpc.model.Model("discrete")
        x = model.set_variable("_x", "x", shape=(nx, 1))
        up = model.set_variable("_x", "u_prev", shape=(nu, 1))
        u = model.set_variable("_u", "u", shape=(nu, 1))
        ref = model.set_variable("_tvp", "ref", shape=(ctrl.ny, 1))
        x_next = cs.mtimes(cs.DM(A), x) + cs.mtimes(cs.DM(B), u)
        model.set_rhs("x", x_next)
        model.set_rhs("u_prev", u)
        wy = cs.DM(np.asarray(ctrl.output_weight, dtype=float))
        wdu = cs.DM(np.asarray(ctrl.rate_weight, dtype=float))
        e = wy * (cs.mtimes(cs.DM(C), x_next) - ref)
        du = wdu * (u - up)
        model.set_expression("cost", cs.sumsqr(e) + cs.sumsqr(du))
        model.setup()

        mpc = do_mpc.controller.MPC(model)
        mpc.settings.n_horizon = p
        mpc.settings.n_robust = 0
        mpc.settings.t_step = ctrl.dt
        mpc.settings.store_full_solution = False
        mpc.settings.supress_ipopt_output()
        if tol is not None:  # IPOPT's own default is 1e-8 (scaled NLP error)
            mpc.settings.nlpsol_opts["ipopt.tol"] = tol
        mpc.set_objective(lterm=model.aux["cost"], mterm=cs.DM(0))
        mpc.bounds["lower", "_u", "u"] = ctrl.u_min - ctrl.u_nominal
        mpc.bounds["upper", "_u", "u"] = ctrl.u_max - ctrl.u_nominal
        mpc.set_nl_cons("rate_up", u - up, ub=ctrl.du_max)
        mpc.set_nl_cons("rate_down", up - u, ub=ctrl.du_max)
        self._preview = np.zeros((p, ctrl.ny))
        template = mpc.get_tvp_template()

        def tvp_fun(t_now: float):
            for i in range(p + 1):  # stage i sees r(k+i+1); the last row repeats
                template["_tvp", i, "ref"] = self._preview[min(i, p - 1)]
            return template

        mpc.set_tvp_fun(tvp_fun)
        mpc.setup()
        self.mpc, self.nx, self.nu = mpc, nx, nu
        self._started = False

    def step(self, x_hat: NDArray, u_prev: NDArray, preview: NDArray) -> NDArray:
        """The first input of do-mpc's ``make_step`` for one recorded step."""
        self._preview[:] = preview
        x0 = np.concatenate([x_hat, u_prev]).reshape(-1, 1)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            if not self._started:
                self.mpc.x0 = x0
                self.mpc.u0 = u_prev.reshape(-1, 1)
                self.mpc.set_initial_guess()
                self._started = True
            return np.asarray(self.mpc.make_step(x0), dtype=float).ravel()


def _per_step(step: Callable, rec: PeerRecording) -> tuple[list[float], list[float], NDArray]:
    """Call ``step(x_hat, u_prev, preview)`` on every recorded step: wall and CPU times
    of each call, and the first inputs."""
    times, cpu, inputs = [], [], []
    for k in range(len(rec.u)):
        c0, t0 = time.process_time(), time.perf_counter()
        u = step(rec.x_hat[k], rec.u_prev[k], rec.preview[k])
        times.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
        inputs.append(np.array(u, dtype=float))
    return times, cpu, np.array(inputs)


def _fast_times(ctrl: LinearMPC, rec: PeerRecording) -> tuple[list[float], list[float]]:
    """The fast path's own step on the recorded measurements (estimator included): wall
    and CPU time of each call."""
    ctrl.reset()
    times, cpu = [], []
    for k in range(len(rec.u)):
        c0, t0 = time.process_time(), time.perf_counter()
        ctrl.step(rec.y[k], rec.r[k])
        times.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
    return times, cpu


#: The peers, by name: what each row of the table is.
PEERS = {
    "do-mpc": "do-mpc MPC.make_step (IPOPT defaults)",
    "do-mpc tol": "do-mpc make_step, IPOPT tol 1e-10",
    "casadi": "casadi qpsol (qpOASES), condensed QP",
    "casadi buffer": "the same through Function.buffer()",
}


def _make(name: str, ctrl: LinearMPC):
    if name == "do-mpc":
        return DoMPC(ctrl)
    if name == "do-mpc tol":
        return DoMPC(ctrl, tol=1e-10)
    return CasadiQP(ctrl, buffer=name == "casadi buffer")


def run(n_steps: int = 120, repeats: int = 5, peers: Sequence[str] | None = None,
        horizon: int = HORIZON, do_mpc_steps: int | None = None) -> dict:
    """Record the fast path, solve the same steps with each peer, and time everything.

    Parameters
    ----------
    n_steps : int
        Steps of the recorded closed loop (0.05 s each).
    repeats : int
        Repetitions of the sequence per method, each alternated with one of the fast
        path on the same sequence.
    peers : sequence of str, optional
        Keys of :data:`PEERS` (default all of them; those not installed are skipped).
    horizon : int
        ``p = m``.
    do_mpc_steps : int, optional
        Steps given to do-mpc per repetition (default all; it is slow).

    Returns
    -------
    dict
        ``"recording"`` (:class:`PeerRecording`), ``"fast"`` (the fast path's step
        times, all repetitions), per peer ``{"times": [...], "ratios": [...],
        "cpu_ratios": [...], "max_du0": float, "u0": ndarray}`` (``ratios``: median step
        time over the fast path's, one per repetition, on the wall clock;
        ``cpu_ratios`` the same on CPU time, which other jobs on a shared machine
        disturb less for the long calls), and ``"skipped"``: one line per peer that is
        not installed.
    """
    ctrl = fast_path(horizon)
    rec = record(ctrl, n_steps)
    skipped, solvers = [], {}
    for name in (PEERS if peers is None else peers):
        module = "do_mpc" if name.startswith("do-mpc") else "casadi"
        if not available(module):
            skipped.append(f"{PEERS[name]}: {module} is not installed "
                           "(pip install -e .[peers]); skipped")
            continue
        solvers[name] = _make(name, ctrl)
    out: dict = {"recording": rec, "fast": [], "skipped": skipped}
    for name in solvers:
        out[name] = {"times": [], "ratios": [], "cpu_ratios": [], "max_du0": 0.0, "u0": None}
    _fast_times(ctrl, rec)  # warm up
    gc_was = gc.isenabled()
    gc.disable()
    try:
        for _ in range(repeats):
            if not solvers:  # no peer installed: the fast path alone, for its line
                out["fast"].extend(_fast_times(ctrl, rec)[0])
            for name, solver in solvers.items():
                k = n_steps if not name.startswith("do-mpc") else (do_mpc_steps or n_steps)
                sub = PeerRecording(*(getattr(rec, f)[:k]
                                      for f in PeerRecording.__dataclass_fields__))
                fast, fast_cpu = _fast_times(ctrl, rec)
                out["fast"].extend(fast)
                times, cpu, u0 = _per_step(solver.step, sub)
                res = out[name]
                res["times"].extend(times)
                res["ratios"].append(statistics.median(times) / statistics.median(fast))
                res["cpu_ratios"].append(statistics.median(cpu) / statistics.median(fast_cpu))
                res["max_du0"] = max(res["max_du0"], float(np.abs(u0 - sub.u).max()))
                res["u0"] = u0
    finally:
        if gc_was:
            gc.enable()
    return out


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="a short run (~15 s)")
    parser.add_argument("--repeats", type=int, default=None, help="repetitions per method")
    args = parser.parse_args(argv)
    repeats = args.repeats or (2 if args.quick else 5)
    print(f"# {datetime.datetime.now(datetime.timezone.utc):%Y-%m-%d %H:%M} UTC, "
          f"Python {platform.python_version()}, {platform.machine()}, {os.cpu_count()} cores, "
          f"load average {os.getloadavg()[0]:.1f} (other jobs share the machine)")
    res = run(n_steps=120, repeats=repeats, do_mpc_steps=30 if args.quick else None)
    for line in res["skipped"]:
        print(line)
    fast = res["fast"]
    print(f"one MPC step, paper model, p = m = {HORIZON}, |u| <= {TORQUE_LIMIT} N m, "
          f"|du| <= {dl.paper.TORQUE_RATE_LIMIT} N m; {len(res['recording'].u)} recorded "
          f"steps, {repeats} alternated repetitions")
    print(f"{'method':<40}{'median us':>11}{'x fast path [min-max]':>26}"
          f"{'on CPU time':>24}{'max |du0| N m':>15}")
    print(f"{'LinearMPC qp (fast path)':<40}{1e6 * statistics.median(fast):>11.1f}"
          f"{'1':>26}{'1':>24}{0.0:>15.2e}")
    for name, label in PEERS.items():
        if name not in res:
            continue
        r = res[name]
        spread = [f"{statistics.median(v):.1f} [{min(v):.1f}-{max(v):.1f}]"
                  for v in (r["ratios"], r["cpu_ratios"])]
        flag = "" if r["max_du0"] <= 1e-7 else "  > 1e-7"
        print(f"{label:<40}{1e6 * statistics.median(r['times']):>11.1f}{spread[0]:>26}"
              f"{spread[1]:>24}{r['max_du0']:>15.2e}{flag}")
    print("max |du0|: largest difference of the first input to the fast path's over the "
          "steps; IPOPT's default tolerance (1e-8 on its scaled error) leaves about 1e-5 N m")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
