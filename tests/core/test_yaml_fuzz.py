"""Scene and scenario files fuzzed. Whatever a file holds, loading it (load_scenario,
load_scene: what land.py and sweep.py call inside their `except SceneError` before they
fly) gives a Scenario or Scene or raises one SceneError naming the file in one line;
never another exception, which the command lines would print as a traceback.

The documents are the shipped files mutated as trees (a node replaced by a random
value, a key removed or added, a tag put on, changed or taken off), some of them then
as bytes (cut short, a line dropped, a character or a non-UTF-8 byte put in), and
random documents, empty ones among them. Hypothesis draws a fixed sequence of examples
(derandomize) so that the test cannot flake.
"""

import dataclasses
import shutil
from pathlib import Path

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from aira_drake.scenario import load_scenario
from aira_drake.scene.loading import load_scene
from aira_drake.typed_yaml import SceneError

REPO = Path(__file__).resolve().parents[2]
SCENE_FILES = [REPO / "scenes" / "los_hall.yaml", REPO / "scenes" / "nlos_env2.yaml",
               REPO / "scenes" / "outdoor.yaml",
               REPO / "tests" / "scenes" / "mesh_obstacle.yaml"]
SCENARIO_FILES = sorted((REPO / "scenes" / "scenarios").glob("*.yaml"))
MESH_FILE = REPO / "tests" / "scenes" / "icosphere.obj"  # mesh_obstacle.yaml's ball
# Tags the schemas know (so that a moved or swapped one reaches the checks behind the
# tag) and names they do not.
KNOWN_TAGS = ["Lambertian", "Tabulated", "PaperSource", "Blackbody", "EmissionLine",
              "BulbOff", "Gust", "ServoStuck", "BandPassFilter", "LongPassFilter",
              "VehicleParams", "Rig"]

FUZZ = settings(max_examples=150, deadline=None, derandomize=True, database=None,
                suppress_health_check=[HealthCheck.too_slow])


@dataclasses.dataclass
class Tagged:
    """A `!tag` node of a document, kept so that a mutation can change or drop it."""

    tag: str
    value: object


class _Loader(yaml.SafeLoader):
    """SafeLoader that keeps `!tag` nodes as Tagged."""


def _construct_tagged(loader, suffix, node):
    if isinstance(node, yaml.MappingNode):
        return Tagged(suffix, loader.construct_mapping(node, deep=True))
    if isinstance(node, yaml.SequenceNode):
        return Tagged(suffix, loader.construct_sequence(node, deep=True))
    return Tagged(suffix, loader.construct_scalar(node))


_Loader.add_multi_constructor("!", _construct_tagged)


class _Dumper(yaml.SafeDumper):
    """SafeDumper that writes Tagged back as `!tag` nodes."""


def _represent_tagged(dumper, node):
    tag = "!" + node.tag
    if isinstance(node.value, dict):
        return dumper.represent_mapping(tag, node.value)
    if isinstance(node.value, list):
        return dumper.represent_sequence(tag, node.value)
    return dumper.represent_scalar(tag, "" if node.value is None else str(node.value))


_Dumper.add_representer(Tagged, _represent_tagged)

tags = st.sampled_from(KNOWN_TAGS) | st.from_regex(r"[A-Za-z][A-Za-z0-9_]{0,8}",
                                                   fullmatch=True)
scalars = st.one_of(
    st.none(), st.booleans(), st.integers(-2**70, 2**70), st.floats(),
    st.sampled_from([0, 1, -1, 0.5, 2**32, -3, 1e308, "", "aira", "palm", "ir_bulb"]),
    st.text(max_size=12), st.dates(), st.binary(max_size=4))
keys = st.text(max_size=10) | st.integers(-3, 3) | st.sampled_from(
    ["room", "emitters", "station", "starts", "seed", "rig", "faults", "pattern", "file"])
values = st.recursive(
    scalars, lambda inner: st.one_of(
        st.lists(inner, max_size=4), st.dictionaries(keys, inner, max_size=3),
        st.builds(Tagged, tags, inner)), max_leaves=8)


def _unwrap(node):
    return node.value if isinstance(node, Tagged) else node


def _paths(node, path=()):
    """Every node's path of keys and indices, the root's () first."""
    yield path
    value = _unwrap(node)
    if isinstance(value, dict):
        for key, child in value.items():
            yield from _paths(child, path + (key,))
    elif isinstance(value, list):
        for i, child in enumerate(value):
            yield from _paths(child, path + (i,))


def _at(tree, path):
    for step in path:
        tree = _unwrap(tree)[step]
    return tree


def _put(tree, path, node):
    """The tree with the node at `path` replaced by `node`."""
    if not path:
        return node
    _unwrap(_at(tree, path[:-1]))[path[-1]] = node
    return tree


