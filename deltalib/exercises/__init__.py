"""Checks for the book's exercises.

Each ``check_*`` function takes a student's answer (a number, an array or a
function), prints what is wrong and a hint when it is wrong, and returns False; it
returns True when it is right. It never raises on a wrong answer.
"""

from .ch01_intro import *  # noqa: F403
from .ch02_robot import *  # noqa: F403
from .ch03_ik import *  # noqa: F403
from .ch04_fk import *  # noqa: F403
from .ch05_velocity import *  # noqa: F403
from .ch06_dynamics import *  # noqa: F403
from .ch07_linear import *  # noqa: F403
from .ch08_paper import *  # noqa: F403
from .ch09_analysis import *  # noqa: F403
from .ch10_mpc import *  # noqa: F403
from .ch11_paper_runs import *  # noqa: F403
from .ch12_constraints import *  # noqa: F403
from .ch13_nonlinear import *  # noqa: F403
from .ch14_tracking import *  # noqa: F403
from .ch15_realtime import *  # noqa: F403
from .ch16_linear_mpc import *  # noqa: F403
from .ch17_stability import *  # noqa: F403
from .ch18_estimator import *  # noqa: F403
