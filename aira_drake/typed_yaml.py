"""Typed YAML files whose errors name the file and the key path.

Every configuration file of the project (a scene, a scenario, a sweep, a paper grid) is
read with ``pydrake.common.yaml.yaml_load_typed`` into its dataclasses. Bad input ends
in one :class:`SceneError` naming the file, the key path and what was expected. We walk
the raw YAML tree against the schema before handing it to ``yaml_load_typed`` because
Drake's loader reports neither the file nor the key path (and would, for instance,
iterate a string where a list was expected).
"""

import copy
import dataclasses
import math
import typing
from pathlib import Path

import yaml
from pydrake.common.yaml import yaml_load_typed


class SceneError(ValueError):
    """A scene, scenario, sweep or paper-grid file that cannot be used; the message
    names file, key path and fix. (Named for the first file type that used it.)"""

    def __init__(self, file: str | Path, key_path: str, problem: str):
        self.file = str(file)
        self.key_path = key_path
        self.problem = problem
        super().__init__(f"{self.file}: {key_path or '<top level>'}: {problem}")


@dataclasses.dataclass
class _Tagged:
    """A tagged YAML node (``!Lambertian {order: 1}``): the check needs the tag to pick
    the member of a union that it names."""

    tag: str
    value: typing.Any


class _TagKeepingLoader(yaml.SafeLoader):
    """yaml.SafeLoader that turns every ``!tag`` node into a _Tagged."""


def _construct_tagged(loader, tag_suffix, node):
    if isinstance(node, yaml.MappingNode):
        value = loader.construct_mapping(node, deep=True)
    elif isinstance(node, yaml.SequenceNode):
        value = loader.construct_sequence(node, deep=True)
    else:
        value = loader.construct_scalar(node)
    return _Tagged(tag_suffix, value)


_TagKeepingLoader.add_multi_constructor("!", _construct_tagged)


def _type_name(schema) -> str:
    origin = typing.get_origin(schema)
    if origin in (list, typing.List):
        return f"a list of {_type_name(typing.get_args(schema)[0])}"
    if origin in (dict, typing.Dict):
        return f"a mapping to {_type_name(typing.get_args(schema)[1])}"
    if schema is float:
        return "a number"
    if schema is str:
        return "a string"
    if dataclasses.is_dataclass(schema):
        return f"a mapping ({schema.__name__})"
    return str(schema)


def _key_text(key) -> str:
    """A mapping key as a key path shows it: as written, or as its repr when it is not
    a printable string (a number, an empty key, a line break in it)."""
    return key if isinstance(key, str) and key and key.isprintable() else repr(key)


def _exponent_hint(node) -> str:
    """YAML 1.1 (PyYAML's) reads 1e-5, without a point in the mantissa, as text: say so
    where that is what happened."""
    if isinstance(node, str):
        try:
            value = float(node)
        except ValueError:
            return ""
        if not (math.isfinite(value) and "e" in node.lower()):
            return ""
        mantissa, e, exponent = repr(value).partition("e")
        if e and "." not in mantissa:
            mantissa += ".0"
        return (" (YAML reads a number with an exponent as text unless its mantissa has a "
                f"point and its exponent a sign: write {mantissa}{e}{exponent})")
    return ""


