"""The local blackboard's listeners tests on the shared-memory backend."""

from tests.blackboard.test_listeners import *  # noqa: F403
