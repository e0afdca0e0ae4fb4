"""Lesson 2's checks. They live once, in the package: demlab/course/checks_02_normal_contact.py."""
from demlab.course.checks_02_normal_contact import *  # noqa: F401,F403
