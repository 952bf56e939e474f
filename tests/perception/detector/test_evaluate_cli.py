"""``perception evaluate`` over one dataset and over several pooled."""

from __future__ import annotations

import json

from perception.cli import main
from perception.detector.train import train


def test_evaluate_pools_several_datasets(dataset_factory, tmp_path, capsys) -> None:
    first, second = dataset_factory(6, seed=1), dataset_factory(4, seed=2)
    train(first, "yolov3-paddy-lite", tmp_path / "run", epochs=1, img_size=64, batch_size=2,
          max_batches=1, quiet=True)
    weights = str(tmp_path / "run" / "best.pt")

    def scored(*dirs: str) -> dict:
        out = tmp_path / f"eval-{len(dirs)}.json"
        args = ["evaluate", "--weights", weights, "--json", str(out)]
        for d in dirs:
            args += ["--data", d]
        assert main(args) == 0
        return json.loads(out.read_text())["results"][0]

    one, two = scored(str(first)), scored(str(second))
    pooled = scored(str(first), str(second))
    capsys.readouterr()
    assert pooled["data"] == [str(first), str(second)]
    assert pooled["images"] == one["images"] + two["images"] == 10
    assert pooled["n_gt"] == one["n_gt"] + two["n_gt"]
    for name in ("person", "water_buffalo"):
        assert (pooled["per_class"][name]["n_gt"]
                == one["per_class"][name]["n_gt"] + two["per_class"][name]["n_gt"])
