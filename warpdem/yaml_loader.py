"""YAML for config files and ``--set`` values: the numbers people write, no silent surprises.

PyYAML follows YAML 1.1, which reads ``8e-05``, ``1e8`` and ``2E-4`` as strings (its float
pattern needs a dot), ``1:30`` as 90 and ``010`` as 8. This loader reads numbers as YAML 1.2 does:
every decimal number with an exponent is a float (``8e-5``, ``1e8``, ``1.0e+8``, ``2E-4``),
integers are decimal, ``0o`` octal or ``0x`` hexadecimal (``1:30`` and ``1_000`` stay strings).
It also rejects duplicate keys (YAML would keep the last one silently) and turns every parser
failure (binary files, documents nested thousands deep) into a one-line
:class:`~warpdem.errors.ConfigError`.
"""

from __future__ import annotations

import re

import yaml

from .errors import ConfigError

#: Largest config file read [bytes]; a run config is a few kB.
MAX_CONFIG_BYTES = 1 << 20

_FLOAT_TAG = "tag:yaml.org,2002:float"
_FLOAT = re.compile(
    r"""^(?:[-+]?(?:[0-9][0-9_]*)\.[0-9_]*(?:[eE][-+]?[0-9]+)?
        |[-+]?(?:[0-9][0-9_]*)[eE][-+]?[0-9]+
        |[-+]?\.[0-9][0-9_]*(?:[eE][-+]?[0-9]+)?
        |[-+]?\.(?:inf|Inf|INF)
        |\.(?:nan|NaN|NAN))$""",
    re.X,
)


class ConfigLoader(yaml.SafeLoader):
    """SafeLoader with YAML 1.2-style floats and duplicate keys rejected."""

    def construct_mapping(self, node, deep=False):
        seen = {}
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=True)
            try:
                hash(key)
            except TypeError:
                raise ConfigError(f"line {key_node.start_mark.line + 1}: a mapping key must be a plain value") from None
            if key in seen:
                raise ConfigError(
                    f"duplicate key {key!r} at line {key_node.start_mark.line + 1} "
                    f"(first given at line {seen[key] + 1}); give each key once"
                )
            seen[key] = key_node.start_mark.line
        return super().construct_mapping(node, deep=deep)


_INT_TAG = "tag:yaml.org,2002:int"
#: YAML 1.2 core integers: decimal, 0o octal, 0x hexadecimal (no base-60 "1:30" = 90, no "010" = 8).
_INT = re.compile(r"^(?:[-+]?[0-9]+|0o[0-7]+|0x[0-9a-fA-F]+)$")


def _construct_int(loader, node):
    text = loader.construct_scalar(node)
    if text.startswith("0x"):
        return int(text[2:], 16)
    if text.startswith("0o"):
        return int(text[2:], 8)
    return int(text, 10)


ConfigLoader.yaml_implicit_resolvers = {
    first: [(tag, regex) for tag, regex in resolvers if tag not in (_FLOAT_TAG, _INT_TAG)]
    for first, resolvers in yaml.SafeLoader.yaml_implicit_resolvers.items()
}
ConfigLoader.add_implicit_resolver(_INT_TAG, _INT, list("-+0123456789"))
ConfigLoader.add_implicit_resolver(_FLOAT_TAG, _FLOAT, list("-+0123456789."))
ConfigLoader.add_constructor(_INT_TAG, _construct_int)


#: Deepest flow nesting ([...] / {...}) a config may have; a run config needs 3.
MAX_FLOW_DEPTH = 64
_QUOTED = re.compile(r"'[^'\n]*'|\"(?:[^\"\\\n]|\\.)*\"|#[^\n]*")
_BRACKET = re.compile(r"[\[\]{}]")


def _flow_depth(text: str) -> int:
    """Deepest nesting of flow brackets outside quotes and comments (a cheap pre-check: PyYAML
    parses thousands of levels slowly and then fails on recursion)."""
    depth = deepest = 0
    for match in _BRACKET.finditer(_QUOTED.sub("", text)):
        depth += 1 if match.group() in "[{" else -1
        deepest = max(deepest, depth)
    return deepest


def parse_yaml(text: str, source: str):
    """Parse YAML ``text``; ``source`` names it in error messages. Raises ConfigError."""
    if _flow_depth(text) > MAX_FLOW_DEPTH:
        raise ConfigError(f"{source} is nested more than {MAX_FLOW_DEPTH} levels deep: not a config")
    try:
        return yaml.load(text, Loader=ConfigLoader)  # noqa: S506 (a SafeLoader subclass)
    except yaml.YAMLError as exc:
        raise ConfigError(f"{source} is not valid YAML: {' '.join(str(exc).split())}") from None
    except RecursionError:
        raise ConfigError(f"{source} is nested too deeply to be a config") from None


def read_yaml_file(path):
    """Parse a YAML file (at most MAX_CONFIG_BYTES, UTF-8 text). Raises ConfigError."""
    try:
        with open(path, "rb") as fh:
            raw = fh.read(MAX_CONFIG_BYTES + 1)
    except FileNotFoundError:
        raise ConfigError(f"config file not found: {path}") from None
    except IsADirectoryError:
        raise ConfigError(f"{path} is a folder, not a config file") from None
    except OSError as exc:
        raise ConfigError(f"cannot read config file {path}: {exc.strerror or exc}") from None
    if len(raw) > MAX_CONFIG_BYTES:
        raise ConfigError(f"{path} is larger than {MAX_CONFIG_BYTES >> 10} KiB: not a config file")
    if b"\0" in raw:
        raise ConfigError(f"{path} is a binary file, not a YAML config")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ConfigError(f"{path} is not UTF-8 text (byte {exc.start}): not a YAML config") from None
    return parse_yaml(text, str(path))
