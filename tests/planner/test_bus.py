"""The bus driver's strategy (sec. 5.2) under the simulated and the real clock."""

import asyncio

import pytest

from sensorplan.planner.bus import BusDriver
from sensorplan.planner.clock import RealClock, SimulatedClock

BUS = BusDriver(first_timeout=1.0, gap=0.25)


def collect(clock, others=None, **kw):
    sink = others if others is not None else []
    return BUS.collect(clock, lambda e: e.startswith("request"), sink.append, **kw)


async def _scenario(clock_factory):
    clock = clock_factory()
    clock.post(0.10, "request a")
    clock.post(0.30, "request b")      # within 0.25 s of a: same bus
    clock.post(0.40, "report x")       # not a request: handed over, does not end the wait
    clock.post(0.90, "request late")   # 0.6 s after b: misses this bus
    others: list = []
    first = await collect(clock, others)
    left_at = clock.now()
    second = await collect(clock, others)
    third = await collect(clock, others)  # nobody asks: T passes
    return first, left_at, second, third, others, clock.now()


# The real clock runs at full speed here: its margins (50 ms between two requests and
# the gap, 350 ms before the late request) hold on a loaded machine.
@pytest.mark.parametrize("kind", ["simulated", pytest.param("real", marks=pytest.mark.slow)])
def test_bus_waits_while_requests_keep_coming_and_leaves_after_the_gap(kind):
    factory = SimulatedClock if kind == "simulated" else (lambda: RealClock(scale=1.0))
    first, left_at, second, third, others, end = asyncio.run(_scenario(factory))
    assert first == ["request a", "request b"]
    assert others == ["report x"]
    assert second == ["request late"] and third == []
    if kind == "simulated":
        assert left_at == pytest.approx(0.30 + 0.25)
        assert end == pytest.approx(0.90 + 0.25 + 1.0)
    else:
        assert 0.55 <= left_at < 0.90  # real time: after the gap, before the late request
        assert end >= 0.90 + 0.25 + 1.0


@pytest.mark.parametrize("kind", ["simulated", pytest.param("real", marks=pytest.mark.slow)])
def test_a_module_that_never_answers_does_not_stall_the_bus(kind):
    async def main():
        clock = SimulatedClock() if kind == "simulated" else RealClock(scale=0.5)
        # Three modules were told they are wanted; only one ever answers.
        clock.post(0.05, "request only")
        got = await collect(clock)
        return got, clock.now()

    got, t = asyncio.run(main())
    assert got == ["request only"]
    if kind == "simulated":
        assert t == pytest.approx(0.30)
    else:  # the gap after the one answer, well before T would have run out
        assert 0.30 <= t < 0.90


def test_with_no_request_at_all_the_bus_leaves_after_t():
    clock = SimulatedClock()
    assert asyncio.run(collect(clock)) == []
    assert clock.now() == pytest.approx(1.0)


def test_waiting_for_a_working_module_has_no_t_but_respects_the_time_limit():
    clock = SimulatedClock()
    clock.post(50.0, "report done")
    others: list = []
    assert asyncio.run(collect(clock, others, wait_forever=True)) == []
    assert others == ["report done"] and clock.now() == pytest.approx(51.0)
    assert asyncio.run(collect(clock, wait_forever=True, limit=60.0)) == []
    assert clock.now() == pytest.approx(60.0)
