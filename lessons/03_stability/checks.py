"""Lesson 3's checks. They live once, in the package: demlab/course/checks_03_stability.py."""
from demlab.course.checks_03_stability import *  # noqa: F401,F403
