"""What a run records of a plug-in given by module name: its name is the module and the
factory, its fingerprint that of the module's file (the same bytes, the same fingerprint)."""

from __future__ import annotations

import hashlib

from perception.plugins import plugin_record, stack_label, with_plugin_record

MODULE = '''
from perception.settings import Setting

OPTIONS = {"gate": Setting("float", 0.25, "a gate", minimum=0.0, maximum=1.0)}


class T:
    def update(self, boxes, features, image):
        return []


def make(config):
    return T()
'''


def test_a_module_plugin_is_named_by_module_and_fingerprinted_by_its_file(tmp_path,
                                                                         monkeypatch):
    package = tmp_path / "rec_pkg_xyz"
    package.mkdir()
    (package / "__init__.py").write_text("")
    (package / "trk.py").write_text(MODULE)
    monkeypatch.syspath_prepend(str(tmp_path))
    record = plugin_record("python:rec_pkg_xyz.trk:make", {"options": {}}, "tracker.kind")
    digest = hashlib.sha256(MODULE.encode()).hexdigest()[:16]
    assert record == {"spec": "python:rec_pkg_xyz.trk:make", "name": "rec_pkg_xyz.trk:make",
                      "file": str((package / "trk.py").resolve()), "sha256": digest,
                      "options": {"gate": 0.25}}
    assert stack_label(record) == f"rec_pkg_xyz.trk:make@{digest}"


def test_built_in_kinds_get_no_record():
    assert with_plugin_record("tracker", {"kind": "deepsort", "max_age": 30}) == \
        {"kind": "deepsort", "max_age": 30}
    # onnx: is a detector kind only
    assert "plugin" not in with_plugin_record("encoder", {"kind": "onnx:x.onnx"})
