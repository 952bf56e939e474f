"""Plug-ins: loading ``python:MODULE_OR_FILE.py:FACTORY``, the tracker registry, and the
checks that turn a broken plug-in into one clear error naming it."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from perception.build import build_stack, default_config
from perception.errors import InputError
from perception.plugins import build_plugin, load_factory
from perception.tracking import registry
from perception.tracking.registry import BUILTIN_TRACKERS, PluginError, build_tracker

PLUGIN = '''
import numpy as np

class Boxes:
    def __init__(self, config):
        self.config = config
    def detect(self, image):
        return np.array([[10, 10, 50, 90, 0.9, 0]], np.float32)

class Bad:
    def detect(self, image):
        return np.zeros((2, 5))

class Raises:
    def detect(self, image):
        raise RuntimeError("model file corrupt")

class Echo:
    def update(self, boxes, features, image):
        return np.array([[i + 1, *b[:4]] for i, b in enumerate(boxes)])

def make(config):
    return Boxes(config)

def make_bad(config):
    return Bad()

def make_raises(config):
    return Raises()

def make_nothing(config):
    return 42

def make_echo(config):
    return Echo()

def make_fails(config):
    raise ValueError("needs option x")
'''


@pytest.fixture
def plugin_file(tmp_path: Path) -> Path:
    path = tmp_path / "my_plugin.py"
    path.write_text(PLUGIN)
    return path


def test_a_file_plugin_loads_and_gets_its_settings(plugin_file):
    obj = build_plugin(f"python:{plugin_file}:make", {"conf_threshold": 0.4}, "detector.kind",
                       "detect")
    assert obj.config == {"conf_threshold": 0.4}
    assert obj.detect(np.zeros((4, 4, 3), np.uint8)).shape == (1, 6)


def test_a_module_plugin_loads_by_import_name():
    assert load_factory("python:perception.tracking.registry:BuiltinTracker", "tracker.kind") \
        is registry.BuiltinTracker


@pytest.mark.parametrize("spec, words", [
    ("python:nope", ["not a plug-in spec", "python:MODULE_OR_FILE.py:FACTORY"]),
    ("python:no_such_module_xyz:make", ["cannot import 'no_such_module_xyz'"]),
    ("python:/no/such/file.py:make", ["no such file"]),
    ("python:{file}:missing", ["has no callable 'missing'"]),
    ("python:{file}:make_nothing", ["returned int", "no detect() method", "docs/plugins.md"]),
    ("python:{file}:make_fails", ["the factory raised ValueError: needs option x"]),
])
def test_broken_plugins_give_one_clear_error(plugin_file, spec, words):
    spec = spec.format(file=plugin_file)
    with pytest.raises(InputError) as err:
        build_plugin(spec, {}, "detector.kind", "detect")
    message = str(err.value)
    assert message.startswith("detector.kind: ") and all(w in message for w in words), message


def test_a_plugin_that_raises_on_import_is_named(tmp_path):
    bad = tmp_path / "broken.py"
    bad.write_text("raise ImportError('needs tensorflow')\n")
    with pytest.raises(InputError, match=r"importing .*broken.py.* failed: ImportError: needs "
                                         "tensorflow"):
        load_factory(f"python:{bad}:make", "tracker.kind")


def test_detector_plugin_results_are_checked(plugin_file):
    config = default_config()
    config["tracker"]["kind"] = "none"
    config["detector"]["kind"] = f"python:{plugin_file}:make_bad"
    stack = build_stack(config)
    with pytest.raises(PluginError, match=r"my_plugin.py:make_bad: detect\(\) returned shape "
                                          r"\(2, 5\)"):
        stack.step(np.zeros((8, 8, 3), np.uint8))
    config["detector"]["kind"] = f"python:{plugin_file}:make_raises"
    with pytest.raises(PluginError, match="make_raises: detect.. raised RuntimeError: model "
                                          "file corrupt"):
        build_stack(config).step(np.zeros((8, 8, 3), np.uint8))


def test_the_registry_knows_deepsort_none_and_plugins(plugin_file):
    assert set(BUILTIN_TRACKERS) == {"deepsort", "sort", "bytetrack", "strongsort"}
    assert build_tracker("none", {}) is None
    deep = build_tracker("deepsort", default_config()["tracker"])
    assert deep.name == "deepsort" and not deep.plugin
    with pytest.raises(InputError, match="tracker.kind: 'sortx' is not one of deepsort, sort, bytetrack, strongsort, none"):
        build_tracker("sortx", {})
    with pytest.raises(InputError, match="tracker settings: max_age"):
        build_tracker("deepsort", {**default_config()["tracker"], "max_age": 0})
    echo = build_tracker(f"python:{plugin_file}:make_echo", {"kind": "x"})
    tracks = echo.update(np.array([[1, 2, 11, 22, 0.9, 0]], float), None, None)
    assert tracks[0].track_id == 1 and tracks[0].box == (1.0, 2.0, 11.0, 22.0)
    assert tracks[0].centre == (6.0, 12.0)


def test_every_tracker_runs_through_one_adapter():
    deep = build_tracker("deepsort", {**default_config()["tracker"], "n_init": 1})
    boxes = np.array([[100, 100, 140, 200, 0.9, 0]], float)
    for _ in range(3):
        out = deep.update(boxes, None, None)
    assert [t.track_id for t in out] == [1]


@pytest.mark.parametrize("returned, words", [
    ("np.zeros((1, 3))", ["shape (1, 3)"]),
    ("[object()]", ["object items"]),
    ("[{'track_id': 'a', 'box': [1, 2, 3, 4]}]", ["integer id"]),
])
def test_tracker_plugin_results_are_checked(tmp_path, returned, words):
    path = tmp_path / "trk.py"
    path.write_text("import numpy as np\nclass T:\n    def update(self, b, f, i):\n"
                    f"        return {returned}\ndef make(c):\n    return T()\n")
    tracker = build_tracker(f"python:{path}:make", {})
    with pytest.raises(PluginError) as err:
        tracker.update(np.zeros((0, 6)), None, None)
    assert "trk.py:make" in str(err.value) and all(w in str(err.value) for w in words)
