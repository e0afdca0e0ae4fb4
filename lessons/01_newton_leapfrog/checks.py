"""Lesson 1's checks. They live once, in the package: demlab/course/checks_01_newton_leapfrog.py."""
from demlab.course.checks_01_newton_leapfrog import *  # noqa: F401,F403
