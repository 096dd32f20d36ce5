"""The wire format of the fawkes network layer (re-exported from :mod:`fawkes._wire`).

The codec lives below the blackboard because the shared-memory blackboard's local channel
speaks it too; see :mod:`fawkes._wire` for the frame layouts. Every public name of
:mod:`fawkes._wire` (its ``__all__``) is a name of this module.
"""

from fawkes import _wire
from fawkes._wire import *  # noqa: F403 - the one re-export of the codec

__all__ = list(_wire.__all__)
