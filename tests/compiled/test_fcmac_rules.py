"""The FCMAC encoding's two paths compiled (rvq.compiled.rules): the two-dimensional one gives the general one's bits."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

pytest.importorskip("numba", reason="the fast engine needs numba (pip install 'rvq[fast]')")

from rvq.features import fcmac  # noqa: E402
from tests.features.test_fcmac import SEEDED, assert_plane_is_general, plane_fcmacs, plane_point  # noqa: E402
from tests.same_bits import compiled_rule  # noqa: E402


@SEEDED
@given(plane_fcmacs(), st.data())
def test_compiled_plane_encoding_is_the_general_one_and_the_readable_one(f, data):
    plane, general = compiled_rule(fcmac.encode_plane_into), compiled_rule(fcmac.encode_any_into)
    x = plane_point(f, data)
    assert_plane_is_general(f, x, plane, general)  # compiled against compiled
    assert_plane_is_general(f, x, plane)  # compiled against the readable general loops
