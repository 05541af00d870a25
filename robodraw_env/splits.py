"""Train / validation / test splits of drawings, by a stable hash of each drawing's identity.

A corrector's thresholds and hyper-parameters are chosen on ``val`` and its figures reported on
``test``: drawings (generated ids, KanjiVG characters, image files) and the sim's brushes and
papers (``robodraw_env.sim.library``) each fall in exactly one split. The hash is of the
identity (an id, a character, a file name), so a split never depends on sampling order.
"""

from __future__ import annotations

import hashlib

import numpy as np

SPLITS = ("train", "val", "test")
RESIDUES = {"train": (0, 1, 2, 3, 4, 5, 6), "val": (7,), "test": (8, 9)}  # 70 / 10 / 20 %


def bucket(key: str | int) -> int:
    """0..9, stable across runs and machines."""
    if isinstance(key, (int, np.integer)):
        return int(key) % 10
    return int(hashlib.blake2b(str(key).encode(), digest_size=4).hexdigest(), 16) % 10


def in_split(key: str | int, split: str) -> bool:
    if split == "all":
        return True
    if split not in RESIDUES:
        raise ValueError(f"split must be one of {('all',) + SPLITS}, got {split!r}")
    return bucket(key) in RESIDUES[split]


def split_id(rng: np.random.Generator, split: str) -> int:
    """A generated drawing's id in ``split`` (its last decimal digit is the bucket)."""
    k = int(rng.integers(0, 2**40))
    if split == "all":
        return 10 * k + int(rng.integers(10))
    res = RESIDUES[split]
    return 10 * k + int(res[int(rng.integers(len(res)))])


def filter_split(keys: list, split: str) -> list:
    """The keys in ``split``; all of them if the split would otherwise be empty is an error."""
    out = [k for k in keys if in_split(k if not hasattr(k, "stem") else k.stem, split)]
    if not out:
        raise ValueError(f"no drawing of {len(keys)} falls in split {split!r}")
    return out
