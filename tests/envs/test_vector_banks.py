"""Tests of envs/vector_banks.py: the batched episode draws."""

from __future__ import annotations

import numpy as np
import pytest

from wing_env.envs.vector_banks import uniforms


@pytest.mark.parametrize("bit_generator", [np.random.PCG64, np.random.MT19937])
def test_uniforms_equal_generator_random_bit_for_bit(bit_generator):
    def gens():
        return [np.random.Generator(bit_generator(s)) for s in range(6)]

    ids = [4, 1, 5]
    ref, fast = gens(), gens()
    expected = np.array([ref[i].random(7) for i in ids])
    out = np.empty((3, 7))
    uniforms(fast, ids, out)
    assert np.array_equal(out, expected)
    # the generators are left in the same state: the next draws agree too
    assert all(ref[i].random() == fast[i].random() for i in range(6))


def test_uniforms_of_no_env_write_nothing():
    out = np.empty((0, 5))
    uniforms([np.random.default_rng(0)], [], out)
    assert out.shape == (0, 5)
