"""Named random streams: reproducible, independent, and each the very stream it replaced."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from landsight.core.rng import SEED_STRIDES, STREAMS, part_seed, rng_stream, seed_sequence

SEEDS = (0, 7, 2**31 - 1, 2**40 + 3)

#: How each stream was built before it had a name (the numbers must not change).
LEGACY = {
    "terrain.relief": lambda s: np.random.default_rng(np.random.SeedSequence(s, spawn_key=(0,))),
    "terrain.craters": lambda s: np.random.default_rng(
        np.random.SeedSequence(s, spawn_key=(1,))),
    "terrain.rocks": lambda s: np.random.default_rng(np.random.SeedSequence(s, spawn_key=(2,))),
    "spacecraft.attitude_jitter": lambda s: np.random.default_rng([s, 17]),
    "camera.los_jitter": lambda s: np.random.default_rng(np.random.SeedSequence([s, 0x717])),
    "camera.fixed_pattern": lambda s: np.random.default_rng(np.random.SeedSequence([s, 0xF1ED])),
    "camera.temporal_noise": lambda s: np.random.default_rng(
        np.random.SeedSequence([s, 0x5E4D])),
    "scan.frame": lambda s: np.random.default_rng(s),
}

#: The integer seed derivations before they had a name.
LEGACY_PARTS = {
    "suite.sensor": lambda s, k: s + 1000 * k,
    "descent.step": lambda s, k: s + 7919 * k,
}


def test_every_stream_has_its_legacy_pin_and_a_reason():
    assert set(LEGACY) == set(STREAMS)
    assert set(LEGACY_PARTS) == set(SEED_STRIDES)
    assert all(s.why for s in STREAMS.values()) and all(w for _, w in SEED_STRIDES.values())


@pytest.mark.parametrize("name", sorted(LEGACY))
@pytest.mark.parametrize("seed", SEEDS)
def test_stream_equals_its_legacy_construction(name, seed):
    new, old = rng_stream(seed, name), LEGACY[name](seed)
    assert new.bit_generator.state == old.bit_generator.state
    np.testing.assert_array_equal(new.standard_normal(64), old.standard_normal(64))


@pytest.mark.parametrize("name", sorted(LEGACY_PARTS))
def test_part_seed_equals_its_legacy_offset(name):
    for seed, index in itertools.product(SEEDS, range(4)):
        assert part_seed(seed, name, index) == LEGACY_PARTS[name](seed, index)
    assert len({part_seed(3, name, k) for k in range(10)}) == 10


@pytest.mark.parametrize("name", sorted(STREAMS))
def test_streams_are_reproducible(name):
    a, b = rng_stream(11, name).random(256), rng_stream(11, name).random(256)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, rng_stream(12, name).random(256))


def test_distinct_names_give_independent_streams():
    n = 20_000
    draws = {name: rng_stream(5, name).random(n) for name in STREAMS}
    states = {tuple(seed_sequence(5, name).generate_state(4)) for name in STREAMS}
    assert len(states) == len(STREAMS)
    for a, b in itertools.combinations(STREAMS, 2):
        assert not np.any(draws[a][:100] == draws[b][:100]), (a, b)
        # uncorrelated: the sample correlation of independent uniforms has std 1/sqrt(n)
        assert abs(np.corrcoef(draws[a], draws[b])[0, 1]) < 5.0 / np.sqrt(n), (a, b)


def test_unknown_names_are_refused_with_the_known_ones():
    with pytest.raises(KeyError, match="unknown random stream 'terrain.rock'.*terrain.rocks"):
        rng_stream(0, "terrain.rock")
    with pytest.raises(KeyError, match="unknown seed stride 'step'.*descent.step"):
        part_seed(0, "step", 1)
