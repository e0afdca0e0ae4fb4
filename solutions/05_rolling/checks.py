"""Lesson 5's checks. They live once, in the package: demlab/course/checks_05_rolling.py."""
from demlab.course.checks_05_rolling import *  # noqa: F401,F403