def _mutate(data, tree):
    """The tree after one random edit at a random node (some edits fit no node: none)."""
    paths = list(_paths(tree))
    path = data.draw(st.sampled_from(paths))
    node = _at(tree, path)
    op = data.draw(st.sampled_from(["replace", "delete", "add key", "tag", "untag"]))
    if op == "replace":
        return _put(tree, path, data.draw(values))
    if op == "delete" and path:
        parent = _unwrap(_at(tree, path[:-1]))
        del parent[path[-1]]
        return tree
    if op == "add key" and isinstance(_unwrap(node), dict):
        _unwrap(node)[data.draw(keys)] = data.draw(values)
        return tree
    if op == "tag":
        return _put(tree, path, Tagged(data.draw(tags), node))
    if op == "untag" and isinstance(node, Tagged):
        return _put(tree, path, node.value)
    return tree


def _alias(data, tree):
    """The tree with one node put in a second place, not inside itself: the dump writes
    it once with an anchor, then as an alias."""
    paths = list(_paths(tree))
    target = data.draw(st.sampled_from(paths))
    sources = [p for p in paths if p != target[:len(p)]]
    if not target or not sources:
        return tree
    return _put(tree, target, _at(tree, data.draw(st.sampled_from(sources))))


def _mutate_bytes(data, text: bytes) -> bytes:
    """The document after one random edit of its bytes."""
    op = data.draw(st.sampled_from(["cut", "drop line", "insert"]))
    if op == "cut":
        return text[:data.draw(st.integers(0, len(text)))]
    lines = text.split(b"\n")
    i = data.draw(st.integers(0, len(lines) - 1))
    if op == "drop line":
        return b"\n".join(lines[:i] + lines[i + 1:])
    insert = data.draw(st.sampled_from([b":", b"-", b"[", b"{", b"!", b"&x", b"*x", b"#",
                                        b"|", b"\t", b"'", b'"', b"%", b"@", b"\xff",
                                        b"\xc3", b"\x00"]))
    j = data.draw(st.integers(0, len(lines[i])))
    lines[i] = lines[i][:j] + insert + lines[i][j:]
    return b"\n".join(lines)


def _document(data, originals) -> bytes:
    """A drawn file: an original mutated, a random document or an empty one."""
    kind = data.draw(st.sampled_from(["mutated", "mutated", "mutated", "random", "empty"]))
    if kind == "empty":
        return data.draw(st.sampled_from([b"", b"\n", b"# nothing\n", b"---\n", b"...\n",
                                          b"~\n", b"null\n", b"{}\n", b"[]\n", b"''\n"]))
    if kind == "random":
        tree = data.draw(values)
    else:
        tree = yaml.load(data.draw(st.sampled_from(originals)), Loader=_Loader)
        for _ in range(data.draw(st.integers(1, 3))):
            tree = _mutate(data, tree)
        if data.draw(st.integers(0, 4)) == 0:
            tree = _alias(data, tree)
    text = yaml.dump(tree, Dumper=_Dumper, sort_keys=False, allow_unicode=True).encode()
    if data.draw(st.integers(0, 3)) == 0:
        text = _mutate_bytes(data, text)
    return text


def inline_scenario() -> str:
    """A scenario that writes its vehicle and rig inline, the shipped palm and aira."""
    vehicle = yaml.safe_load((REPO / "scenes" / "vehicles" / "palm.yaml").read_text())
    rig = yaml.safe_load((REPO / "scenes" / "rigs" / "aira.yaml").read_text())
    tree = {"vehicle": Tagged("VehicleParams", vehicle), "rig": Tagged("Rig", rig)}
    return yaml.dump(tree, Dumper=_Dumper, sort_keys=False)


def assert_loads_or_one_scene_error(load, file: Path, text: bytes):
    file.write_bytes(text)
    try:
        load(file)
    except SceneError as e:
        # It names the file, or the vehicle or rig file that a scenario refers to.
        message = str(e)
        assert e.file and message.startswith(f"{e.file}: "), message
        assert "\n" not in message, message


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    """A folder holding the fuzzed file and the mesh the mesh scene names."""
    path = tmp_path_factory.mktemp("fuzz")
    shutil.copy(MESH_FILE, path / MESH_FILE.name)
    return path


@pytest.mark.parametrize("load, files", [(load_scene, SCENE_FILES),
                                         (load_scenario, SCENARIO_FILES)],
                         ids=["scene", "scenario"])
def test_the_originals_load(load, files, folder):
    # the documents the fuzzing mutates, so that a mutation is what breaks them
    for f in files:
        load(f)
    if load is load_scenario:
        (folder / "inline.yaml").write_text(inline_scenario())
        assert load_scenario(folder / "inline.yaml").rig.name == "aira"


@FUZZ
@given(data=st.data())
def test_a_fuzzed_scene_file_loads_or_is_one_scene_error(folder, data):
    originals = [f.read_text() for f in SCENE_FILES]
    assert_loads_or_one_scene_error(load_scene, folder / "scene.yaml",
                                    _document(data, originals))


@FUZZ
@given(data=st.data())
def test_a_fuzzed_scenario_file_loads_or_is_one_scene_error(folder, data):
    originals = [f.read_text() for f in SCENARIO_FILES] + [inline_scenario()]
    assert_loads_or_one_scene_error(load_scenario, folder / "scenario.yaml",
                                    _document(data, originals))
