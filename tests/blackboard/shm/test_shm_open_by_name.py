"""The local blackboard's open_by_name tests on the shared-memory backend."""

from tests.blackboard.test_open_by_name import *  # noqa: F403
