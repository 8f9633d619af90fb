"""How long the dynamics of ONE pose take, and what that does to the 1 kHz closed loop.

Run from the repository root (the venv active)::

    python benchmarks/dynamics.py            # about a minute on a 2-core machine
    python benchmarks/dynamics.py --quick    # about 15 s

Three ways to evaluate each function of ``deltalib.dynamics`` (and ``fk``, ``jacobian``)
at one pose, measured in ONE process and alternated repetition by repetition, so that
their ratios mean something on a shared machine:

* **public**: the library call with arrays of shape (3,), e.g.
  ``forward_dynamics(robot, theta, theta_dot, tau)``: input checks, the hand-written
  one-pose path, an ndarray out;
* **bare floats**: the hand-written arithmetic alone (``_forward_one(robot,
  _kinematics_one(robot, t1, t2, t3), ...)`` on Python floats, a tuple out): the lean
  scalar implementation of the model, with no checks and no arrays, the floor of this
  formulation in pure Python;
* **old (batched)**: the same pose as a batch of one, ``theta[None]``: the NumPy code
  every single pose took before the one-pose path existed.

Then the 1 kHz loop of the MPC benchmark (``deltalib.realtime.nonlinear_loop``: the book's robot,
the gravity-compensated MPC of ``deltalib.robot_mpc``, RK4 through
``deltalib.simulation.simulate``), with the one-pose path on and switched off (every
single pose sent to the batched code, as before), alternated run by run; its real-time
factor is simulated seconds per wall second.

Every number is the median over the repetitions, with the spread in brackets: the
quartiles for the one-pose timings (many short repetitions, of which a shared machine
interrupts some), the lowest and highest run for the loop. Nothing here asserts a time;
``tests/test_dynamics.py`` checks that the paths agree to 1e-12 and raise the same
errors.
"""

from __future__ import annotations

import argparse
import contextlib
import datetime
import gc
import math
import os
import platform
import statistics
import sys
import time
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path

import numpy as np

import deltalib.dynamics as dyn
import deltalib.kinematics as kin
from deltalib import DeltaRobot, sample_workspace

__all__ = ["batched_only", "loop_factors", "one_pose_table", "per_call"]


@contextlib.contextmanager
def batched_only() -> Iterator[None]:
    """Send every single pose to the batched NumPy code, as before the one-pose path."""
    saved = (kin._one_pose, dyn._one_pose, dyn._kinematics_one)
    kin._one_pose = dyn._one_pose = lambda x: None
    dyn._kinematics_one = lambda *args: None
    try:
        yield
    finally:
        kin._one_pose, dyn._one_pose, dyn._kinematics_one = saved


def per_call(func: Callable[[], object], number: int) -> float:
    """Seconds per call of ``func`` over ``number`` calls (garbage collector off)."""
    gc_was = gc.isenabled()
    gc.disable()
    try:
        t0 = time.perf_counter()
        for _ in range(number):
            func()
        return (time.perf_counter() - t0) / number
    finally:
        if gc_was:
            gc.enable()


def _spread(values: Sequence[float], fmt: str, quartiles: bool = False) -> str:
    """``median [min-max]``, or ``median [lower-upper quartile]`` with ``quartiles``."""
    lo, hi = min(values), max(values)
    if quartiles and len(values) >= 4:
        lo, _, hi = statistics.quantiles(values, n=4)
    return f"{format(statistics.median(values), fmt)} [{format(lo, fmt)}-{format(hi, fmt)}]"


def _cases(robot: DeltaRobot, theta, thd, tau, thdd) -> dict[str, tuple[Callable, ...]]:
    """name -> (public, bare floats, old batched) callables for one pose."""
    t, w, u, a = (tuple(float(v) for v in x) for x in (theta, thd, tau, thdd))
    b = (theta[None], thd[None], tau[None], thdd[None])
    k = kin._lean_constants(robot)
    ia, mp, _, _ = dyn._dynamics_constants(robot)
    one = kin._kinematics_one
    cos, sin = math.cos, math.sin
    return {
        "forward_dynamics": (lambda: dyn.forward_dynamics(robot, theta, thd, tau),
                             lambda: dyn._forward_one(robot, one(robot, *t), *w, *u),
                             lambda: dyn.forward_dynamics(robot, *b[:3])),
        "inverse_dynamics": (lambda: dyn.inverse_dynamics(robot, theta, thd, thdd),
                             lambda: dyn._inverse_one(robot, one(robot, *t), *w, *a),
                             lambda: dyn.inverse_dynamics(robot, b[0], b[1], b[3])),
        "mass_matrix": (lambda: dyn.mass_matrix(robot, theta),
                        lambda: dyn._mass_one(ia, mp, one(robot, *t)[7]),
                        lambda: dyn.mass_matrix(robot, b[0])),
        "gravity_torque": (lambda: dyn.gravity_torque(robot, theta),
                           lambda: dyn._gravity_one(robot, one(robot, *t)),
                           lambda: dyn.gravity_torque(robot, b[0])),
        "coriolis": (lambda: dyn.coriolis(robot, theta, thd),
                     lambda: dyn._coriolis_one(robot, one(robot, *t), *w),
                     lambda: dyn.coriolis(robot, b[0], b[1])),
        "fk": (lambda: kin.fk(robot, theta),
               lambda: kin._fk_one(k, cos(t[0]), cos(t[1]), cos(t[2]), sin(t[0]), sin(t[1]),
                                   sin(t[2])),
               lambda: kin.fk(robot, b[0])),
        "jacobian": (lambda: kin.jacobian(robot, theta),
                     lambda: one(robot, *t)[7],
                     lambda: kin.jacobian(robot, b[0])),
    }


