"""The local blackboard's data_flow tests on the shared-memory backend."""

from tests.blackboard.test_data_flow import *  # noqa: F403
