"""The sensor table: one row per sensor, from which the kernel, the names and the exact tools' rule derive."""
import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from hsa_theory.decisions import SIGMA as RECORDS_SIGMA
from hsa_theory.sensors import _MIX, CHANNELS, FAULTY, FULL, REDUCED, SENSOR_TABLE, SENSORS, SIGMA, _mixed, channels, masks

S = np.arange(16)   # type sets: bit 0 unplaced peg, 1 free disk, 2 placed peg, 3 empty


def test_the_rule_per_type_set_is_the_papers():
    assert (SIGMA["full"] == S).all()                                   # every grid
    assert (SIGMA["reduced"] == S & 3).all()                            # G_p, G_d only
    assert (SIGMA["faulty"] == (((S & 5) > 0) | (((S & 6) > 0) << 1))).all()   # any peg, any disk
    assert RECORDS_SIGMA is SIGMA and set(CHANNELS) == set(SIGMA) == set(SENSORS) == set(SENSOR_TABLE)
    assert (FULL, REDUCED, FAULTY) == (0, 1, 2)


@settings(max_examples=200, deadline=None)
@given(st.integers(0, 255), st.integers(0, 255), st.integers(0, 255), st.integers(0, 255))
def test_kernel_channels_follow_the_table(gp, gd, gpd, ge):
    assert channels(FULL, gp, gd, gpd, ge) == (gp, gd, gpd, ge)
    assert channels(REDUCED, gp, gd, gpd, ge) == (gp, gd, 0, 0)
    assert channels(FAULTY, gp, gd, gpd, ge) == (gp | gpd, gd | gpd, 0, 0)
    for k in range(len(SENSORS)):   # the written-out rows equal the table's generic path
        assert channels(k, gp, gd, gpd, ge) == tuple(_mixed(_MIX[k, c], gp, gd, gpd, ge) for c in range(4))


def test_masks_by_name_agree_with_the_octant_rule():
    """Per octant, a sensor's bits are SIGMA of the octant's type set (a placed peg at cell 0, one held)."""
    pegs, disks = np.array([0, -1]), np.array([0, 9])
    full = masks("full", pegs, disks, 1, 0, 2)
    for name in SENSORS:
        got = masks(name, pegs, disks, 1, 0, 2)
        assert len(got) == len(CHANNELS[name])
        for a in range(8):
            type_set = sum(((full[x] >> a) & 1) << x for x in range(4))
            assert sum(((got[c] >> a) & 1) << c for c in range(len(got))) == SIGMA[name][type_set]
