"""Lesson 10's checks. They live once, in the package: demlab/course/checks_10_granular_scenes.py."""
from demlab.course.checks_10_granular_scenes import *  # noqa: F401,F403
