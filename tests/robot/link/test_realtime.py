"""Scheduling helpers: the threads favoured for a block and given their own nice values
back; the calling thread pinned and unpinned."""

import os
import threading

import pytest

from robot.link.realtime import favoured, link_split, pinned


def _nice(tid: int) -> int:
    return os.getpriority(os.PRIO_PROCESS, tid)


def _may_raise() -> bool:
    """Whether this process may lower a thread's nice value (root with CAP_SYS_NICE, or an
    RLIMIT_NICE that allows it): tried on a thread of its own."""
    allowed = []

    def probe():
        me = threading.get_native_id()
        try:
            os.setpriority(os.PRIO_PROCESS, me, _nice(me) - 1)
            allowed.append(True)
        except PermissionError:
            allowed.append(False)

    thread = threading.Thread(target=probe)
    thread.start()
    thread.join()
    return allowed[0]


def test_favoured_raises_every_thread_for_the_block_and_restores_each():
    started, stop = threading.Event(), threading.Event()
    tids = []

    def other():
        tids.append(threading.get_native_id())
        os.setpriority(os.PRIO_PROCESS, 0, 5)  # this thread alone, on Linux
        started.set()
        stop.wait(10)

    thread = threading.Thread(target=other)
    thread.start()
    started.wait(10)
    me = threading.get_native_id()
    before = _nice(me)
    allowed = _may_raise()
    try:
        with favoured(-3) as raised:
            if allowed:
                assert raised >= 2 and _nice(me) == min(before, -3) and _nice(tids[0]) == -3
            else:  # not allowed: nothing changes
                assert raised == 0 and _nice(tids[0]) == 5
        assert _nice(me) == before and _nice(tids[0]) == 5
    finally:
        stop.set()
        thread.join()


def test_favoured_leaves_threads_already_above_it():
    if not _may_raise():
        pytest.skip("this process may not raise a thread's priority")
    me = threading.get_native_id()
    before = _nice(me)
    os.setpriority(os.PRIO_PROCESS, me, -12)
    try:
        with favoured(-3):
            assert _nice(me) == -12
        assert _nice(me) == -12
    finally:
        os.setpriority(os.PRIO_PROCESS, me, before)


def test_pinned_gives_the_cpus_back():
    split = link_split()
    if split is None:
        pytest.skip("one CPU")
    before = os.sched_getaffinity(0)
    with pinned(split[1]):
        assert os.sched_getaffinity(0) == split[1]
    assert os.sched_getaffinity(0) == before
