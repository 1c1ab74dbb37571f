"""ThreadChoice: the option measured faster is used; a change of speed is followed."""

from __future__ import annotations

import copy

from hympc_env.thread_choice import ThreadChoice


def _drive(choice: ThreadChoice, cost: dict, calls: int) -> list:
    used = []
    for _ in range(calls):
        threads = choice.pick()
        used.append(threads)
        choice.record(cost[threads], work=2.0)
    return used


def test_the_faster_option_is_used_and_a_change_of_load_is_followed():
    choice = ThreadChoice((1, None), trials=3, period=20)
    used = _drive(choice, {1: 2.0, None: 1.0}, 6)
    assert used == [1, None] * 3  # measuring: interleaved
    assert choice.chosen is None
    assert _drive(choice, {1: 2.0, None: 1.0}, 20) == [None] * 20
    # the machine got busy: the parallel option is now the slow one; the next round sees it
    _drive(choice, {1: 2.0, None: 5.0}, 6)
    assert choice.chosen == 1
    assert set(_drive(choice, {1: 2.0, None: 5.0}, 20)) == {1}


def test_one_option_is_always_used_and_copies_measure_afresh():
    assert set(_drive(ThreadChoice((4,)), {4: 1.0}, 10)) == {4}
    choice = ThreadChoice((1, None), trials=2, period=5)
    _drive(choice, {1: 1.0, None: 3.0}, 4)
    twin = copy.deepcopy(choice)
    assert choice.chosen == 1 and twin.chosen == 1 and twin.pick() == 1 and twin._calls == 0
