"""The reflector: at the end of each day, build or update the PAM memory (paper section 3.2).

    from pam.reflector import VlmReflector, DayMaterial
    with VlmReflector("fsm", catalog=catalog) as r:
        result = r.reflect(DayMaterial(day=2, frames=paths, summary=text), prior=memory)
    new_memory = result.memory  # the prior memory when result.error is set

Backends implement ``Reflector``; the result never holds an invalid memory.
"""

from pam.reflector.answer import read_memory, split_thinking
from pam.reflector.frames import REFLECTOR_FRAMES, frame_paths, load_frames, sample_uniform
from pam.reflector.prompts import repair_request, system_prompt, user_content
from pam.reflector.reflection import DayMaterial, MemoryKind, Reflection, Reflector
from pam.reflector.vlm import VlmReflector

__all__ = [
    "REFLECTOR_FRAMES",
    "DayMaterial",
    "MemoryKind",
    "Reflection",
    "Reflector",
    "VlmReflector",
    "frame_paths",
    "load_frames",
    "read_memory",
    "repair_request",
    "sample_uniform",
    "split_thinking",
    "system_prompt",
    "user_content",
]
