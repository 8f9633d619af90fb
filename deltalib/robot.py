"""The delta robot's parameters: geometry, masses, limits, and named presets.

Frames and conventions (the book's public contract, see ``DESIGN.md``):

* origin at the centre of the base plane, ``z`` up, the platform below the base
  (``z < 0``);
* arm ``i`` (``i = 0, 1, 2`` in code, 1, 2, 3 in the text) has its actuated joint at
  ``base_radius * u_i`` with ``u_i = (cos a_i, sin a_i, 0)`` and azimuths
  ``a = (-90, 30, 150)`` degrees;
* ``theta_i = 0`` is the upper arm horizontal and pointing radially outward, positive
  ``theta_i`` swings the elbow down;
* the platform joint of arm ``i`` sits at ``p + platform_radius * u_i``.

All quantities are SI: metres, kilograms, kg m^2, newton metres, radians.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

__all__ = ["AZIMUTHS_DEG", "DeltaRobot"]

#: Azimuths of the three arms in degrees, measured from +x towards +y.
AZIMUTHS_DEG: tuple[float, float, float] = (-90.0, 30.0, 150.0)


def _frozen(array: np.ndarray) -> np.ndarray:
    array.flags.writeable = False
    return array


def _positive(name: str, value: float) -> None:
    if not (isinstance(value, (int, float, np.floating, np.integer)) and math.isfinite(value)):
        raise ValueError(f"DeltaRobot: {name} must be a finite number, got {value!r}")
    if value <= 0:
        raise ValueError(f"DeltaRobot: {name} must be positive, got {value!r}")


def _nonnegative(name: str, value: float) -> None:
    if not (isinstance(value, (int, float, np.floating, np.integer)) and math.isfinite(value)):
        raise ValueError(f"DeltaRobot: {name} must be a finite number, got {value!r}")
    if value < 0:
        raise ValueError(f"DeltaRobot: {name} must not be negative, got {value!r}")


@dataclass(frozen=True)
class DeltaRobot:
    """A rotary-actuated 3-DOF delta robot.

    Every parameter has a default, so ``DeltaRobot()`` is the book's default robot and
    ``DeltaRobot(base_radius=..., platform_radius=..., upper_arm=..., forearm=...)``
    builds a robot from its geometry alone (masses, limits and inertias keep their
    defaults). The object is immutable: use :meth:`replace` (or
    :meth:`with_payload`) to change a value.

    Parameters
    ----------
    base_radius : float, default 0.15
        Distance from the base centre to each actuated joint axis, in m.
    platform_radius : float, default 0.04
        Distance from the platform centre to each forearm's platform joint, in m.
    upper_arm : float, default 0.25
        Length of each upper arm (actuated link), joint axis to elbow, in m.
    forearm : float, default 0.60
        Length of each forearm (parallelogram), elbow to platform joint, in m.
    upper_arm_mass : float, default 0.40
        Mass of one upper arm, in kg.
    upper_arm_com : float, default 0.5
        Position of the upper arm's centre of mass as a fraction of ``upper_arm``,
        measured from the joint axis (0.5 for a uniform tube).
    upper_arm_inertia : float or None, default None
        Moment of inertia of one upper arm about its joint axis, in kg m^2. ``None``
        means a uniform slender rod: ``upper_arm_mass * upper_arm**2 / 3``.
    motor_inertia : float, default 2.0e-3
        Rotor and gearbox inertia reflected to the joint axis, in kg m^2
        (rotor inertia times gear ratio squared).
    elbow_mass : float, default 0.05
        Hardware lumped at each elbow (ball joints, bracket), in kg.
    forearm_mass : float, default 0.10
        Mass of one forearm parallelogram (both rods and their cross-links), in kg.
    forearm_mass_split : float, default 0.5
        Fraction of ``forearm_mass`` lumped at the elbow; the rest goes to the
        platform. 0.5 splits each rod's mass equally between its two ends.
    platform_mass : float, default 0.30
        Mass of the travelling platform (end effector) without payload, in kg.
    payload : float, default 0.0
        Mass carried by the platform, in kg.
    gravity : float, default 9.81
        Gravitational acceleration along ``-z``, in m/s^2.
    torque_limit : float, default 10.0
        Largest magnitude of each joint torque, in N m.
    theta_min, theta_max : float, default -40 deg, 90 deg (in rad)
        Joint limits of each actuated joint, in rad.
    name : str, default "book default"
        A label used in plots and messages.
    source : str
        Where the numbers come from, and which of them are assumed.

    Raises
    ------
    ValueError
        If a length is not positive, a mass or inertia is negative, a value is not
        finite, the joint limits are inconsistent, or the geometry cannot be assembled
        at its home pose ``theta = (0, 0, 0)``.

    Examples
    --------
    >>> from deltalib import DeltaRobot
    >>> robot = DeltaRobot()
    >>> robot.upper_arm
    0.25
    >>> DeltaRobot.abb_irb360().forearm
    1.244
    """

    base_radius: float = 0.15
    platform_radius: float = 0.04
    upper_arm: float = 0.25
    forearm: float = 0.60
    upper_arm_mass: float = 0.40
    upper_arm_com: float = 0.5
    upper_arm_inertia: float | None = None
    motor_inertia: float = 2.0e-3
    elbow_mass: float = 0.05
    forearm_mass: float = 0.10
    forearm_mass_split: float = 0.5
    platform_mass: float = 0.30
    payload: float = 0.0
    gravity: float = 9.81
    torque_limit: float = 10.0
    theta_min: float = math.radians(-40.0)
    theta_max: float = math.radians(90.0)
    name: str = "book default"
    source: str = field(
        default=(
            "Book default: a laboratory-size delta robot chosen for teaching. All values "
            "are assumed (not measured): proportions like a small pick-and-place robot, "
            "aluminium upper arms, carbon forearms, a 10:1 geared servo per joint."
        ),
        compare=False,
    )

    #: Names accepted by :meth:`preset`.
    PRESETS: ClassVar[tuple[str, ...]] = ("book_default", "abb_irb360")

    def __post_init__(self) -> None:
        for name in ("base_radius", "platform_radius", "upper_arm", "forearm", "gravity",
                     "torque_limit"):
            _positive(name, getattr(self, name))
        for name in ("upper_arm_mass", "motor_inertia", "elbow_mass", "forearm_mass",
                     "platform_mass", "payload"):
            _nonnegative(name, getattr(self, name))
        if self.upper_arm_inertia is not None:
            _nonnegative("upper_arm_inertia", self.upper_arm_inertia)
        moving = (self.upper_arm_mass, self.motor_inertia, self.elbow_mass, self.forearm_mass,
                  self.platform_mass, self.payload, self.upper_arm_inertia or 0.0)
        if not any(value > 0 for value in moving):
            raise ValueError(
                "DeltaRobot: every mass and inertia is zero, so the robot has no dynamics"
                " (its mass matrix is zero); give at least one positive mass, e.g."
                " platform_mass=0.3"
            )
        for name in ("upper_arm_com", "forearm_mass_split"):
            value = getattr(self, name)
            _nonnegative(name, value)
            if value > 1:
                raise ValueError(f"DeltaRobot: {name} is a fraction in [0, 1], got {value!r}")
        for name in ("theta_min", "theta_max"):
            value = getattr(self, name)
            if not math.isfinite(value):
                raise ValueError(f"DeltaRobot: {name} must be finite, got {value!r}")
        if not self.theta_min < self.theta_max:
            raise ValueError(
                f"DeltaRobot: theta_min ({math.degrees(self.theta_min):.1f} deg) must be "
                f"below theta_max ({math.degrees(self.theta_max):.1f} deg)"
            )
        if not (-math.pi < self.theta_min and self.theta_max < math.pi):
            raise ValueError("DeltaRobot: joint limits must lie strictly inside (-180, 180) deg")
        if self.platform_radius >= self.base_radius + self.upper_arm:
            raise ValueError(
                "DeltaRobot: platform_radius must be smaller than base_radius + upper_arm, "
                f"got {self.platform_radius:.4g} >= {self.base_radius + self.upper_arm:.4g}"
            )
        reach = self.base_radius + self.upper_arm - self.platform_radius
        if self.forearm <= reach:
            raise ValueError(
                "DeltaRobot: the forearms are too short to hang the platform below the base "
                f"at theta = 0: forearm = {self.forearm:.4g} m must exceed base_radius + "
                f"upper_arm - platform_radius = {reach:.4g} m"
            )

    # ------------------------------------------------------------------ presets
    @classmethod
    def book_default(cls) -> DeltaRobot:
        """The book's default robot (same as ``DeltaRobot()``).

        Returns
        -------
        DeltaRobot
            A laboratory-size robot; every number is assumed, see ``source``.
        """
        return cls()

    @classmethod
    def abb_irb360(cls) -> DeltaRobot:
        """An ABB IRB 360-sized robot, geometry from Williams (2016).

        Williams, "The Delta Parallel Robot: Kinematics Solutions", gives the
        equilateral-triangle sides ``sB = 0.567`` m (base) and ``sP = 0.076`` m
        (platform) and the link lengths ``L = 0.524`` m and ``l = 1.244`` m for an
        ABB IRB 360-1/1600-like robot. The joint-to-centre distances are
        ``base_radius = sB*sqrt(3)/6`` (the inradius of the base triangle, since the
        motors sit at the triangle's side midpoints) and
        ``platform_radius = sP*sqrt(3)/3`` (the circumradius of the platform triangle,
        since the forearms meet its vertices).

        Returns
        -------
        DeltaRobot
            Geometry taken from Williams; the masses, inertias and limits are
            assumed (scaled from the book's default robot), not data of ABB.
        """
        sB, sP = 0.567, 0.076
        return cls(
            base_radius=sB * math.sqrt(3) / 6,
            platform_radius=sP * math.sqrt(3) / 3,
            upper_arm=0.524,
            forearm=1.244,
            upper_arm_mass=1.5,
            motor_inertia=0.05,
            elbow_mass=0.2,
            forearm_mass=0.6,
            platform_mass=1.0,
            torque_limit=150.0,
            theta_min=math.radians(-40.0),
            theta_max=math.radians(90.0),
            name="ABB IRB 360 (Williams 2016 geometry)",
            source=(
                "Geometry from Williams (2016), 'The Delta Parallel Robot: Kinematics "
                "Solutions' (sB = 0.567, sP = 0.076, L = 0.524, l = 1.244 m). Masses, "
                "inertias, torque and joint limits are assumed, not ABB data."
            ),
        )

    @classmethod
    def preset(cls, name: str | DeltaRobot) -> DeltaRobot:
        """Build a named preset.

        Parameters
        ----------
        name : str or DeltaRobot
            One of :attr:`PRESETS` (``"book_default"``, ``"abb_irb360"``); a robot is
            returned as it is, so that every function can take either.

        Returns
        -------
        DeltaRobot
            The preset robot.

        Raises
        ------
        TypeError
            If ``name`` is neither a string nor a robot.
        ValueError
            If the name is unknown; the message lists the known names.
        """
        if isinstance(name, DeltaRobot):
            return name
        if not isinstance(name, str):
            raise TypeError(
                f"DeltaRobot.preset: name must be a preset name ({', '.join(cls.PRESETS)})"
                f" or a DeltaRobot, got {name!r} ({type(name).__name__})"
            )
        key = name.strip().lower().replace("-", "_").replace(" ", "_")
        if key not in cls.PRESETS:
            raise ValueError(
                f"unknown robot preset {name!r}; choose one of {', '.join(cls.PRESETS)}"
            )
        return getattr(cls, key)()

    # ---------------------------------------------------------------- helpers
    def replace(self, **changes: float) -> DeltaRobot:
        """Return a copy with some parameters changed (validated again).

        Parameters
        ----------
        **changes
            Parameter names and their new values.

        Returns
        -------
        DeltaRobot
            The changed robot.
        """
        return dataclasses.replace(self, **changes)

    def with_payload(self, payload: float) -> DeltaRobot:
        """Return a copy of this robot carrying ``payload`` kg on its platform.

        Parameters
        ----------
        payload : float
            Payload mass in kg (non-negative).

        Returns
        -------
        DeltaRobot
            The same robot with the payload changed.
        """
        return self.replace(payload=payload)

    # The three geometric arrays below are computed once per robot (the robot is
    # immutable) and returned read-only: kinematics and dynamics use them in every call.
    @functools.cached_property
    def azimuths(self) -> np.ndarray:
        """Arm azimuths ``a_i`` in rad, shape (3,), read-only."""
        return _frozen(np.radians(np.array(AZIMUTHS_DEG)))

    @functools.cached_property
    def arm_directions(self) -> np.ndarray:
        """Unit vectors ``u_i = (cos a_i, sin a_i, 0)``, one row per arm, shape (3, 3)."""
        a = self.azimuths
        return _frozen(np.column_stack([np.cos(a), np.sin(a), np.zeros(3)]))

    @functools.cached_property
    def base_joints(self) -> np.ndarray:
        """Positions of the three actuated joints ``base_radius * u_i``, shape (3, 3), m."""
        return _frozen(self.base_radius * self.arm_directions)

    @property
    def upper_arm_joint_inertia(self) -> float:
        """Upper arm inertia about its joint axis in kg m^2 (rod formula if not given)."""
        if self.upper_arm_inertia is not None:
            return float(self.upper_arm_inertia)
        return self.upper_arm_mass * self.upper_arm**2 / 3.0

    @property
    def moving_platform_mass(self) -> float:
        """Platform mass plus payload, in kg (without the forearms' share)."""
        return self.platform_mass + self.payload

    @property
    def joint_limits(self) -> tuple[float, float]:
        """``(theta_min, theta_max)`` in rad."""
        return (self.theta_min, self.theta_max)

    def describe(self) -> str:
        """A short multi-line summary of the robot, for notebooks.

        Returns
        -------
        str
            Geometry in mm, masses in kg, limits in degrees and N m, and the source.
        """
        return (
            f"{self.name}\n"
            f"  base radius {1e3 * self.base_radius:.1f} mm, platform radius "
            f"{1e3 * self.platform_radius:.1f} mm\n"
            f"  upper arm {1e3 * self.upper_arm:.1f} mm, forearm {1e3 * self.forearm:.1f} mm\n"
            f"  masses: upper arm {self.upper_arm_mass} kg, elbow {self.elbow_mass} kg, "
            f"forearm {self.forearm_mass} kg, platform {self.platform_mass} kg, "
            f"payload {self.payload} kg\n"
            f"  joint limits [{math.degrees(self.theta_min):.0f}, "
            f"{math.degrees(self.theta_max):.0f}] deg, torque limit {self.torque_limit} N m\n"
            f"  source: {self.source}"
        )
