"""The local blackboard's messages tests on the shared-memory backend."""

from tests.blackboard.test_messages import *  # noqa: F403
