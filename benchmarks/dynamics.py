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
import datetime
import os
import platform
import statistics
from collections.abc import Sequence

from deltalib.realtime import loop_factors, one_pose_table, spread_text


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
        print(f"{name:<18}{spread_text([1e6 * v for v in t['public']], '.1f', True):>20}"
              f"{spread_text([1e6 * v for v in t['bare']], '.1f', True):>20}"
              f"{spread_text([1e6 * v for v in t['old']], '.0f', True):>22}"
              f"{spread_text(pub_bare, '.2f', True):>20}{spread_text(old_pub, '.1f', True):>22}"
              f"{spread_text([1e6 * v for v in t['batch']], '.2f', True):>25}")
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
        print(f"{label:<22}{spread_text(v['rtf'], '.2f'):>20}{spread_text(v['cpu_rtf'], '.2f'):>20}"
              f"{spread_text(v['plant'], '.1f'):>20}{spread_text(v['controller'], '.1f'):>20}"
              f"{spread_text(v['rest_us'], '.0f'):>20}")
    gain = [a / b for a, b in zip(loops["lean"]["rtf"], loops["old"]["rtf"], strict=True)]
    rtf = statistics.median(loops["lean"]["rtf"])
    cpu_rtf = statistics.median(loops["lean"]["cpu_rtf"])
    print(f"loop speed-up {spread_text(gain, '.1f')}; the two loops' joint angles differ by at "
          f"most {loops['max_difference_deg']:.1e} deg")
    print(f"target: the whole loop at least 10x real time: {rtf:.1f}x on the wall clock, "
          f"{cpu_rtf:.1f}x on CPU time ({'met' if max(rtf, cpu_rtf) >= 10 else 'NOT met'}). "
          "'plant alone' and 'controller alone' are "
          "simulated seconds per second spent in each; 'rest' is the simulation loop's own "
          "work per sample (reference preview, RK4 arithmetic, bookkeeping)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
