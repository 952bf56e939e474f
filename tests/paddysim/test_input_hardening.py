"""Small hardenings found trying the testbed as a new user (issue #16): every scenario
number finite, YAML 1.2 floats, ``--set 1e3``, and the EGL shadow-pass patch's checks."""

from __future__ import annotations

import ctypes

import pytest
import yaml

from paddysim.scenario import load_scenario
from paddysim.util.settings import parse_value
from paddysim.world import egl_shadow
from paddysim.world.bullet import egl_plugin_path
from perception.errors import InputError

BASE = """\
duration: 2.0
actors:
  - kind: farmer
    start: {start}
    script:
      - walk_to: [9.0, 2.0]
"""


def _write(tmp_path, text):
    path = tmp_path / "s.yaml"
    path.write_text(text)
    return path


@pytest.mark.parametrize("start", ["[.nan, 1.0]", "[5.0, .inf]", "[5.0, -.inf]"])
def test_a_non_finite_position_is_refused_naming_the_field(tmp_path, start):
    path = _write(tmp_path, BASE.format(start=start))
    with pytest.raises(InputError) as err:
        load_scenario(str(path))
    message = str(err.value)
    assert str(path) in message and "line 4" in message and "actors[0].start" in message
    assert "finite" in message


def test_non_finite_scalars_and_bounds_are_refused(tmp_path):
    with pytest.raises(InputError, match=r"field duration: expected a finite number"):
        load_scenario(str(_write(tmp_path, "duration: .nan\n")))
    with pytest.raises(InputError, match="bounds must be numbers"):
        load_scenario(str(_write(tmp_path, "expect:\n  tracking.IDSW: {max: .nan}\n")))


def test_exponent_numbers_read_as_numbers(tmp_path):
    text = BASE.format(start="[1e1, -2E-1]").replace("duration: 2.0", "duration: 2e0") + \
        "seed: 1e3\n"
    data = load_scenario(str(_write(tmp_path, text))).data
    assert data["duration"] == 2.0 and data["seed"] == 1000
    assert data["actors"][0]["start"] == [10.0, -0.2]
    assert yaml.safe_load("x: 1e3")["x"] == "1e3"  # what PyYAML alone would have given


def test_set_values_read_exponents_as_numbers():
    assert parse_value("1e3") == 1000.0 and parse_value("-2.5E-2") == -0.025
    assert parse_value("30") == 30 and parse_value("true") is True
    assert parse_value("python:pkg.mod:make") == "python:pkg.mod:make"


PLUGIN = egl_plugin_path()
needs_plugin = pytest.mark.skipif(PLUGIN is None, reason="no eglRenderer in this PyBullet")


@needs_plugin
def test_the_flag_symbol_is_one_byte_in_data_or_bss():
    assert egl_shadow._symbol(PLUGIN, egl_shadow.SYMBOL)[1] == 1
    assert egl_shadow._symbol(PLUGIN, b"no_such_symbol_anywhere") is None


def test_code_and_unmapped_pages_are_not_writable():
    code = ctypes.cast(ctypes.pythonapi.Py_IncRef, ctypes.c_void_p).value
    assert egl_shadow._writable(code) is False
    assert egl_shadow._writable(8) is False
    buf = ctypes.create_string_buffer(8)
    assert egl_shadow._writable(ctypes.addressof(buf)) is True


@needs_plugin
def test_the_opt_out_variable_writes_nothing(monkeypatch):
    monkeypatch.setenv(egl_shadow.OPT_OUT, "1")
    assert egl_shadow.set_shadow_pass(PLUGIN, False) is False
