"""The MPC without active limits is a linear controller: its state-space form and loops.

While no limit is active, the QP's solution is ``z* = -H^{-1} f`` with ``f`` linear in
the estimate, the last input and the reference, and the estimator is linear too. So
one MPC step is a linear, time-invariant map from ``[y(k); r(k)]`` to ``u(k)`` with the
estimator's ``x(k|k-1)`` and the last input ``u(k-1)`` as its states. Written as a
discrete :class:`control.StateSpace`, python-control can then close the loop, compute
poles, step and frequency responses, and stability margins (chapter 16).

Signals are deviations from the controller's nominal point (``u_nominal``,
``y_nominal``; absolute values when these are zero, as for the paper's model), and the
reference is held constant over the preview.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import control as ct
import numpy as np

if TYPE_CHECKING:  # only for the annotations: controller.py imports this module
    from .controller import LinearMPC

__all__ = ["closed_loop", "input_loop", "unconstrained_controller"]


def unconstrained_controller(mpc: LinearMPC) -> ct.StateSpace:
    """The MPC as a linear controller, valid while no limit is active.

    Parameters
    ----------
    mpc : LinearMPC
        The controller (either backend, any horizons, disturbance model and terminal
        cost).

    Returns
    -------
    control.StateSpace
        Discrete, with ``dt = mpc.dt``; inputs the measured outputs then the references
        (named like the model's outputs, the references with ``r_`` in front), outputs
        the inputs ``u`` (named like the model's inputs), states ``x(k|k-1)`` (plant
        then disturbance) and ``u(k-1)``. From :meth:`LinearMPC.reset` it gives the same
        inputs as :meth:`LinearMPC.step` for any sequence of measurements and constant
        references under which no limit becomes active.

    Raises
    ------
    ValueError
        If the unconstrained optimum is not a linear function of the signals: an input
        weight with ``u_target`` away from ``u_nominal`` adds a constant term.
    """
    qp = mpc.qp
    nx, nu, ny, p = mpc.nx, mpc.nu, mpc.ny, mpc.horizon
    n = nx + nu
    nv = mpc.control_horizon * nu
    Fv = qp.F[:nv]
    if np.any(np.abs(Fv[:, -1]) > 1e-12 * max(1.0, float(np.abs(Fv).max()))):
        raise ValueError(
            "LinearMPC.unconstrained_controller: the unconstrained optimum has a constant"
            " term (an input_weight pulls the inputs towards a u_target other than"
            " u_nominal), so it is affine, not linear; set u_target = u_nominal or"
            " input_weight = 0"
        )
    Hv = qp.H[:nv, :nv]
    try:
        Hinv_F = np.linalg.solve(Hv, Fv[:, : n + p * ny])
    except np.linalg.LinAlgError as exc:
        raise ValueError(
            "LinearMPC.unconstrained_controller: the QP Hessian is singular, so the"
            " unconstrained QP has no unique solution; give positive weights"
        ) from exc
    F_X, F_r = Hinv_F[:, :n], Hinv_F[:, n:]
    E0 = np.zeros((nu, nv))
    E0[:, :nu] = np.eye(nu)
    Kbar = qp.prediction.gain
    Tr = np.tile(np.eye(ny), (p, 1))  # the reference held over the preview
    M, C = mpc.kalman_gain, mpc.C
    # X0 = [x(k|k); u(k-1)] = Sx xi + Sy y with xi = [x(k|k-1); u(k-1)]
    Sx = np.eye(n)
    Sx[:nx, :nx] -= M @ C
    Sy = np.vstack([M, np.zeros((nu, ny))])
    sel_u = np.hstack([np.zeros((nu, nx)), np.eye(nu)])
    G_X = -E0 @ F_X - Kbar + sel_u  # u(k) = K_X X0 + K_r r (K_X, K_r: G_X, G_r here)
    G_r = -E0 @ F_r @ Tr
    Cc, Dy = G_X @ Sx, G_X @ Sy
    Ahat = np.zeros((n, n))
    Ahat[:nx, :nx] = mpc.A
    Bhat = np.vstack([mpc.B, np.eye(nu)])
    Ac = Ahat @ Sx + Bhat @ Cc
    Bc = np.hstack([Ahat @ Sy + Bhat @ Dy, Bhat @ G_r])
    Dc = np.hstack([Dy, G_r])
    y_names = list(mpc.output_names)
    states = ([f"xhat_{s}" for s in _plant_state_names(mpc)]
              + [f"dhat[{i}]" for i in range(nx - mpc.nx_plant)]
              + [f"{u}_prev" for u in mpc.input_names])
    return ct.ss(Ac, Bc, Cc, Dc, mpc.dt, inputs=y_names + [f"r_{y}" for y in y_names],
                 outputs=list(mpc.input_names), states=states, name="mpc")


def _plant_state_names(mpc: LinearMPC) -> list[str]:
    labels = list(getattr(mpc.model, "state_labels", []))
    if len(labels) != mpc.nx_plant:
        labels = [f"x[{i}]" for i in range(mpc.nx_plant)]
    return labels


def _discrete_plant(mpc: LinearMPC, plant: ct.StateSpace | None) -> ct.StateSpace:
    """The plant at the controller's sample time (zero-order hold), named as the MPC's."""
    plant = mpc.model if plant is None else plant
    if not isinstance(plant, ct.StateSpace):
        raise TypeError(
            f"closed_loop: plant must be a control.StateSpace, got {type(plant).__name__}"
        )
    if plant.ninputs != mpc.nu or plant.noutputs != mpc.ny:
        raise ValueError(
            f"closed_loop: the plant has {plant.ninputs} inputs and {plant.noutputs}"
            f" outputs, the controller {mpc.nu} and {mpc.ny}; give a plant of the same size"
        )
    if plant.isctime():
        plant = ct.sample_system(plant, mpc.dt, method="zoh")
    elif plant.dt is not True and not np.isclose(float(plant.dt), mpc.dt):
        raise ValueError(
            f"closed_loop: the discrete plant has dt = {plant.dt} s, the controller"
            f" {mpc.dt} s; give the continuous plant or one sampled at {mpc.dt} s"
        )
    return ct.ss(plant.A, plant.B, plant.C, plant.D, mpc.dt, inputs=list(mpc.input_names),
                 outputs=list(mpc.output_names), name="plant")


def closed_loop(mpc: LinearMPC, plant: ct.StateSpace | None = None) -> ct.StateSpace:
    """The loop of :func:`unconstrained_controller` around a plant, from ``r`` to ``[y; u]``.

    Closed with :func:`control.interconnect` by signal names: the plant's outputs are
    the controller's measured outputs, the controller's outputs the plant's inputs.

    Parameters
    ----------
    mpc : LinearMPC
        The controller.
    plant : control.StateSpace, optional
        The plant (continuous, sampled here with zero-order hold at ``mpc.dt``, or
        discrete at ``mpc.dt``); default the controller's own model (the nominal loop).
        Use another one to test robustness (a different model, a heavier payload).

    Returns
    -------
    control.StateSpace
        Inputs ``r_<output>``, outputs the plant's outputs then the inputs ``u``.
    """
    ctrl = unconstrained_controller(mpc)
    sysp = _discrete_plant(mpc, plant)
    y_names, u_names = list(mpc.output_names), list(mpc.input_names)
    return ct.interconnect(
        [sysp, ctrl], inplist=[f"r_{y}" for y in y_names],
        inputs=[f"r_{y}" for y in y_names], outlist=y_names + u_names,
        outputs=y_names + u_names, name="closed_loop",
    )


def input_loop(mpc: LinearMPC, plant: ct.StateSpace | None = None) -> ct.StateSpace:
    """The loop transfer function at the plant input, ``L_loop(z) = -K_y(z) G(z)``.

    Cut the loop at the plant's inputs: a signal entering the plant there comes back,
    through the plant ``G(z)`` and the controller ``K_y(z)`` (reference zero), as
    ``-L_loop`` times itself. The gain and phase margins, the sensitivity
    ``S = (I + L_loop)^{-1}`` and the complementary sensitivity
    ``S_c = L_loop (I + L_loop)^{-1}`` at the input come from this ``L_loop`` (the
    book's script L).

    Parameters
    ----------
    mpc : LinearMPC
        The controller.
    plant : control.StateSpace, optional
        As in :func:`closed_loop`.

    Returns
    -------
    control.StateSpace
        Inputs ``<input>_in`` (the cut plant inputs), outputs ``<input>_back`` (minus
        the controller's outputs), so that ``L_loop`` is square.
    """
    ctrl = unconstrained_controller(mpc)
    sysp = _discrete_plant(mpc, plant)
    y_names, u_names = list(mpc.output_names), list(mpc.input_names)
    ny = len(y_names)
    plant_cut = ct.ss(sysp.A, sysp.B, sysp.C, sysp.D, mpc.dt,
                      inputs=[f"{u}_in" for u in u_names], outputs=y_names, name="plant_cut")
    ctrl_y = ct.ss(ctrl.A, ctrl.B[:, :ny], -ctrl.C, -ctrl.D[:, :ny], mpc.dt, inputs=y_names,
                   outputs=[f"{u}_back" for u in u_names], name="minus_ctrl")
    return ct.interconnect(
        [plant_cut, ctrl_y], inplist=[f"{u}_in" for u in u_names],
        inputs=[f"{u}_in" for u in u_names], outlist=[f"{u}_back" for u in u_names],
        outputs=[f"{u}_back" for u in u_names], name="input_loop",
    )
