"""Augmentations keep boxes on the pixels they label."""

from __future__ import annotations

import numpy as np

from perception.detector.augment import hflip, hsv_jitter, mosaic, random_affine


def _white_box_image(size: int, box: tuple[int, int, int, int]) -> np.ndarray:
    img = np.zeros((size, size, 3), np.uint8)
    x1, y1, x2, y2 = box
    img[y1:y2, x1:x2] = 255
    return img


def _pixel_box(img: np.ndarray, level: int = 128) -> tuple[float, float, float, float]:
    ys, xs = np.nonzero(img[..., 0] > level)
    return xs.min(), ys.min(), xs.max() + 1, ys.max() + 1


def test_affine_moves_the_box_with_its_pixels() -> None:
    img = _white_box_image(128, (40, 30, 70, 90))
    boxes = np.array([[0, 40, 30, 70, 90]], np.float32)
    rng = np.random.default_rng(3)
    out, moved = random_affine(img, boxes, rng, 0.3, 0.1, 0.3)
    assert len(moved) == 1
    assert np.allclose(_pixel_box(out), moved[0, 1:], atol=1.5)


def test_hflip_mirrors_boxes() -> None:
    img = _white_box_image(100, (10, 20, 30, 60))
    out, flipped = hflip(img, np.array([[1, 10, 20, 30, 60]], np.float32))
    assert np.allclose(flipped[0], [1, 70, 20, 90, 60])
    assert np.allclose(_pixel_box(out), flipped[0, 1:])


def _four_white_boxes() -> tuple[list[np.ndarray], list[np.ndarray]]:
    """Four 128×96 black images, each with one white box, and their labels."""
    images, boxes = [], []
    for k in range(4):
        img = np.zeros((96, 128, 3), np.uint8)
        img[20:70, 30 + 10 * k:60 + 10 * k] = 255
        images.append(img)
        boxes.append(np.array([[k % 2, 30 + 10 * k, 20, 60 + 10 * k, 70]], np.float32))
    return images, boxes


def _assert_boxes_cover_white(canvas: np.ndarray, merged: np.ndarray, w: int, h: int) -> None:
    for _, x1, y1, x2, y2 in merged:
        assert 0 <= x1 < x2 <= w and 0 <= y1 < y2 <= h
        patch = canvas[int(np.ceil(y1)):int(y2), int(np.ceil(x1)):int(x2), 0]
        assert patch.size and patch.mean() > 200  # the box covers white pixels


def test_mosaic_boxes_label_their_pixels_and_cut_boxes_are_clipped() -> None:
    images, boxes = _four_white_boxes()
    canvas, merged = mosaic(images, boxes, 160, np.random.default_rng(0), 0.3)
    assert canvas.shape == (160, 160, 3) and len(merged) >= 1
    _assert_boxes_cover_white(canvas, merged, 160, 160)


def test_mosaic_on_a_4_3_canvas() -> None:
    images, boxes = _four_white_boxes()
    canvas, merged = mosaic(images, boxes, (192, 128), np.random.default_rng(3), 0.3)
    assert canvas.shape == (128, 192, 3) and len(merged) >= 1
    _assert_boxes_cover_white(canvas, merged, 192, 128)
    # a square canvas given as (S, S) draws the same as one given as S
    a = mosaic(images, boxes, 160, np.random.default_rng(5), 0.3)
    b = mosaic(images, boxes, (160, 160), np.random.default_rng(5), 0.3)
    assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1])


def test_hsv_jitter_keeps_grey_grey_and_is_seeded() -> None:
    img = np.full((8, 8, 3), 100, np.uint8)
    a = hsv_jitter(img, np.random.default_rng(1), (0.015, 0.5, 0.3))
    b = hsv_jitter(img, np.random.default_rng(1), (0.015, 0.5, 0.3))
    assert np.array_equal(a, b)
    assert np.ptp(a.astype(int), axis=2).max() <= 1  # no saturation to scale: still grey
