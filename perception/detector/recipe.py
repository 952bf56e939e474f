"""Training recipes: the paper's, kept exactly, and ``sim``, the shipped weights' recipe.

``paper`` (Sensors 2020, 20, 4082): Eq. 1–4 (loss.py), one responsible prediction per
object, random horizontal and vertical flips, Adam at a constant rate halved after
``lr_patience`` epochs without a lower validation loss, early stop, the epoch of least
validation loss kept.

``sim`` — built for two CPU cores and a simulator's unlimited data:

* loss_sim.py: every fitting anchor at up to three cells, ``1 − CIoU``, IoU objectness;
  the box centre decodes with ``xy_scale = 2``;
* an exponential moving average of the weights (ema.py), validated and shipped;
* linear warm-up, then a cosine decay to 5 % over the planned epochs (schedule.py), no
  early stop;
* mosaic, random scale and translation, HSV jitter and horizontal flips (augment.py);
* the epoch kept is the one whose averaged weights score best on the validation images
  (mean of AP50 and strict mIoU, the figures the testbed reports), not the lowest loss
  (a loss whose objectness target follows the IoU is not comparable across epochs).

Each part of ``sim`` can be switched back for an ablation (:func:`make_recipe`'s
overrides; the CLI's ``--assign``, ``--box-loss``, ``--obj-target``, ``--obj-pos-weight``,
``--box-weight``, ``--multi-scale``,
``--no-ema``, ``--schedule``, ``--no-mosaic``, ``--no-affine``, ``--no-hsv``).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

from perception.detector.augment import AugmentConfig
from perception.detector.loss_sim import SimLossConfig
from perception.detector.multiscale import DEFAULT_SCALES
from perception.errors import InputError

RECIPES = ("paper", "sim")


@dataclass(frozen=True)
class Recipe:
    """Everything a recipe decides beside the data, the epochs and the batch size."""

    name: str
    loss: str                                   # paper (Eq. 1–4) | sim (loss_sim.py)
    sim_loss: SimLossConfig = field(default_factory=SimLossConfig)
    augment: AugmentConfig = field(default_factory=AugmentConfig.paper)
    ema: bool = False
    schedule: str = "plateau"                   # plateau | cosine
    warmup_steps: int = 0
    select: str = "val_loss"                    # val_loss | val_metrics
    early_stop: bool = True
    multi_scale: tuple[float, ...] = ()         # per-batch input scales (multiscale.py); () off

    @property
    def xy_scale(self) -> float:
        """The centre decode the recipe trains (decode.py): 2 for the sim loss."""
        return 2.0 if self.loss == "sim" else 1.0

    def describe(self) -> dict:
        """A plain dict for summaries and model cards."""
        return dataclasses.asdict(self)


def make_recipe(name: str, **overrides: object) -> Recipe:
    """The named recipe with switches applied.

    Overrides (all optional; ``None`` leaves the recipe's choice): ``assign`` (multi |
    single), ``box_loss`` (ciou | giou), ``obj_target`` (iou | one), ``obj_pos_weight``
    (float > 0), ``box_weight`` (float > 0, the box term's weight), ``multi_scale`` (True:
    the default scales 0.75 / 1 / 1.25, or a tuple of scales; off by default), ``ema`` (bool),
    ``schedule`` (plateau | cosine), ``mosaic``, ``affine``, ``hsv`` (bool).
    """
    if name == "paper":
        bad = [k for k, v in overrides.items() if v is not None]
        if bad:
            raise InputError(f"--recipe paper: {', '.join('--' + k.replace('_', '-') for k in bad)} "
                             "change the sim recipe only; the paper's recipe stays as published.")
        return Recipe("paper", "paper")
    if name != "sim":
        raise InputError(f"--recipe {name!r}: choose one of {', '.join(RECIPES)}.")
    loss, aug = SimLossConfig(), AugmentConfig.sim()
    choices = {"assign": ("multi", "single"), "box_loss": ("ciou", "giou"),
               "obj_target": ("iou", "one"), "schedule": ("plateau", "cosine")}
    for key, allowed in choices.items():
        value = overrides.get(key)
        if value is not None and value not in allowed:
            raise InputError(f"--{key.replace('_', '-')} {value!r}: choose one of {', '.join(allowed)}.")
    if overrides.get("assign") is not None:
        loss = dataclasses.replace(loss, assign=overrides["assign"])
    if overrides.get("box_loss") is not None:
        loss = dataclasses.replace(loss, box=overrides["box_loss"])
    if overrides.get("obj_target") is not None:
        loss = dataclasses.replace(loss, obj_target=overrides["obj_target"])
    pos_weight = overrides.get("obj_pos_weight")
    if pos_weight is not None:
        if not float(pos_weight) > 0:
            raise InputError(f"--obj-pos-weight {pos_weight!r}: must be a number above 0.")
        loss = dataclasses.replace(loss, obj_pos_weight=float(pos_weight))
    box_weight = overrides.get("box_weight")
    if box_weight is not None:
        if not float(box_weight) > 0:
            raise InputError(f"--box-weight {box_weight!r}: must be a number above 0.")
        loss = dataclasses.replace(loss, box_weight=float(box_weight))
    if overrides.get("mosaic") is False:
        aug = dataclasses.replace(aug, mosaic=0.0)
    if overrides.get("affine") is False:
        aug = dataclasses.replace(aug, scale=0.0, translate=0.0)
    if overrides.get("hsv") is False:
        aug = dataclasses.replace(aug, hsv=(0.0, 0.0, 0.0))
    ema = overrides.get("ema")
    schedule = overrides.get("schedule") or "cosine"
    multi = overrides.get("multi_scale")
    scales = tuple(DEFAULT_SCALES) if multi is True else tuple(multi or ())
    if any(not (isinstance(s, (int, float)) and 0.25 <= s <= 4.0) for s in scales):
        raise InputError(f"--multi-scale {scales!r}: scales must be numbers from 0.25 to 4.")
    return Recipe("sim", "sim", sim_loss=loss, augment=aug,
                  ema=True if ema is None else bool(ema), schedule=str(schedule),
                  warmup_steps=300 if schedule == "cosine" else 0, select="val_metrics",
                  early_stop=False, multi_scale=scales)
