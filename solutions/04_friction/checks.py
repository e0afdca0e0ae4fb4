"""Lesson 4's checks. They live once, in the package: demlab/course/checks_04_friction.py."""
from demlab.course.checks_04_friction import *  # noqa: F401,F403
