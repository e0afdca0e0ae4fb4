"""Lesson 7's checks. They live once, in the package: demlab/course/checks_07_neighbours.py."""
from demlab.course.checks_07_neighbours import *  # noqa: F401,F403
