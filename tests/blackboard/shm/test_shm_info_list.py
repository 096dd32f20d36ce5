"""The local blackboard's info_list tests on the shared-memory backend."""

from tests.blackboard.test_info_list import *  # noqa: F403
