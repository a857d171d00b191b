"""The numba hash index behaves like a dict that numbers keys in order of first insertion."""
import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from hsa_theory.hash_index import find, find_or_insert, grown, has_room, new_index


@given(st.integers(1, 3), st.lists(st.integers(-2**62, 2**62), min_size=1, max_size=300))
def test_index_numbers_keys_like_a_dict(width, words):
    keys = [tuple(words[i:i + width]) for i in range(0, len(words) - width + 1, width)] * 2
    slots, kt, meta = new_index(width, rows=2)
    ref: dict = {}
    for key in keys:
        if not has_room(slots, kt, meta, 1):
            slots, kt = grown(slots, kt, meta)
        kbuf = np.array(key, np.int64)
        expect_new = key not in ref
        expect_row = ref.setdefault(key, len(ref))
        assert find_or_insert(slots, kt, meta, kbuf) == (expect_row, expect_new)
        assert 2 * meta[0] <= slots.shape[0]
    assert meta[0] == len(ref)
    for key, row in ref.items():
        assert find(slots, kt, np.array(key, np.int64)) == row
    assert find(slots, kt, np.array([2**63 - 1] * width, np.int64)) == -1
