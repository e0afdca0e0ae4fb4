"""Lesson 9's checks. They live once, in the package: demlab/course/checks_09_compaction.py."""
from demlab.course.checks_09_compaction import *  # noqa: F401,F403
