"""The planners hold BLAS at one thread: the same bits on any core count, and no oversubscribed BLAS threads."""

from __future__ import annotations

import numpy as np
import pytest
from threadpoolctl import threadpool_info

from electrograsp._blas import PLANNING_BLAS_THREADS, blas_threads, single_blas_thread
from electrograsp.planning import Aico, AicoParams, Task
from electrograsp.planning.task import LinearMap, PostureMap
from electrograsp.transfer.grasp_pose import GraspPoseParams, solve_grasp_pose

#: A caller's BLAS thread count that differs from the planners' own.
CALLER_THREADS = 2
#: A grasp-posture-sized least squares: rows x joints (the Shadow's is ~2400 x 27).
ROWS, JOINTS = 2400, 27

pytestmark = pytest.mark.skipif(not any(i["user_api"] == "blas" for i in threadpool_info()),
                                reason="no BLAS library that threadpoolctl can control is loaded")


def _blas_threads_now() -> set[int]:
    return {i["num_threads"] for i in threadpool_info() if i["user_api"] == "blas"}


class _Recording(LinearMap):
    """A linear map that notes the BLAS thread counts it is evaluated under."""

    def __init__(self, a):
        super().__init__(a)
        self.seen: set[int] = set()

    def evaluate(self, q):
        self.seen |= _blas_threads_now()
        return super().evaluate(q)


def test_aico_and_the_grasp_posture_solve_run_on_one_blas_thread_and_give_the_caller_back_its_own():
    rng = np.random.default_rng(0)
    a = rng.normal(size=(6, 4))
    aico_map, pose_map = _Recording(a), _Recording(a)
    with blas_threads(CALLER_THREADS):
        before = _blas_threads_now()
        Aico(AicoParams(T=10, max_iterations=3), np.zeros(4), W=np.eye(4),
             tasks=[Task(aico_map, 10.0, rng.normal(size=6))]).solve()
        solve_grasp_pose([Task(pose_map, 10.0, rng.normal(size=6), final_only=True)], [np.zeros(4)],
                         -np.ones(4) * 5, np.ones(4) * 5, 5, GraspPoseParams(max_evaluations=5))
        after = _blas_threads_now()
    assert aico_map.seen == {PLANNING_BLAS_THREADS} and pose_map.seen == {PLANNING_BLAS_THREADS}
    assert before == after == {CALLER_THREADS}


def test_a_grasp_sized_least_squares_has_the_same_bits_under_any_caller_thread_count():
    """Trust-region least squares on a tall dense Jacobian (its SVD and products are what OpenBLAS threads): the
    solution must not depend on the caller's BLAS threads."""
    rng = np.random.default_rng(1)
    a = rng.normal(size=(ROWS, JOINTS))
    tasks = [Task(LinearMap(a), 1.0, rng.normal(size=ROWS), final_only=True),
             Task(PostureMap(JOINTS), 1e-2, np.zeros(JOINTS), final_only=True)]

    def solve():
        return solve_grasp_pose(tasks, [rng.normal(size=JOINTS) * 0.1], -np.ones(JOINTS), np.ones(JOINTS), 5,
                                GraspPoseParams(max_evaluations=20)).q

    state = rng.bit_generator.state
    results = []
    for threads in (1, CALLER_THREADS, 1):
        rng.bit_generator.state = state
        with blas_threads(threads):
            results.append(solve())
    assert all(np.array_equal(results[0], r) for r in results[1:])


def test_the_decorator_keeps_the_function_and_restores_the_threads_on_error():
    @single_blas_thread
    def fails():
        """Doc."""
        assert _blas_threads_now() == {PLANNING_BLAS_THREADS}
        raise ValueError("boom")

    with blas_threads(CALLER_THREADS):
        with pytest.raises(ValueError, match="boom"):
            fails()
        assert _blas_threads_now() == {CALLER_THREADS}
    assert fails.__doc__ == "Doc." and fails.__name__ == "fails"
