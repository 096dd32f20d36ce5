"""The local blackboard's stress tests on the shared-memory backend."""

from tests.blackboard.test_stress import *  # noqa: F403
