"""The YAML loader every input file is read with (``pam.datafile.parse_yaml`` calls it).

PyYAML implements YAML 1.1, whose resolver reads ``1e12`` as a string (its floats need a
dot) and ``on``, ``yes`` and ``no`` as booleans (which turned the key ``on:`` of a memory's
transitions into True). This SafeLoader resolves booleans and floats as YAML 1.2 does, and
adds the guards a hostile file needs: a nesting limit checked while scanning, duplicate
keys refused, merges bounded.
"""

from __future__ import annotations

import re
from typing import Any

import yaml


class TooDeep(yaml.YAMLError):
    """Nesting past the loader's ``max_depth``, at ``problem_mark``."""

    def __init__(self, mark: yaml.Mark | None) -> None:
        self.problem_mark = mark


class DuplicateKey(yaml.YAMLError):
    """A mapping that names ``key`` twice, the second time at ``problem_mark``."""

    def __init__(self, key: str, mark: yaml.Mark) -> None:
        self.key = key
        self.problem_mark = mark


class TooLarge(yaml.YAMLError):
    """Merge keys (``<<: *a``) that expand a mapping past the loader's ``max_values``."""


class Loader(yaml.SafeLoader):
    """SafeLoader with YAML 1.2's booleans (true/false only, so ``on:`` stays the string
    'on') and floats (``1e12``, ``1E3``, ``.5e-3``); refuses duplicate keys, nesting deeper
    than ``max_depth`` (checked in the scanner, before the recursive composer runs) and
    merges that expand past ``max_values``."""

    def __init__(self, stream: str, *, max_depth: int, max_values: int) -> None:
        super().__init__(stream)
        self.max_depth = max_depth
        self.max_values = max_values
        self._depth = 0

    # Nesting is counted twice: in the scanner (block indents plus flow brackets), which is
    # iterative but slows down sharply with depth, and in the composer, which recurses.
    def add_indent(self, column: int) -> bool:
        grew = super().add_indent(column)
        if grew and len(self.indents) + self.flow_level > self.max_depth + 1:
            raise TooDeep(self.get_mark())
        return grew

    def fetch_flow_collection_start(self, TokenClass: Any) -> None:  # noqa: N803 - PyYAML's name
        if len(self.indents) + self.flow_level >= self.max_depth + 1:
            raise TooDeep(self.get_mark())
        super().fetch_flow_collection_start(TokenClass)

    def compose_node(self, parent: Any, index: Any) -> Any:
        self._depth += 1
        try:
            if self._depth > self.max_depth + 1:
                raise TooDeep(self.peek_event().start_mark)
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1

    def flatten_mapping(self, node: yaml.MappingNode) -> None:
        super().flatten_mapping(node)
        if len(node.value) > self.max_values:
            raise TooLarge()

    def construct_mapping(self, node: yaml.Node, deep: bool = False) -> dict[Any, Any]:
        if isinstance(node, yaml.MappingNode):
            seen = set()
            for key, _ in node.value:
                if isinstance(key, yaml.ScalarNode) and key.tag != "tag:yaml.org,2002:merge":
                    if (key.tag, key.value) in seen:
                        raise DuplicateKey(key.value, key.start_mark)
                    seen.add((key.tag, key.value))
        return super().construct_mapping(node, deep=deep)


_BOOL = "tag:yaml.org,2002:bool"
_FLOAT = "tag:yaml.org,2002:float"
Loader.yaml_implicit_resolvers = {
    ch: [(tag, rx) for tag, rx in resolvers if tag not in (_BOOL, _FLOAT)]
    for ch, resolvers in yaml.SafeLoader.yaml_implicit_resolvers.items()
}
Loader.add_implicit_resolver(
    _BOOL, re.compile(r"^(?:true|True|TRUE|false|False|FALSE)$"), list("tTfF")
)
# PyYAML's YAML 1.1 float needs a dot, so '1e12' was a string; the exponent is optional
# here and the dot is optional when there is an exponent. (The float resolver must not
# match plain integers: it is tried before the int one.)
_FLOAT_RX = re.compile(
    r"""^(?:[-+]?[0-9][0-9_]*\.[0-9_]*(?:[eE][-+]?[0-9]+)?
    |[-+]?[0-9][0-9_]*[eE][-+]?[0-9]+
    |[-+]?\.[0-9][0-9_]*(?:[eE][-+]?[0-9]+)?
    |[-+]?[0-9][0-9_]*(?::[0-5]?[0-9])+\.[0-9_]*
    |[-+]?\.(?:inf|Inf|INF)
    |\.(?:nan|NaN|NAN))$""",
    re.VERBOSE,
)
for _ch in "-+0123456789.":
    # First in each list, as PyYAML has it, so '1e3' is a float before anything else.
    Loader.yaml_implicit_resolvers.setdefault(_ch, []).insert(0, (_FLOAT, _FLOAT_RX))
