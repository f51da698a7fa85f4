"""The VLM plumbing that System 2's predictor and reflector share.

- ``chat``: ``VlmConfig`` and ``ChatClient``, an OpenAI-compatible chat-completions client
  (vLLM, Ollama, ...) that never raises; ``ChatStats`` counts calls and tokens.
- ``json_text``: the JSON object in a model's free-text answer.
- ``images``: side-by-side camera pairs, JPEG re-encoding, data URLs.
- ``errors``: the kinds an error string starts with.
"""

from pam.vlm.chat import ChatClient, ChatReply, ChatStats, VlmConfig
from pam.vlm.errors import ERROR_KINDS, error_kind
from pam.vlm.images import data_url, is_jpeg, side_by_side, to_jpeg
from pam.vlm.json_text import extract_json_object

__all__ = [
    "ERROR_KINDS",
    "ChatClient",
    "ChatReply",
    "ChatStats",
    "VlmConfig",
    "data_url",
    "error_kind",
    "extract_json_object",
    "is_jpeg",
    "side_by_side",
    "to_jpeg",
]
