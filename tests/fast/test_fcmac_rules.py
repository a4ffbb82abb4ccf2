"""The FCMAC encoding's two paths compiled (rvq.fast.rules): the two-dimensional one gives the general one's bits."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

pytest.importorskip("numba", reason="the fast engine needs numba (pip install 'rvq[fast]')")

from rvq.fast import kernels  # noqa: E402
from rvq.features import fcmac  # noqa: E402
from tests.features.test_fcmac import SEEDED, plane_encodings, plane_fcmacs, plane_point  # noqa: E402

K = kernels()
from rvq.fast.rules import compiled  # noqa: E402  (after kernels(): it needs numba)

plane, general = compiled(fcmac.encode_plane_into), compiled(fcmac.encode_any_into)


@SEEDED
@given(plane_fcmacs(), st.data())
def test_compiled_plane_encoding_is_the_general_one_and_the_readable_one(f, data):
    x = plane_point(f, data)
    for obs in (x, x.astype(np.float32)):
        home, got, want_home, want = plane_encodings(f, obs, plane, general)
        readable_home, readable = plane_encodings(f, obs, fcmac.encode_plane_into, fcmac.encode_any_into)[:2]
        assert home == want_home == readable_home
        np.testing.assert_array_equal(got[0], want[0])
        np.testing.assert_array_equal(got[0], readable[0])
        assert got[1].tobytes() == want[1].tobytes() == readable[1].tobytes()
