"""Bad files through the real ``perception`` command line: detection files
(``perception track --dets``), dataset descriptions and YOLO / VOC labels
(``perception anchors``) and detector weights (``perception evaluate --weights``). Each is
refused with exit code 2, one paragraph naming the file and the field, and no traceback;
YAML bombs and deep nesting fail in well under two seconds."""

from __future__ import annotations

import io
import os
import time
from pathlib import Path

import cv2
import numpy as np
import pytest
from cli_checks import refused

from perception.cli import main
from perception.mot_io import read_detections, read_gt

ROOT = Path(__file__).resolve().parents[2]
SHIPPED_WEIGHTS = ROOT / "assets" / "models" / "yolov3-lite.pt"


# ---------------------------------------------------------------- perception track --dets
DET = "1,-1,10.00,20.00,30.00,40.00,0.9000,1,-1,-1,0.5,0.25"


def _det(col: int, value: str) -> str:
    parts = DET.split(",")
    parts[col] = value
    return ",".join(parts)


TRACK_CASES: dict[str, tuple[bytes | str, list[str]]] = {
    "nine-columns": ("1,-1,10,20,30,40,0.9,1,-1", ["9 fields", "at least 10"]),
    "unequal-columns": (DET + "\n" + DET + ",0.1", ["line 2", "13 fields"]),
    "feature-text": (_det(11, "abc"), ["'feature 2' (column 12)"]),
    "feature-nan": (_det(10, "nan"), ["'feature 1' (column 11)", "finite"]),
    "frame-zero": (_det(0, "0"), ["'frame' (column 1)"]),
    "frame-huge": (_det(0, "20000000"), ["'frame' (column 1)"]),
    "frame-fraction": (_det(0, "2.5"), ["'frame' (column 1)"]),
    "frames-out-of-order": (_det(0, "2") + "\n" + DET, ["line 2", "sorted by frame"]),
    "width-negative": (_det(4, "-1"), ["'w' (column 5)"]),
    "class-unknown": (_det(7, "9"), ["'class' (column 8)"]),
    "conf-inf": (_det(6, "inf"), ["'conf' (column 7)"]),
    "not-utf8": (DET.encode() + b"\n\xff\xfe\n", ["not UTF-8", "line 2"]),
}


@pytest.mark.parametrize("case", sorted(TRACK_CASES))
def test_bad_detection_files_are_refused_by_track(tmp_path, capsys, case):
    text, words = TRACK_CASES[case]
    path = tmp_path / f"det-{case}.txt"
    path.write_bytes(text if isinstance(text, bytes) else (text + "\n").encode())
    code = main(["track", "--dets", str(path), "--out", str(tmp_path / "tracks.txt")])
    refused(capsys, code, path.name, *words)
    assert not (tmp_path / "tracks.txt").exists()


NPY_CASES = {"one-d": np.zeros(10), "nine-columns": np.zeros((2, 9)),
             "nan": np.array([[1, -1, 1, 1, 1, 1, 0.9, 1, -1, np.nan]]),
             "objects": np.array([[1, "a"]], dtype=object), "strings": np.array([["1"] * 10])}


@pytest.mark.parametrize("case", sorted(NPY_CASES))
def test_bad_npy_detection_files_are_refused_by_track(tmp_path, capsys, case):
    path = tmp_path / f"det-{case}.npy"
    np.save(path, NPY_CASES[case], allow_pickle=True)
    code = main(["track", "--dets", str(path), "--out", str(tmp_path / "tracks.txt")])
    refused(capsys, code, path.name)


def test_a_missing_detection_file_is_named(tmp_path, capsys):
    code = main(["track", "--dets", str(tmp_path / "none.txt"), "--out",
                 str(tmp_path / "t.txt")])
    refused(capsys, code, "none.txt", "no such")


def test_valid_files_read_as_before(tmp_path):
    """Exact integers, two-decimal boxes and features come back as written."""
    det = tmp_path / "det.txt"
    det.write_text(DET + "\n" + _det(0, "3") + "\n")
    rows = read_detections(det)
    assert rows.shape == (2, 12) and rows[:, 0].tolist() == [1.0, 3.0]
    assert rows[0, 2:6].tolist() == [10.0, 20.0, 30.0, 40.0]
    assert rows[0, 10:].tolist() == [0.5, 0.25]
    gt = tmp_path / "gt.txt"
    big = 2 ** 53
    gt.write_text(f"1,{big},1,2,3,4,1,1,0.5\n1,{big + 1},1,2,3,4\n2,7,1,2,3,4,0,2,-1\n")
    g = read_gt(gt)
    assert g.id.tolist() == [big, big + 1, 7] and g.id.dtype == np.int64
    assert g.frame.tolist() == [1, 1, 2] and g.cls.tolist() == [1, -1, 2]
    assert g.active.tolist() == [1, 1, 0] and g.visibility.tolist() == [0.5, -1.0, -1.0]


