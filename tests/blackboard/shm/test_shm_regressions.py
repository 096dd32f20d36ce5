"""The local blackboard's regressions tests on the shared-memory backend."""

from tests.blackboard.test_regressions import *  # noqa: F403
