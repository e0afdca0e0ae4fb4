"""Lesson 8's checks. They live once, in the package: demlab/course/checks_08_initial_states.py."""
from demlab.course.checks_08_initial_states import *  # noqa: F401,F403