# ---------------------------------------------------------------- datasets
def _bomb() -> str:
    text = 'a0: &a0 ["lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol"]\n'
    for i in range(1, 10):
        text += f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * 9) + "]\n"
    return text + "names: [person, water_buffalo]\n"


def _dataset(root: Path, yaml_text: bytes | str = "names: [person, water_buffalo]\n",
             label: tuple[str, bytes | str] | None = None) -> Path:
    """A two-image dataset; ``label`` (``"txt"`` or ``"xml"``, content) for the first."""
    root.mkdir(parents=True, exist_ok=True)
    (root / "images").mkdir(exist_ok=True)
    for name in ("a", "b"):
        cv2.imwrite(str(root / "images" / f"{name}.png"), np.zeros((64, 80, 3), np.uint8))
    meta = yaml_text if isinstance(yaml_text, bytes) else yaml_text.encode()
    (root / "dataset.yaml").write_bytes(meta)
    (root / "labels").mkdir(exist_ok=True)
    (root / "labels" / "b.txt").write_text("0 0.5 0.5 0.25 0.25\n")
    if label is None:
        (root / "labels" / "a.txt").write_text("1 0.4 0.5 0.2 0.3\n")
    else:
        kind, text = label
        folder = root / ("labels" if kind == "txt" else "voc")
        folder.mkdir(exist_ok=True)
        data = text if isinstance(text, bytes) else text.encode()
        (folder / f"a.{kind}").write_bytes(data)
    return root


DATASET_CASES: dict[str, tuple[bytes | str, list[str]]] = {
    "alias-bomb": (_bomb(), ["alias"]),
    "deep-nesting": ("names: " + "[" * 10000 + "]" * 10000 + "\n", ["nested deeper"]),
    "not-utf8": (b"names: [p\xe9rson, water_buffalo]\n", ["not UTF-8"]),
    "names-missing": ("split: 0.5\n", ["'names'"]),
    "names-dict-keys": ("names: {0: person, 5: water_buffalo}\n", ["'names'", "0, 1"]),
    "names-dict-mixed": ("names: {0: person, a: water_buffalo}\n", ["'names'"]),
    "names-twice": ("names: [person, Person]\n", ["'names'", "once"]),
    "names-empty-string": ("names: [person, '']\n", ["'names'"]),
    "split-one-and-half": ("names: [person]\nsplit: 1.5\n", ["'split'"]),
    "split-bool": ("names: [person]\nsplit: true\n", ["'split'"]),
    "seed-negative": ("names: [person]\nseed: -1\n", ["'seed'"]),
    "seed-text": ("names: [person]\nseed: x\n", ["'seed'"]),
    "nc-mismatch": ("names: [person, water_buffalo]\nnc: 3\n", ["'nc'"]),
    "top-level-list": ("- person\n", ["mapping"]),
    "syntax": ("names: [person\n", ["not valid YAML"]),
    "duplicate-key": ("names: [person]\nnames: [water_buffalo]\n", ["twice"]),
    "python-tag": ("names: !!python/object/apply:os.getcwd []\n", ["not valid YAML"]),
}


@pytest.fixture(scope="module")
def warm(tmp_path_factory) -> None:
    """One refused run first, so that the timed cases do not count the commands' imports."""
    root = _dataset(tmp_path_factory.mktemp("warm") / "ds", "names: 3\n")
    main(["anchors", str(root), "--k", "1"])


@pytest.mark.parametrize("case", sorted(DATASET_CASES))
def test_bad_dataset_descriptions_are_refused(tmp_path, capsys, warm, case):
    text, words = DATASET_CASES[case]
    root = _dataset(tmp_path / "ds", text)
    t0 = time.perf_counter()
    code = main(["anchors", str(root), "--k", "1"])
    assert time.perf_counter() - t0 < 2.0
    refused(capsys, code, "dataset.yaml", *words)


YOLO_CASES: dict[str, tuple[bytes | str, list[str]]] = {
    "four-fields": ("0 0.5 0.5 0.2\n", ["line 1", "4"]),
    "six-fields": ("0 0.5 0.5 0.2 0.2 0.9\n", ["line 1", "6"]),
    "class-out-of-range": ("5 0.5 0.5 0.2 0.2\n", ["line 1", "class 5"]),
    "class-text": ("a 0.5 0.5 0.2 0.2\n", ["line 1"]),
    "class-fraction": ("0.0 0.5 0.5 0.2 0.2\n", ["line 1"]),
    "cx-nan": ("0 nan 0.5 0.2 0.2\n", ["line 1", "'cx'"]),
    "w-over-one": ("0 0.5 0.5 1.5 0.2\n", ["line 1", "'w'"]),
    "cy-negative": ("0 0.5 -0.1 0.2 0.2\n", ["line 1", "'cy'"]),
    "h-inf": ("0 0.5 0.5 0.2 inf\n", ["line 1", "'h'"]),
    "second-line": ("0 0.5 0.5 0.2 0.2\n1 0.5 0.5 0.2\n", ["line 2"]),
    "not-utf8": (b"0 0.5 0.5 0.2 0.2\n\xff\n", ["not UTF-8"]),
}


