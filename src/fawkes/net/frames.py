"""The wire format of the fawkes network layer (re-exported from :mod:`fawkes._wire`).

The codec lives below the blackboard because the shared-memory blackboard's local channel
speaks it too; see :mod:`fawkes._wire` for the frame layouts.
"""

from fawkes._wire import (
    FLAG_CHANGED,
    KIND_DATA,
    KIND_MESSAGE,
    MAGIC,
    MAX_FRAME_SIZE,
    MAX_JSON_SIZE,
    VERSION,
    ZERO_SERIAL,
    DataFrame,
    DataMatcher,
    MessageFrame,
    data_header,
    decode_data,
    decode_json,
    decode_message,
    encode_data,
    encode_json,
    encode_message,
    message_from_frame,
)

__all__ = [
    "FLAG_CHANGED",
    "KIND_DATA",
    "KIND_MESSAGE",
    "MAGIC",
    "MAX_FRAME_SIZE",
    "MAX_JSON_SIZE",
    "VERSION",
    "ZERO_SERIAL",
    "DataFrame",
    "DataMatcher",
    "MessageFrame",
    "data_header",
    "decode_data",
    "decode_json",
    "decode_message",
    "encode_data",
    "encode_json",
    "encode_message",
    "message_from_frame",
]
