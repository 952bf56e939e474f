"""Weights files small enough to come back from a lent machine, and back again.

What returns from the device's ``$OUT`` is at most 8 files of 16 MiB, 64 MiB together. The
full-width ``yolov3-paddy`` holds 42 M parameters: 170 MB as float32, 85 MB as float16, so
neither fits. :func:`pack` writes the weights file whole when it fits in one part;
otherwise it stores every convolution kernel (4-d, the bulk) as int8 with one float32
scale per output channel (symmetric, ``scale = max |w| / 127``), everything else as is,
and splits the bytes into parts of at most ``part_bytes``. :func:`unpack` joins the parts
and dequantizes them into an ordinary weights file (``Detector.from_weights`` loads it).
The int8 round trip changes the kernels by at most half a step; the job evaluates both
files on the held-out set so that its cost is measured, not assumed.

Usage: ``python bench/pack_weights.py unpack PART... --out W.pt``.
"""

from __future__ import annotations

import argparse
import io
import sys
from pathlib import Path

import torch

PACKED_FORMAT = "paddysim.bench.packed-weights"
PART_BYTES = 15 * 2**20  # under the 16 MiB a returned file may hold
SCALE_SUFFIX = ".__int8_scale__"


def _quantize(state: dict[str, torch.Tensor]) -> tuple[dict[str, torch.Tensor], list[str]]:
    """4-d float kernels → int8 plus per-output-channel scales; the rest unchanged."""
    out: dict[str, torch.Tensor] = {}
    packed: list[str] = []
    for name, value in state.items():
        if value.ndim == 4 and value.is_floating_point():
            w = value.float()
            scale = w.abs().amax(dim=(1, 2, 3)).clamp(min=1e-12) / 127.0
            out[name] = torch.round(w / scale[:, None, None, None]).clamp(-127, 127).to(torch.int8)
            out[name + SCALE_SUFFIX] = scale
            packed.append(name)
        else:
            out[name] = value
    return out, packed


def _dequantize(state: dict[str, torch.Tensor], packed: list[str]) -> dict[str, torch.Tensor]:
    out = {k: v for k, v in state.items() if not k.endswith(SCALE_SUFFIX)}
    for name in packed:
        scale = state[name + SCALE_SUFFIX]
        out[name] = state[name].float() * scale[:, None, None, None]
    return out


def pack(weights: str | Path, out_dir: str | Path, stem: str,
         part_bytes: int = PART_BYTES) -> dict:
    """Write ``weights`` into ``out_dir`` as ``STEM.pt`` (when it fits in one part) or as
    ``STEM.int8.partNN`` files; returns ``{"files": [...], "int8": bool, "bytes": int}``."""
    weights, out_dir = Path(weights), Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    size = weights.stat().st_size
    if size <= part_bytes:
        target = out_dir / f"{stem}.pt"
        target.write_bytes(weights.read_bytes())
        return {"files": [target.name], "int8": False, "bytes": size}
    data = torch.load(weights, map_location="cpu", weights_only=True)
    state, packed = _quantize(data["state_dict"])
    buf = io.BytesIO()
    torch.save({"format": PACKED_FORMAT, "int8": packed, "weights": {**data, "state_dict": state}},
               buf)
    blob = buf.getvalue()
    files = []
    for i, start in enumerate(range(0, len(blob), part_bytes)):
        part = out_dir / f"{stem}.int8.part{i:02d}"
        part.write_bytes(blob[start:start + part_bytes])
        files.append(part.name)
    return {"files": files, "int8": True, "bytes": len(blob), "float32_bytes": size}


def unpack(parts: list[str | Path], out: str | Path) -> Path:
    """Join ``parts`` (in name order; or one whole ``.pt``) into the weights file ``out``."""
    paths = sorted(Path(p) for p in parts)
    out = Path(out)
    if len(paths) == 1 and paths[0].suffix == ".pt":
        out.write_bytes(paths[0].read_bytes())
        return out
    blob = b"".join(p.read_bytes() for p in paths)
    data = torch.load(io.BytesIO(blob), map_location="cpu", weights_only=True)
    if not isinstance(data, dict) or data.get("format") != PACKED_FORMAT:
        raise ValueError(f"{paths[0]}: not a packed weights file (field 'format')")
    weights = data["weights"]
    weights["state_dict"] = _dequantize(weights["state_dict"], data["int8"])
    tmp = out.with_name(out.name + ".tmp")
    torch.save(weights, tmp)
    tmp.replace(out)
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    u = sub.add_parser("unpack", help="join parts into a weights file")
    u.add_argument("parts", nargs="+")
    u.add_argument("--out", required=True)
    args = parser.parse_args(argv)
    print(unpack(args.parts, args.out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
