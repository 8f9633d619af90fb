"""DeltaRobot's presets and its refusal of robots without dynamics."""

from __future__ import annotations

import pytest

from deltalib import DeltaRobot


def test_preset_accepts_a_robot_and_refuses_other_types():
    robot = DeltaRobot.preset("book_default")
    assert DeltaRobot.preset(robot) is robot
    with pytest.raises(TypeError, match="preset name .* or a DeltaRobot, got None"):
        DeltaRobot.preset(None)
    with pytest.raises(ValueError, match="unknown robot preset"):
        DeltaRobot.preset("irb")


def test_a_robot_with_every_mass_zero_is_refused():
    zero = dict(upper_arm_mass=0.0, motor_inertia=0.0, elbow_mass=0.0, forearm_mass=0.0,
                platform_mass=0.0, payload=0.0)
    with pytest.raises(ValueError, match="every mass and inertia is zero"):
        DeltaRobot(**zero)
    # one positive mass is enough for a regular mass matrix
    DeltaRobot(**{**zero, "platform_mass": 0.3})
