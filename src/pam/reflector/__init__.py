"""The reflector: at the end of each day, build or update the PAM memory (paper section 3.2).

    from pam.reflector import make_reflector
    reflector = make_reflector("fsm", catalog, backend="vlm", vlm=VlmConfig.for_reflector(...))
    result = reflector.reflect(day.observation(feedback=text), prior=memory)
    new_memory = result.memory  # the prior memory when result.error is set

Backends implement ``Reflector`` and see only what was perceived
(``pam.perception.DayObservation``); the result never holds an invalid memory.
"""

from pam.reflector.answer import read_memory, split_thinking
from pam.reflector.factory import make_reflector
from pam.reflector.frames import REFLECTOR_FRAMES, frame_paths, load_frames, sample_uniform
from pam.reflector.prompts import repair_request, system_prompt, user_content
from pam.reflector.reflection import MemoryKind, Reflection, Reflector
from pam.reflector.summary import day_summary
from pam.reflector.vlm import VlmReflector

__all__ = [
    "REFLECTOR_FRAMES",
    "MemoryKind",
    "Reflection",
    "Reflector",
    "VlmReflector",
    "day_summary",
    "frame_paths",
    "load_frames",
    "make_reflector",
    "read_memory",
    "repair_request",
    "sample_uniform",
    "split_thinking",
    "system_prompt",
    "user_content",
]
