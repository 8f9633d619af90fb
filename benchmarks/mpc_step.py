"""How long one step of the book's linear MPC takes, against its floor and its peers.

Run from the repository root (the venv active)::

    python benchmarks/mpc_step.py            # full run (a few minutes; python-control is slow)
    python benchmarks/mpc_step.py --quick    # short run (about half a minute)

The measurements themselves live in :mod:`deltalib.realtime` (chapter 15 uses the same
functions); this script only runs them and prints the tables and the plot. Every
number is a ratio or a median measured in this one process: nothing here asserts a time.
"""

from __future__ import annotations

import argparse
import datetime
import platform
import sys
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from deltalib.realtime import (
    HORIZON,
    TIMED_METHODS,
    benchmark_table,
    format_table,
    horizon_scaling,
    nonlinear_loop,
    plot_scaling,
    step_stages,
)


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="a short run (~30 s)")
    parser.add_argument("--repeats", type=int, default=None,
                        help="repetitions of the 120-step sequence (fast path, floor)")
    parser.add_argument("--horizons", type=int, nargs="*", default=None,
                        help="horizons for the scaling (default 5 10 20 40 60 100 200; the"
                             " condensed cvxpy path is timed up to 60)")
    parser.add_argument("--plot", default="benchmarks/results/horizon_scaling.png",
                        help="where to save the scaling plot ('' for none)")
    args = parser.parse_args(argv)
    quick = args.quick
    repeats = args.repeats or (20 if quick else 100)
    print(f"# {datetime.datetime.now(datetime.timezone.utc):%Y-%m-%d %H:%M} UTC, "
          f"Python {platform.python_version()}, {platform.machine()}, "
          f"{platform.processor() or 'cpu'}")
    result = benchmark_table(HORIZON, repeats=repeats, cvxpy_repeats=1 if quick else 3,
                             rebuilt_steps=5 if quick else 10,
                             python_control_steps=1 if quick else 2,
                             python_control_horizon=5 if quick else None)
    print(format_table(result))
    print()
    stages = step_stages(HORIZON, repeats=10 if quick else 50)
    print("where the time of one fast step goes (median, us):")
    for k, v in stages.items():
        print(f"  {k:40s} {v * 1e6:8.2f}" if "max" not in k else f"  {k:40s} {v:8.1e}")
    print()
    horizons = args.horizons or ([5, 20, 60, 200] if quick else [5, 10, 20, 40, 60, 100, 200])
    sc = horizon_scaling(horizons, repeats=5 if quick else 20, sparse=True,
                         cvxpy_max_horizon=40 if quick else 60)
    print("horizon scaling (median us per step):")
    names = [k for k in sc if k in TIMED_METHODS]
    print("  p    " + "  ".join(f"{n[:22]:>22s}" for n in names)
          + "   max|du0| qp-cvxpy   cond(H)  plain cond(H)   fast/floor")
    for i, p in enumerate(sc["horizons"]):
        failure = sc["condensed failure"][i]
        print(f"  {p:<4d} " + "  ".join(f"{sc[n][i] * 1e6:22.1f}" for n in names)
              + f"   {sc['max |du0| qp vs cvxpy'][i]:17.1e}"
              + f"   {sc['Hessian condition number'][i]:.1e}"
              + f"   {sc['plain Hessian condition number'][i]:13.1e}"
              + f"   {sc['fast path (qp)'][i] / sc['floor (bare DAQP)'][i]:10.2f}"
              + (f"   condensed: {failure}" if failure else ""))
    if args.plot:
        import matplotlib

        matplotlib.use("Agg")
        Path(args.plot).parent.mkdir(parents=True, exist_ok=True)
        plot_scaling(sc, args.plot)
        print(f"  plot saved to {args.plot}")
    print()
    loops = {}
    for integ in ("rk4", "rk2"):
        loops[integ] = loop = nonlinear_loop(0.2 if quick else 1.0, integrator=integ)
        print(f"1 kHz nonlinear loop ({integ}, {loop['controller']}): real-time factor"
              f" {loop['real_time_factor']:.2f}; LinearMPC alone {loop['mpc_factor']:.1f}x"
              f" real time (median step {loop['mpc_step'] * 1e6:.0f} us);"
              f" controller alone {loop['controller_factor']:.1f}x real time"
              f" (median step {loop['controller_step'] * 1e6:.0f} us; all steps together"
              f" {loop['controller_total_factor']:.1f}x), plant dynamics alone"
              f" {loop['plant_factor']:.2f}x ({loop['plant_call'] * 1e6:.0f} us per call,"
              f" {loop['plant_calls']} calls); max tracking error"
              f" {loop['max_error_deg']:.3f} deg")
    gap = np.degrees(np.abs(loops["rk2"]["result"].y - loops["rk4"]["result"].y).max())
    print(f"largest joint-angle difference between the rk2 and rk4 loops: {gap:.1e} deg")
    return 0


if __name__ == "__main__":
    sys.exit(main())
