"""Threads: the GIL is released while learning and planning, a Skill is shared, and two
threads planning at once give the plans one thread gives."""

from __future__ import annotations

import sys
import threading
import time

import numpy as np
import safegait as sg


def requests(skill: sg.Skill, seed: int, n: int) -> list[dict]:
    """A seeded sequence of replans around the paper's tasks (footholds moved by up to
    2 cm forward or back and 5 mm sideways; every third without a current state, the others
    from the unperturbed plan's start with the CoM velocity changed by up to 1 cm/s)."""
    rng = np.random.default_rng(seed)
    base = {t: sg.Footholds.for_task(t, skill.robot) for t in ("task1", "task2")}
    plans = {t: skill.plan(task=t) for t in base}
    out = []
    for k in range(n):
        task = ("task1", "task2")[k % 2]
        f = base[task]
        d = rng.uniform(-1.0, 1.0, size=(3, 3)) * np.array([0.02, 0.005, 0.0])
        dv = np.zeros(9)
        dv[3:5] = rng.uniform(-0.01, 0.01, size=2)
        state = plans[task].eval(0.0) + dv if k % 3 else None
        out.append(
            dict(
                previous=f.previous + d[0],
                current=f.current + d[1],
                next=f.next + d[2],
                state=state,
            )
        )
    return out


def plan_all(planner: sg.Planner, reqs: list[dict]) -> list[np.ndarray]:
    return [planner.plan(**r).sample()["eta"] for r in reqs]


def test_two_threads_plan_as_one(skill: sg.Skill) -> None:
    reqs = [requests(skill, seed, 12) for seed in (1, 2)]
    # One thread, one planner per sequence (each warm-starts along its own sequence).
    expected = [plan_all(skill.planner(), r) for r in reqs]
    results: list[list[np.ndarray]] = [[], []]
    barrier = threading.Barrier(2)

    errors: list[BaseException] = []

    def work(i: int) -> None:
        planner = skill.planner()  # its own planner, the shared skill
        barrier.wait()
        try:
            results[i] = plan_all(planner, reqs[i])
        except BaseException as e:
            errors.append(e)

    threads = [threading.Thread(target=work, args=(i,)) for i in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors, errors
    for got, want in zip(results, expected):
        assert len(got) == len(want) == 12
        for g, w in zip(got, want):
            np.testing.assert_array_equal(g, w)


def test_one_planner_shared_by_threads(skill: sg.Skill) -> None:
    """A planner used from two threads serialises their calls: every plan is verified and
    equals the same request planned cold (up to the warm start's round-off)."""
    planner = skill.planner()
    reqs = requests(skill, 7, 8)
    got: dict[int, np.ndarray] = {}
    errors: list[BaseException] = []

    def work(idx: list[int]) -> None:
        try:
            for i in idx:
                plan = planner.plan(**reqs[i])
                assert plan.verified
                got[i] = plan.sample()["eta"]
        except BaseException as e:  # reported by the test, not lost in the thread
            errors.append(e)

    threads = [threading.Thread(target=work, args=(list(range(k, 8, 2)),)) for k in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors, errors
    assert sorted(got) == list(range(8))
    for i, eta in got.items():
        cold = skill.plan(**reqs[i]).sample()["eta"]
        np.testing.assert_allclose(eta, cold, atol=1e-7)


def stamps_inside(calls: list) -> list[int]:
    """Run the ``calls`` one after another in a worker thread while this thread takes
    timestamps; return, per call, how many timestamps fall inside it.

    Taking a timestamp needs the GIL, and the switch interval is set far above the calls'
    duration, so that the interpreter never takes the GIL from a thread that holds it: a
    call that held the GIL would see no timestamp at all. With the GIL released, this thread
    keeps taking them, one every few hundred microseconds.
    """
    spans: list[tuple[float, float]] = []
    done = threading.Event()

    def target() -> None:
        for call in calls:
            t0 = time.perf_counter()
            call()
            spans.append((t0, time.perf_counter()))
        done.set()

    stamps: list[float] = []
    interval = sys.getswitchinterval()
    sys.setswitchinterval(10.0)
    try:
        worker = threading.Thread(target=target)
        worker.start()
        while not done.is_set():
            stamps.append(time.perf_counter())
            time.sleep(0.0002)
        worker.join()
    finally:
        sys.setswitchinterval(interval)
    s = np.array(stamps)
    return [int(np.count_nonzero((s > a) & (s < b))) for a, b in spans]


def busy_python(seconds: float = 0.003) -> None:
    """A call that holds the GIL: pure Python for a few milliseconds."""
    t0 = time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        pass


def test_learning_planning_and_walking_release_the_gil(walker2: sg.Robot) -> None:
    # The method sees a call that holds the GIL as such.
    assert sum(stamps_inside([busy_python] * 10)) == 0
    learns = stamps_inside([lambda: sg.Skill.learn(walker2)] * 4)
    assert min(learns) >= 3, learns
    skill = sg.Skill.learn(walker2)
    plans = stamps_inside([lambda: skill.plan(task="task2")] * 30)  # cold, a few ms each
    assert sum(plans) >= 10, plans
    assert stamps_inside([lambda: sg.walk("stone")])[0] >= 5
