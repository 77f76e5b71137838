"""Five-fold cross-validation splits, image-wise and object-wise.

Image-wise: the source images are shuffled and dealt into five folds, so every augmentation of
an image stays in its image's fold. Object-wise: the objects are shuffled and dealt, so no object
appears in both the training and the test part of a fold. Training on fold K uses the other four.
"""

from __future__ import annotations

import random

FOLDS = 5
SPLITS = ("image-wise", "object-wise")


def assign_folds(keys: list[str], seed: int, folds: int = FOLDS) -> dict[str, int]:
    """Deal keys into folds 0..folds-1, after a seeded shuffle."""
    order = sorted(set(keys))
    random.Random(seed).shuffle(order)
    return {key: index % folds for index, key in enumerate(order)}


def fold_of_images(image_ids: list[str], object_of: dict[str, str], seed: int) -> dict[str, dict[str, int]]:
    """Per split kind, the fold of every source image."""
    by_image = assign_folds(image_ids, seed)
    by_object = assign_folds([object_of[i] for i in image_ids], seed)
    return {
        "image-wise": {i: by_image[i] for i in image_ids},
        "object-wise": {i: by_object[object_of[i]] for i in image_ids},
    }
