"""Lesson 6's checks. They live once, in the package: demlab/course/checks_06_algorithm.py."""
from demlab.course.checks_06_algorithm import *  # noqa: F401,F403