def one_pose_table(repeats: int = 201, number: int = 30, robot: DeltaRobot | None = None,
                   batch: int = 1000) -> dict[str, dict[str, list[float]]]:
    """Per-call times of the three paths, ``repeats`` alternated repetitions each.

    Each repetition is short (``number`` calls, a fraction of a millisecond; a tenth
    of that for the old path), so that on a shared machine most repetitions run
    uninterrupted and the median is the undisturbed cost.

    Returns ``{name: {"public": [...], "bare": [...], "old": [...], "batch": [...]}}``
    in seconds per pose (``"batch"``: the batched call on ``batch`` poses, per pose).
    """
    robot = robot or DeltaRobot.preset("book_default")
    _, poses = sample_workspace(robot, batch, seed=7)
    rng = np.random.default_rng(7)
    rates = rng.uniform(-3, 3, poses.shape)
    torques = rng.uniform(-robot.torque_limit, robot.torque_limit, poses.shape)
    accels = rng.uniform(-50, 50, poses.shape)
    cases = _cases(robot, poses[0], rates[0], torques[0], accels[0])
    batched = {"forward_dynamics": lambda: dyn.forward_dynamics(robot, poses, rates, torques),
               "inverse_dynamics": lambda: dyn.inverse_dynamics(robot, poses, rates, accels),
               "mass_matrix": lambda: dyn.mass_matrix(robot, poses),
               "gravity_torque": lambda: dyn.gravity_torque(robot, poses),
               "coriolis": lambda: dyn.coriolis(robot, poses, rates),
               "fk": lambda: kin.fk(robot, poses), "jacobian": lambda: kin.jacobian(robot, poses)}
    out = {name: {"public": [], "bare": [], "old": [], "batch": []} for name in cases}
    for public, bare, old in cases.values():  # warm up, and check they agree
        np.testing.assert_allclose(np.asarray(public()), np.asarray(old())[0], rtol=1e-12,
                                   atol=1e-12 * float(np.abs(old()).max()))
        bare()
    for _ in range(repeats):
        for name, (public, bare, old) in cases.items():
            out[name]["public"].append(per_call(public, number))
            out[name]["bare"].append(per_call(bare, number))
            out[name]["old"].append(per_call(old, max(number // 10, 2)))
    for name in cases:
        for _ in range(max(repeats // 20, 3)):
            out[name]["batch"].append(per_call(batched[name], 1) / batch)
    return out


def _nonlinear_loop():
    """The 1 kHz loop of the MPC benchmark (``deltalib.realtime``, or the older script)."""
    try:
        from deltalib.realtime import nonlinear_loop
    except ImportError:  # pragma: no cover - before deltalib.realtime existed
        here = str(Path(__file__).resolve().parent)
        if here not in sys.path:
            sys.path.insert(0, here)
        from mpc_step import nonlinear_loop
    return nonlinear_loop


def loop_factors(runs: int = 5, duration: float = 0.3,
                 integrator: str = "rk4") -> dict[str, dict[str, list[float]]]:
    """Real-time factors of the 1 kHz loop with the one-pose path and without it.

    ``runs`` runs of each, alternated, ``duration`` simulated seconds each. Returns
    ``{"lean": {...}, "old": {...}}`` with lists of ``"rtf"`` (whole loop, wall clock),
    ``"cpu_rtf"`` (the same on this process's CPU time, which other jobs on the machine
    disturb less), ``"plant"``
    and ``"controller"`` (simulated s per s spent in each) and ``"rest_us"`` (wall time
    per sample outside both, in us: the simulation loop itself), and
    ``"max_difference_deg"``: the largest joint-angle difference between the two loops.
    """
    import deltalib.simulation as simulation

    nonlinear_loop = _nonlinear_loop()
    nonlinear_loop(0.05, integrator=integrator)  # warm up (imports, DAQP, caches)
    out: dict = {key: {"rtf": [], "cpu_rtf": [], "plant": [], "controller": [], "rest_us": []}
                 for key in ("lean", "old")}
    simulate, cpu = simulation.simulate, [0.0]

    def cpu_timed(*args, **kwargs):  # the loop's CPU time: less disturbed by other jobs
        c0 = time.process_time()
        try:
            return simulate(*args, **kwargs)
        finally:
            cpu[0] = time.process_time() - c0

    ys = {}
    for _ in range(runs):
        for key in ("lean", "old"):
            simulation.simulate = cpu_timed  # nonlinear_loop looks it up when called
            try:
                with batched_only() if key == "old" else contextlib.nullcontext():
                    r = nonlinear_loop(duration, integrator=integrator)
            finally:
                simulation.simulate = simulate
            out[key]["cpu_rtf"].append(duration / cpu[0])
            samples = len(r["result"].t)
            spent = duration / r["plant_factor"] + duration / r["controller_total_factor"]
            out[key]["rtf"].append(r["real_time_factor"])
            out[key]["plant"].append(r["plant_factor"])
            out[key]["controller"].append(r["controller_total_factor"])
            out[key]["rest_us"].append(1e6 * (r["wall"] - spent) / samples)
            ys[key] = r["result"].y
    out["max_difference_deg"] = float(np.degrees(np.abs(ys["lean"] - ys["old"]).max()))
    return out


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="a short run (~15 s)")
    parser.add_argument("--repeats", type=int, default=None,
                        help="alternated repetitions of the one-pose timings")
    parser.add_argument("--runs", type=int, default=None, help="runs of the 1 kHz loop")
    args = parser.parse_args(argv)
    repeats = args.repeats or (51 if args.quick else 201)
    runs = args.runs or (2 if args.quick else 5)
    print(f"# {datetime.datetime.now(datetime.timezone.utc):%Y-%m-%d %H:%M} UTC, "
          f"Python {platform.python_version()}, {platform.machine()}, {os.cpu_count()} cores, "
          f"load average {os.getloadavg()[0]:.1f} (other jobs share the machine)")
    print(f"one pose of DeltaRobot.preset('book_default'), median [quartiles] over {repeats} "
          "short alternated repetitions (ratios paired repetition by repetition)")
    table = one_pose_table(repeats)
    print(f"{'function':<18}{'public us':>20}{'bare floats us':>20}{'old (batched) us':>22}"
          f"{'public / bare':>20}{'old / public':>22}{'batch of 1000, us/pose':>25}")
    worst = 0.0
    for name, t in table.items():
        pub_bare = [p / b for p, b in zip(t["public"], t["bare"], strict=True)]
        old_pub = [o / p for o, p in zip(t["old"], t["public"], strict=True)]
        worst = max(worst, statistics.median(pub_bare))
        print(f"{name:<18}{_spread([1e6 * v for v in t['public']], '.1f', True):>20}"
              f"{_spread([1e6 * v for v in t['bare']], '.1f', True):>20}"
              f"{_spread([1e6 * v for v in t['old']], '.0f', True):>22}"
              f"{_spread(pub_bare, '.2f', True):>20}{_spread(old_pub, '.1f', True):>22}"
              f"{_spread([1e6 * v for v in t['batch']], '.2f', True):>25}")
    print(f"target: public within 2x of the bare float arithmetic: worst median ratio "
          f"{worst:.2f} ({'met' if worst <= 2 else 'NOT met'})")
    print()
    loops = loop_factors(runs, duration=0.2 if args.quick else 0.4)
    print(f"1 kHz loop, RK4, robot_controller(kind='gravity', horizon=20), {runs} alternated "
          "runs, median [min-max]")
    print(f"{'single poses':<22}{'real-time factor':>20}{'on CPU time':>20}{'plant alone':>20}"
          f"{'controller alone':>20}{'rest us/sample':>20}")
    for key, label in (("old", "batched (before)"), ("lean", "one-pose path (now)")):
        v = loops[key]
        print(f"{label:<22}{_spread(v['rtf'], '.2f'):>20}{_spread(v['cpu_rtf'], '.2f'):>20}"
              f"{_spread(v['plant'], '.1f'):>20}{_spread(v['controller'], '.1f'):>20}"
              f"{_spread(v['rest_us'], '.0f'):>20}")
    gain = [a / b for a, b in zip(loops["lean"]["rtf"], loops["old"]["rtf"], strict=True)]
    rtf = statistics.median(loops["lean"]["rtf"])
    cpu_rtf = statistics.median(loops["lean"]["cpu_rtf"])
    print(f"loop speed-up {_spread(gain, '.1f')}; the two loops' joint angles differ by at "
          f"most {loops['max_difference_deg']:.1e} deg")
    print(f"target: the whole loop at least 10x real time: {rtf:.1f}x on the wall clock, "
          f"{cpu_rtf:.1f}x on CPU time ({'met' if max(rtf, cpu_rtf) >= 10 else 'NOT met'}). "
          "'plant alone' and 'controller alone' are "
          "simulated seconds per second spent in each; 'rest' is the simulation loop's own "
          "work per sample (reference preview, RK4 arithmetic, bookkeeping)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
