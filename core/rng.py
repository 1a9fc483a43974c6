"""Named random streams: every seed derivation of the project, defined once.

A stream is a :class:`numpy.random.Generator` built from a user-facing seed and a stream
name, ``rng_stream(seed, "terrain.rocks")``. The name selects the seed material in
:data:`STREAMS`: ``SeedSequence([seed, *entropy], spawn_key=spawn_key)``. Distinct names
give statistically independent streams for one seed, so switching one consumer off or
changing how many numbers it draws leaves every other consumer's draws unchanged.

Some parts of a sample are handed an integer seed instead of a generator (a Mitsuba
render, a range scan); :func:`part_seed` derives those as ``seed + stride * index`` with
the strides of :data:`SEED_STRIDES`.

The table entries reproduce exactly the seed material the code used before the streams
had names (``tests/core/test_rng.py`` pins each against its legacy construction), so
naming them changed no number.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["SEED_STRIDES", "STREAMS", "Stream", "part_seed", "rng_stream", "seed_sequence"]


@dataclass(frozen=True)
class Stream:
    """The seed material of a named stream, ``SeedSequence([seed, *entropy], spawn_key)``.

    Attributes
    ----------
    entropy : tuple of int
        Words appended to the seed in the entropy (a fixed stream number).
    spawn_key : tuple of int
        The ``SeedSequence`` spawn key (a child of the seed's own sequence).
    why : str
        What draws from the stream.
    """

    entropy: tuple[int, ...] = ()
    spawn_key: tuple[int, ...] = ()
    why: str = ""


#: Every random stream of the project, by name.
STREAMS: dict[str, Stream] = {
    "terrain.relief": Stream(spawn_key=(0,), why="fractal base relief of a procedural "
                             "terrain (landsight.scenes.procedural)"),
    "terrain.craters": Stream(spawn_key=(1,), why="crater sizes and centres of a procedural "
                              "terrain (landsight.scenes.procedural)"),
    "terrain.rocks": Stream(spawn_key=(2,), why="rock sizes, centres and shapes of a "
                            "procedural terrain (landsight.scenes.procedural)"),
    "spacecraft.attitude_jitter": Stream(entropy=(17,), why="roll, pitch, yaw jitter of a "
                                         "study's spacecraft (landsight.studies.pipeline)"),
    "camera.los_jitter": Stream(entropy=(0x717,), why="phases of the line-of-sight jitter "
                                "tones over an exposure (landsight.renderers.optics)"),
    "camera.fixed_pattern": Stream(entropy=(0xF1ED,), why="PRNU and DSNU maps from the "
                                   "camera's fpn_seed (landsight.renderers.detector_noise)"),
    "camera.temporal_noise": Stream(entropy=(0x5E4D,), why="shot and read noise of one frame "
                                    "(landsight.renderers.detector_noise)"),
    "scan.frame": Stream(why="a range scan's attitude jitter, then its range noise "
                         "(landsight.renderers.scan); the seed's own sequence"),
}

#: Integer seeds of the parts of a sample, ``seed + stride * index``: (stride, why).
SEED_STRIDES: dict[str, tuple[int, str]] = {
    "suite.sensor": (1000, "an active sensor (lidar, radar) at 1-based position `index` of "
                           "the suite (landsight.studies.pipeline)"),
    "descent.step": (7919, "the frame of descent step `index`, 0 first "
                           "(landsight.studies.pipeline)"),
}


def _lookup(table: dict, kind: str, name: str):
    try:
        return table[name]
    except KeyError:
        raise KeyError(f"unknown {kind} {name!r}; known: {', '.join(sorted(table))}") from None


def seed_sequence(seed: int, name: str) -> np.random.SeedSequence:
    """The :class:`numpy.random.SeedSequence` of stream ``name`` for ``seed``.

    Parameters
    ----------
    seed : int
        User-facing seed, >= 0.
    name : str
        A key of :data:`STREAMS`.

    Raises
    ------
    KeyError
        For a name not in :data:`STREAMS`.
    """
    stream = _lookup(STREAMS, "random stream", name)
    return np.random.SeedSequence([int(seed), *stream.entropy], spawn_key=stream.spawn_key)


def rng_stream(seed: int, name: str) -> np.random.Generator:
    """A fresh generator (PCG64) of stream ``name`` for ``seed``, seeded from
    :func:`seed_sequence` (same arguments, same errors): same arguments, same draws."""
    return np.random.default_rng(seed_sequence(seed, name))


def part_seed(seed: int, name: str, index: int) -> int:
    """The integer seed of part ``index`` of kind ``name``: ``seed + stride * index``.

    Parameters
    ----------
    seed : int
        The sample's (or frame's) seed.
    name : str
        A key of :data:`SEED_STRIDES`.
    index : int
        Which part (see the table for where it starts).
    """
    stride, _ = _lookup(SEED_STRIDES, "seed stride", name)
    return int(seed) + stride * int(index)
