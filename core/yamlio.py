"""Reading the project's YAML files (worlds, scenarios) safely.

YAML 1.2 booleans (only true/false: the key `on:` stays the string "on"),
a key given twice is an error (PyYAML lets the last one win), and aliases
may not expand a document past `MAX_NODES` nodes (a few nested aliases
make a small file into gigabytes).  Files are read as UTF-8; anything else
is an error that says so.  Every failure is a `WorldError` naming the
file, the line and what was expected.
"""

from __future__ import annotations

import re
import stat
from pathlib import Path
from typing import Any

import yaml

from core.errors import WorldError

#: Nodes a document may hold once its aliases are expanded.
MAX_NODES = 100_000


class Yaml12Loader(yaml.SafeLoader):
    """SafeLoader with YAML 1.2 booleans, duplicate keys rejected and alias
    expansion bounded."""

    def construct_mapping(self, node: yaml.MappingNode, deep: bool = False) -> dict[Any, Any]:
        seen: set[str] = set()
        for key_node, _ in node.value:
            if not isinstance(key_node, yaml.ScalarNode):
                continue
            if key_node.value in seen:
                raise yaml.constructor.ConstructorError(
                    "while reading a mapping", node.start_mark,
                    f"the key '{key_node.value}' is given twice; expected each key once", key_node.start_mark)
            seen.add(key_node.value)
        return super().construct_mapping(node, deep=deep)

    def construct_yaml_int(self, node: yaml.ScalarNode) -> int:
        """An integer, or an error at its line for one Python will not
        convert (more than 4,300 digits)."""
        try:
            return int(super().construct_yaml_int(node))
        except ValueError:
            raise yaml.constructor.ConstructorError(
                None, None, f"a number of {len(str(node.value)):,} characters; expected a number of reasonable size",
                node.start_mark) from None

    def construct_document(self, node: yaml.Node) -> Any:
        size = expanded_size(node)
        if size > MAX_NODES:
            raise yaml.constructor.ConstructorError(
                None, None, f"its aliases expand it to more than {MAX_NODES:,} nodes; expected a plain document",
                node.start_mark)
        return super().construct_document(node)


Yaml12Loader.yaml_implicit_resolvers = {
    first: [(tag, rx) for tag, rx in resolvers if tag != "tag:yaml.org,2002:bool"]
    for first, resolvers in yaml.SafeLoader.yaml_implicit_resolvers.items()
}
Yaml12Loader.add_constructor("tag:yaml.org,2002:int", Yaml12Loader.construct_yaml_int)
Yaml12Loader.add_implicit_resolver(
    "tag:yaml.org,2002:bool", re.compile(r"^(?:true|True|TRUE|false|False|FALSE)$"), list("tTfF")
)


def expanded_size(node: yaml.Node, limit: int = MAX_NODES) -> int:
    """Nodes under `node` counting every alias use (stops counting past `limit`)."""
    memo: dict[int, int] = {}

    def size(n: yaml.Node, depth: int) -> int:
        if id(n) in memo:
            return memo[id(n)]
        if depth > 200:
            return limit + 1  # nested deeper than any real file
        total = 1
        if isinstance(n, yaml.SequenceNode):
            children: list[yaml.Node] = list(n.value)
        elif isinstance(n, yaml.MappingNode):
            children = [x for pair in n.value for x in pair]
        else:
            children = []
        for child in children:
            total += size(child, depth + 1)
            if total > limit:
                break
        memo[id(n)] = total
        return total

    return size(node, 0)


#: The largest input file read (bytes): a world or scenario is a few kilobytes.
MAX_BYTES = 4_000_000


def parse_yaml(text: str) -> Any:
    return yaml.load(text, Loader=Yaml12Loader)


def read_text(path: str | Path) -> str:
    """The file as UTF-8 text, or a `WorldError` saying why not.  Only a
    regular file is opened (a FIFO would block the read forever, a device
    never end), and only one of at most `MAX_BYTES`."""
    path = Path(path)
    try:
        info = path.stat()
    except OSError as exc:
        raise WorldError(str(path), "", f"cannot read the file ({exc.strerror or type(exc).__name__})") from None
    if not stat.S_ISREG(info.st_mode):
        what = "a folder" if stat.S_ISDIR(info.st_mode) else "not a regular file (a pipe, a device, ...)"
        raise WorldError(str(path), "", f"expected a text file, got {what}")
    if info.st_size > MAX_BYTES:
        raise WorldError(str(path), "", f"expected a file of at most {MAX_BYTES:,} bytes, got {info.st_size:,}")
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError as exc:
        raise WorldError(str(path), "", f"expected UTF-8 text (byte {exc.start} is not UTF-8)") from None
    except OSError as exc:
        raise WorldError(str(path), "", f"cannot read the file ({exc.strerror or type(exc).__name__})") from None
    nul = text.find("\0")
    if nul >= 0:
        raise WorldError(str(path), f"line {text.count(chr(10), 0, nul) + 1}",
                         "expected text, got a NUL character (a binary file?)")
    return text


def _surrogate(data: Any) -> str | None:
    """A string in the parsed document holding a lone surrogate (a YAML
    escape such as "\\ud800"), which no UTF-8 output can write."""
    stack = [data]
    while stack:
        x = stack.pop()
        if isinstance(x, str):
            if any("\ud800" <= c <= "\udfff" for c in x):
                return x
        elif isinstance(x, dict):
            stack.extend(x.keys())
            stack.extend(x.values())
        elif isinstance(x, list):
            stack.extend(x)
    return None


def load_yaml(path: str | Path) -> Any:
    text = read_text(path)
    try:
        data = parse_yaml(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        line = f"line {mark.line + 1}" if mark is not None else ""
        problem = getattr(exc, "problem", None) or "not valid YAML"
        raise WorldError(str(path), line, f"expected valid YAML ({problem})") from None
    except RecursionError:
        raise WorldError(str(path), "", "expected a YAML document nested less deeply") from None
    bad = _surrogate(data)
    if bad is not None:
        raise WorldError(str(path), "", f"expected text without lone surrogate escapes (\\ud800-\\udfff), got {bad!a}")
    return data


def line_of(path: Path, field: str) -> int | None:
    """The line of `field` (a.b[2].c) in the YAML file, as far as it exists."""
    try:
        node = yaml.compose(read_text(path), Loader=Yaml12Loader)
    except (WorldError, yaml.YAMLError):
        return None
    line = None
    for part in re.findall(r"[^.\[\]]+|\[\d+\]", field):
        if node is None:
            break
        if part.startswith("["):
            i = int(part[1:-1])
            if not isinstance(node, yaml.SequenceNode) or i >= len(node.value):
                break
            node = node.value[i]
        else:
            if not isinstance(node, yaml.MappingNode):
                break
            match = next(((k, v) for k, v in node.value if k.value == part), None)
            if match is None:
                break
            node = match[1]
            line = match[0].start_mark.line + 1
            continue
        line = node.start_mark.line + 1
    return line