@pytest.mark.parametrize("case", sorted(YOLO_CASES))
def test_bad_yolo_labels_are_refused(tmp_path, capsys, case):
    text, words = YOLO_CASES[case]
    root = _dataset(tmp_path / "ds", label=("txt", text))
    code = main(["anchors", str(root), "--k", "1"])
    refused(capsys, code, "a.txt", *words)


def _voc(box: str = "<xmin>10</xmin><ymin>5</ymin><xmax>30</xmax><ymax>40</ymax>",
         name: str = "person") -> str:
    return (f"<annotation><object><name>{name}</name><bndbox>{box}</bndbox></object>"
            "</annotation>")


VOC_CASES: dict[str, tuple[bytes | str, list[str]]] = {
    "not-xml": ("<annotation><object>", ["not valid XML"]),
    "no-bndbox": ("<annotation><object><name>person</name></object></annotation>",
                  ["object 1", "no bndbox"]),
    "coordinate-text": (_voc("<xmin>a</xmin><ymin>5</ymin><xmax>30</xmax><ymax>40</ymax>"),
                        ["object 1", "numeric"]),
    "reversed": (_voc("<xmin>50</xmin><ymin>5</ymin><xmax>30</xmax><ymax>40</ymax>"),
                 ["object 1", "xmin <= xmax"]),
    "nan": (_voc("<xmin>nan</xmin><ymin>5</ymin><xmax>30</xmax><ymax>40</ymax>"),
            ["object 1", "finite"]),
    "entity-bomb": ('<?xml version="1.0"?><!DOCTYPE l [<!ENTITY a "aaaaaaaaaa">'
                    + "".join(f'<!ENTITY {c} "' + f"&{p};" * 10 + '">'
                              for p, c in zip("abcdefgh", "bcdefghi", strict=True))
                    + "]>" + _voc(name="&i;"), ["not valid XML"]),
}


@pytest.mark.parametrize("case", sorted(VOC_CASES))
def test_bad_voc_labels_are_refused(tmp_path, capsys, case):
    text, words = VOC_CASES[case]
    root = _dataset(tmp_path / "ds", label=("xml", text))
    t0 = time.perf_counter()
    code = main(["anchors", str(root), "--k", "1"])
    assert time.perf_counter() - t0 < 5.0
    refused(capsys, code, "a.xml", *words)


def test_good_labels_still_give_anchors(tmp_path, capsys):
    root = _dataset(tmp_path / "ds", label=("xml", _voc()))
    assert main(["anchors", str(root), "--k", "2"]) == 0
    assert "2 boxes" in capsys.readouterr().out


# ---------------------------------------------------------------- detector weights
class _Payload:
    """Pickles as a call that would make a folder (it must never run)."""

    marker = ""

    def __reduce__(self):
        return os.mkdir, (self.marker,)


def _weights_case(case: str, path: Path, marker: Path) -> None:
    import torch

    if case == "garbage":
        path.write_bytes(b"\x00 not a torch file")
        return
    data = SHIPPED_WEIGHTS.read_bytes()
    if case == "truncated":
        path.write_bytes(data[: len(data) // 2])
        return
    weights = torch.load(io.BytesIO(data), map_location="cpu", weights_only=True)
    if case == "payload":
        _Payload.marker = str(marker)
        weights["meta"] = {"x": _Payload()}
    elif case == "no-anchors":
        del weights["anchors"]
    elif case == "wrong-shape":
        key = next(k for k, v in weights["state_dict"].items() if v.ndim == 4)
        weights["state_dict"][key] = torch.zeros(3, 3, 3, 3)
    elif case == "input-size":
        weights["input_size"] = 50
    elif case == "format":
        weights["format"] = "something.else"
    elif case == "class-names":
        weights["class_names"] = ["person"]
    elif case == "anchors-nan":
        weights["anchors"] = weights["anchors"].clone()
        weights["anchors"][0, 0, 0] = float("nan")
    elif case == "list":
        weights = [1, 2, 3]
    torch.save(weights, path)


WEIGHTS_CASES = {"garbage": ["not a torch file"], "truncated": ["truncated"],
                 "payload": ["nothing in it was run"], "no-anchors": ["'anchors'"],
                 "wrong-shape": ["'state_dict'"], "input-size": ["'input_size'"],
                 "format": ["'format'"], "class-names": ["'class_names'"],
                 "anchors-nan": ["'anchors'"], "list": ["'format'"]}


@pytest.mark.parametrize("case", sorted(WEIGHTS_CASES))
def test_bad_weights_are_refused_by_evaluate(tmp_path, capsys, case):
    path, marker = tmp_path / f"{case}.pt", tmp_path / "payload-ran"
    _weights_case(case, path, marker)
    root = _dataset(tmp_path / "ds")
    code = main(["evaluate", "--weights", str(path), "--data", str(root)])
    refused(capsys, code, path.name, *WEIGHTS_CASES[case])
    assert not marker.exists()
