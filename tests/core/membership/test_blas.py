"""single_threaded_blas: BLAS on one thread inside the block, restored after it."""


import numpy as np
import pytest
from threadpoolctl import threadpool_info, threadpool_limits

from exgrasp.core.membership.blas import single_threaded_blas


def test_single_threaded_blas_is_reentrant():
    with single_threaded_blas(), single_threaded_blas():
        x = np.ones((3, 6)) @ np.ones((6, 2))
    np.testing.assert_allclose(x, 6.0, rtol=0, atol=0)


def _blas_threads() -> list[int]:
    return [info["num_threads"] for info in threadpool_info() if info["user_api"] == "blas"]


def test_single_threaded_blas_limits_and_restores_the_thread_count():
    if not _blas_threads():
        pytest.skip("threadpoolctl sees no BLAS library in this numpy build")
    with threadpool_limits(2, user_api="blas"):
        before = _blas_threads()
        with single_threaded_blas():
            assert _blas_threads() == [1] * len(before)
            with single_threaded_blas():  # re-entrant: the inner block changes nothing
                assert _blas_threads() == [1] * len(before)
            assert _blas_threads() == [1] * len(before)  # still inside the outer block
        assert _blas_threads() == before


def test_single_threaded_blas_restores_the_thread_count_after_an_exception():
    if not _blas_threads():
        pytest.skip("threadpoolctl sees no BLAS library in this numpy build")
    with threadpool_limits(2, user_api="blas"):
        before = _blas_threads()
        with pytest.raises(ZeroDivisionError), single_threaded_blas():
            raise ZeroDivisionError
        assert _blas_threads() == before
        with single_threaded_blas():  # the depth was reset: a new block limits again
            assert _blas_threads() == [1] * len(before)
        assert _blas_threads() == before



def test_the_library_scan_is_kept_until_modules_are_imported(monkeypatch):
    import sys
    import types

    from exgrasp.core.membership import blas

    first = blas._controller()
    assert blas._controller() is first  # no import in between: the same scan
    monkeypatch.setitem(sys.modules, "exgrasp_test_fake_extension", types.ModuleType("fake"))
    second = blas._controller()
    assert second is not first  # a new module may bring a BLAS: scanned again
    if _blas_threads():
        with threadpool_limits(2, user_api="blas"):
            with single_threaded_blas():
                assert _blas_threads() == [1] * len(_blas_threads())
            assert set(_blas_threads()) == {2}
