"""The local blackboard's buffers tests on the shared-memory backend."""

from tests.blackboard.test_buffers import *  # noqa: F403
