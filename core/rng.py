"""Named random streams: every seed derivation of the project, defined once.

A stream is a :class:`numpy.random.Generator` built from a user-facing seed and a stream
name, ``rng_stream(seed, "terrain.rocks")``. The name selects the seed material in
:data:`STREAMS`: ``SeedSequence([seed, *entropy], spawn_key=spawn_key)``. Distinct names
give statistically independent streams for one seed, so switching one consumer off or
changing how many numbers it draws leaves every other consumer's draws unchanged.

Some parts of a sample are handed an integer seed instead of a generator (a Mitsuba
render, a range scan); :func:`derived_seed` derives those from labels that name them
(``"sensor", "lidar"``), so that the same part gets the same seed wherever it occurs:
the common random numbers that pair the samples of a study.

The table entries reproduce exactly the seed material the code used before the streams
had names (``tests/core/test_rng.py`` pins each against its legacy construction), so
naming them changed no number.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass

import numpy as np

__all__ = ["STREAMS", "Stream", "derived_seed", "rng_stream", "seed_sequence"]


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
                              "terrain (landsight.scenes.procedural) or of those added onto "
                              "a DEM (landsight.scenes.detail)"),
    "terrain.rocks": Stream(spawn_key=(2,), why="rock sizes, centres and shapes of a "
                            "procedural terrain (landsight.scenes.procedural) or of those "
                            "added onto a DEM (landsight.scenes.detail)"),
    "spacecraft.attitude_jitter": Stream(entropy=(17,), why="roll, pitch, yaw jitter of a "
                                         "study's spacecraft "
                                         "(landsight.studies.experiment.step)"),
    "camera.los_jitter": Stream(entropy=(0x717,), why="phases of the line-of-sight jitter "
                                "tones over an exposure (landsight.renderers.optics)"),
    "camera.fixed_pattern": Stream(entropy=(0xF1ED,), why="PRNU and DSNU maps from the "
                                   "camera's fpn_seed (landsight.renderers.detector_noise)"),
    "camera.temporal_noise": Stream(entropy=(0x5E4D,), why="shot and read noise of one frame "
                                    "(landsight.renderers.detector_noise)"),
    "scan.frame": Stream(why="a range scan's attitude jitter, then its range noise "
                         "(landsight.renderers.scan); the seed's own sequence"),
    "site.targets": Stream(entropy=(0x7A6E7,), why="the landing targets of a sample's "
                           "[site] targets = random | hazardous "
                           "(landsight.studies.experiment.targets)"),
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


def derived_seed(seed: int, *labels: str | int) -> int:
    """A 31-bit integer seed for the part of the work that ``labels`` name.

    Some parts are handed an integer seed instead of a generator (a Mitsuba render, a
    range scan, a descent step). Their seed is the first four bytes of the SHA-256 of
    ``[seed, *labels]`` as compact JSON: the same labels give the same seed on every
    machine and in every run, and different labels give unrelated seeds, whatever
    else the study contains.

    Parameters
    ----------
    seed : int
        The parent seed (a study's, a sample's, a step's).
    *labels : str or int
        What the part is: ``"sensor", "lidar"``; ``"descent.step", 3``; a sample's
        parameters as canonical JSON.
    """
    text = json.dumps([int(seed), *labels], separators=(",", ":"), sort_keys=True)
    digest = hashlib.sha256(text.encode()).digest()
    return int.from_bytes(digest[:4], "little") & 0x7FFFFFFF
