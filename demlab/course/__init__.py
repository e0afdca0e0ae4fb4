"""The course's checks, one module per lesson (checks_NN_topic.py): the stages, points and
reference values that grade a lesson's exercises, and the plausible wrong answers each stage must
catch (WRONG). They live here, once: `solutions/NN_topic/checks.py` and the student's
`lessons/NN_topic/checks.py` only import them, so the instructor's and the student's graders
cannot drift apart."""
