r"""Bounded, YAML 1.2-style reading of robot description files.

``yaml.safe_load`` constructs no arbitrary objects, but it still (a) expands
anchors and aliases without limit — a file of a few hundred bytes with eight
levels of ``&a [*b, *b, ...]`` describes billions of nodes, and anything that
walks the result (validation, ``repr`` in an error message) takes minutes and
gigabytes — and (b) resolves plain scalars by YAML 1.1 rules: ``1:30`` is the
sexagesimal integer 90, ``1e3`` (no dot) is the *string* "1e3", ``012`` is octal
10 and ``yes``/``on`` are booleans.

:func:`load` bounds the work up front — the text length (:data:`MAX_BYTES`) and
the number of nodes with every alias expanded (:data:`MAX_NODES`, counted on the
composed node graph before any Python object is built) — and resolves plain
scalars by the YAML 1.2 core schema: integers ``[-+]?[0-9]+`` (and ``0o``/``0x``),
floats ``[-+]?(\.[0-9]+|[0-9]+(\.[0-9]*)?)([eE][-+]?[0-9]+)?`` and
``.inf``/``.nan``, booleans ``true``/``false`` only, ``null``/``~``; everything
else is a string.
"""

from __future__ import annotations

import math
import re
from typing import Any

import yaml

#: Largest description text accepted [bytes] (the catalog's files are ~3 kB).
MAX_BYTES = 1_000_000
#: Largest number of YAML nodes, every alias expanded (a 7-joint arm has ~300).
MAX_NODES = 100_000
#: Deepest nesting of sequences and mappings (a description needs 4).
MAX_DEPTH = 32

_INT = "tag:yaml.org,2002:int"
_FLOAT = "tag:yaml.org,2002:float"
_BOOL = "tag:yaml.org,2002:bool"
_INT_RE = re.compile(r"^(?:[-+]?[0-9]+|0o[0-7]+|0x[0-9a-fA-F]+)$")
_FLOAT_RE = re.compile(
    r"^(?:[-+]?(?:\.[0-9]+|[0-9]+(?:\.[0-9]*)?)(?:[eE][-+]?[0-9]+)?"
    r"|[-+]?\.(?:inf|Inf|INF)|\.(?:nan|NaN|NAN))$"
)
_BOOL_RE = re.compile(r"^(?:true|True|TRUE|false|False|FALSE)$")


class YAMLLimitError(ValueError):
    """The text is larger, or expands to more nodes, than the bounds allow."""


class _Loader(yaml.SafeLoader):
    """SafeLoader with the YAML 1.2 core-schema scalar resolution."""


_Loader.yaml_implicit_resolvers = {
    first: [(tag, rx) for tag, rx in resolvers if tag not in (_INT, _FLOAT, _BOOL)]
    for first, resolvers in yaml.SafeLoader.yaml_implicit_resolvers.items()
}
_Loader.add_implicit_resolver(_BOOL, _BOOL_RE, list("tTfF"))
_Loader.add_implicit_resolver(_INT, _INT_RE, list("-+0123456789"))
_Loader.add_implicit_resolver(_FLOAT, _FLOAT_RE, list("-+.0123456789"))


def _construct_int(loader: yaml.SafeLoader, node: yaml.ScalarNode) -> int:
    text = str(loader.construct_scalar(node))
    if text.startswith(("0o", "0x")):
        return int(text, 0)
    return int(text, 10)  # YAML 1.2: a leading 0 is decimal, not octal


def _construct_float(loader: yaml.SafeLoader, node: yaml.ScalarNode) -> float:
    text = str(loader.construct_scalar(node))
    low = text.lower()
    if low.endswith(".inf"):
        return -math.inf if low.startswith("-") else math.inf
    if low == ".nan":
        return math.nan
    return float(text)


def _construct_bool(loader: yaml.SafeLoader, node: yaml.ScalarNode) -> bool:
    return str(loader.construct_scalar(node)).lower() == "true"


_Loader.add_constructor(_INT, _construct_int)
_Loader.add_constructor(_FLOAT, _construct_float)
_Loader.add_constructor(_BOOL, _construct_bool)


def expanded_size(node: yaml.Node, limit: int) -> int:
    """Return the number of nodes under ``node`` with aliases expanded (capped).

    Shared (aliased) nodes are counted once per use, in time linear in the number
    of distinct nodes (iterative depth-first search, so deep nesting cannot
    overflow the stack); the count saturates at ``limit + 1``.

    Raises:
        YAMLLimitError: a recursive alias (a node that contains itself).
    """
    size: dict[int, int] = {}  # per call: node identity -> expanded size
    active: set[int] = set()
    stack: list[tuple[yaml.Node, bool]] = [(node, False)]
    while stack:
        n, children_done = stack.pop()
        key = id(n)
        if children_done:
            active.discard(key)
            size[key] = min(1 + sum(size[id(c)] for c in _children(n)), limit + 1)
            continue
        if key in size:
            continue
        if key in active:
            raise YAMLLimitError("the document has a recursive alias")
        active.add(key)
        stack.append((n, True))
        for c in _children(n):
            if id(c) in active:
                raise YAMLLimitError("the document has a recursive alias")
            if id(c) not in size:
                stack.append((c, False))
    return size[id(node)]


def _children(node: yaml.Node) -> list[yaml.Node]:
    if isinstance(node, yaml.SequenceNode):
        return list(node.value)
    if isinstance(node, yaml.MappingNode):
        return [x for pair in node.value for x in pair]
    return []


def _check_depth(text: str) -> None:
    """Refuse nesting deeper than MAX_DEPTH (the parser itself is not recursive)."""
    depth = 0
    for event in yaml.parse(text, Loader=_Loader):
        if isinstance(event, yaml.CollectionStartEvent):
            depth += 1
            if depth > MAX_DEPTH:
                raise YAMLLimitError(
                    f"the document nests deeper than {MAX_DEPTH} levels"
                )
        elif isinstance(event, yaml.CollectionEndEvent):
            depth -= 1


def load(text: str) -> Any:
    """Parse one YAML document within MAX_BYTES, MAX_DEPTH and MAX_NODES.

    Raises:
        YAMLLimitError: the text, its nesting or its alias expansion is too
            large, or an alias is recursive.
        yaml.YAMLError: a syntax error (or a cyclic alias).
    """
    if len(text.encode("utf-8", "surrogatepass")) > MAX_BYTES:
        raise YAMLLimitError(f"the text is larger than {MAX_BYTES} bytes")
    _check_depth(text)
    loader = _Loader(text)
    try:
        node = loader.get_single_node()
        if node is None:
            return None
        size = expanded_size(node, MAX_NODES)
        if size > MAX_NODES:
            raise YAMLLimitError(
                f"the document expands to more than {MAX_NODES} nodes (anchors and "
                "aliases are expanded); a robot description needs a few hundred"
            )
        return loader.construct_document(node)
    finally:
        loader.dispose()