def check_yaml_tree(node, schema, path: str, file) -> None:
    """Raises SceneError where `node` (raw YAML) does not fit `schema`."""
    origin = typing.get_origin(schema)
    args = typing.get_args(schema)
    if origin in (typing.Union, getattr(__import__("types"), "UnionType", None)):
        options = [a for a in args if a is not type(None)]
        if node is None:
            if type(None) in args:
                return
            raise SceneError(file, path, f"missing value; expected {_type_name(options[0])}")
        if len(options) == 1:
            check_yaml_tree(node, options[0], path, file)
            return
        names = [o.__name__ for o in options]
        if isinstance(node, _Tagged):
            match = [o for o in options if o.__name__ == node.tag]
            if not match:
                raise SceneError(
                    file, path, f"unknown tag !{node.tag}; expected one of "
                    + ", ".join("!" + n for n in names))
            check_yaml_tree(node.value, match[0], path, file)
            return
        # Drake's loader takes an untagged mapping as the first option.
        check_yaml_tree(node, options[0], path, file)
        return
    if isinstance(node, _Tagged):
        raise SceneError(file, path, f"unexpected tag !{node.tag}; expected {_type_name(schema)}")
    if dataclasses.is_dataclass(schema):
        if node is None:  # `adc:` with nothing after it; Drake's loader asserts on it
            raise SceneError(file, path, f"missing value; expected {_type_name(schema)}")
        if not isinstance(node, dict):
            raise SceneError(file, path, f"expected {_type_name(schema)}, got {node!r}")
        hints = typing.get_type_hints(schema)
        for key, value in node.items():
            sub = f"{path}.{_key_text(key)}" if path else _key_text(key)
            if key not in hints:
                raise SceneError(
                    file, sub, f"unknown key {key!r}; expected one of: "
                    + ", ".join(hints))
            check_yaml_tree(value, hints[key], sub, file)
        return
    if origin in (list, typing.List):
        if not isinstance(node, list):
            raise SceneError(file, path, f"expected {_type_name(schema)}, got {node!r}")
        for i, item in enumerate(node):
            check_yaml_tree(item, args[0], f"{path}[{i}]", file)
        return
    if origin in (dict, typing.Dict):
        if not isinstance(node, dict):
            raise SceneError(file, path, f"expected {_type_name(schema)}, got {node!r}")
        for key, value in node.items():
            check_yaml_tree(value, args[1], f"{path}.{_key_text(key)}", file)
        return
    if schema is float:
        if isinstance(node, bool) or not isinstance(node, (int, float)):
            raise SceneError(file, path, f"expected a number, got {node!r}"
                             + _exponent_hint(node))
        if not math.isfinite(node):
            raise SceneError(file, path, f"expected a finite number, got {node!r}")
        return
    if schema is int:
        if isinstance(node, bool) or not isinstance(node, int):
            raise SceneError(file, path, f"expected an integer, got {node!r}")
        return
    if schema is bool:
        if not isinstance(node, bool):
            raise SceneError(file, path, f"expected true or false, got {node!r}")
        return
    if schema is str:
        if not isinstance(node, str):
            raise SceneError(file, path, f"expected a string, got {node!r}")
        return
    raise TypeError(f"schema type {schema} not handled at {path}")  # a bug, not input


def _yaml_problem(error: yaml.YAMLError) -> str:
    """A YAML parse error in one line: where, what, and while doing what."""
    text = str(error)
    if isinstance(error, yaml.MarkedYAMLError) and error.problem:
        mark = error.problem_mark
        where = f"line {mark.line + 1}, column {mark.column + 1}: " if mark else ""
        text = where + error.problem + (f" ({error.context})" if error.context else "")
    return " ".join(text.split())


def load_typed_yaml(file: Path, schema):
    """yaml_load_typed of a file, after a key-path-naming check of its raw tree."""
    try:
        text = file.read_bytes().decode("utf-8")
    except FileNotFoundError:
        raise SceneError(file, "", "file not found") from None
    except OSError as e:  # a folder, no permission, a name too long
        raise SceneError(file, "", f"cannot be read ({e.strerror})") from None
    except UnicodeDecodeError as e:
        raise SceneError(file, "", f"not UTF-8 text (byte {e.start})") from None
    try:
        raw = yaml.load(text, Loader=_TagKeepingLoader)
    except yaml.YAMLError as e:
        raise SceneError(file, "", f"not valid YAML: {_yaml_problem(e)}") from None
    if raw is None:  # empty, or comments only: every field at its default
        raw, text = {}, "{}"
    check_yaml_tree(raw, schema, "", file)
    return yaml_load_typed(schema=schema, data=text)


def is_yaml_file(spec: str) -> bool:
    """A configuration string (a scenario's `vehicle` or `rig`) that names a YAML file
    rather than something shipped by name."""
    return spec.endswith((".yaml", ".yml"))


def resolve_named_or_typed(spec, schema, by_name, problems, kind: str, where, key: str):
    """A copy of what `spec` stands for: a shipped name (by_name(spec), which raises
    ValueError for an unknown one), a YAML file of `schema`, or a `schema` instance
    written inline. SceneError naming the key of the first of problems(value)."""
    if isinstance(spec, schema):
        value = copy.deepcopy(spec)
    elif is_yaml_file(spec):
        if not Path(spec).is_file():
            raise SceneError(where, key, f"{kind} file {spec} not found")
        where, key = spec, ""
        value = load_typed_yaml(Path(spec), schema)
    else:
        try:
            return by_name(spec)
        except ValueError as e:
            raise SceneError(where, key, str(e)) from None
    for field, problem in problems(value):
        raise SceneError(where, f"{key}.{field}" if key else field, problem)
    return value
