"""The kinds of failure a model call can end in: each error string starts with one of them.

A prediction, a reflection or a chat reply that could not be used carries an ``error`` of
the form ``"<kind>: <detail>"``; the evaluation's report counts them by kind.
"""

from __future__ import annotations

import re

# Every kind an error string can start with, parser and transport together.
ERROR_KINDS: tuple[str, ...] = (
    "empty",  # no text at all
    "no_json",  # text without any JSON object
    "bad_json",  # a '{' but no decodable object (malformed or cut off)
    "missing_field",  # task_index absent
    "bad_type",  # a field of the wrong type
    "out_of_range",  # task_index not in -1..n-1
    "truncated",  # the server stopped at max_tokens (finish_reason 'length')
    "no_frames",  # the window had no frames for a backend that needs them
    "timeout",  # the server did not answer in time, after the retry
    "connection",  # could not connect, after the retry
    "server_error",  # HTTP 5xx after the retry
    "bad_request",  # HTTP 4xx
    "too_large",  # HTTP 400: the request does not fit the server (images per prompt, context)
    "bad_response",  # HTTP 200 whose body is not a chat completion
    "internal",  # an unexpected exception inside the backend (a bug), turned into NO_ACT
    "invalid_memory",  # (reflector) the memory answer failed validation, after the repair
)


def error_kind(error: str | None) -> str | None:
    """The kind of an error string ('no_json', 'timeout', ...), or None for no error."""
    if error is None:
        return None
    return error.split(":", 1)[0].strip()


# What vLLM (and OpenAI-compatible servers like it) say when a request is too big for them:
# the context length (prompt + max_tokens), the images per prompt (--limit-mm-per-prompt).
_SIZE_REFUSAL = re.compile(
    r"maximum context length|longer than the maximum model length|context_length_exceeded"
    r"|may be provided in one prompt|limit-mm-per-prompt",
    re.IGNORECASE,
)


def is_size_refusal(message: str) -> bool:
    """Whether a server's 400 message says the request is too large for it."""
    return bool(_SIZE_REFUSAL.search(message))
