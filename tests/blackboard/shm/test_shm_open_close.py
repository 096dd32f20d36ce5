"""The local blackboard's open_close tests on the shared-memory backend."""

from tests.blackboard.test_open_close import *  # noqa: F403
