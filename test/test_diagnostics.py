"""The windowed solve statistics: counts cover the last WINDOW seconds, so a status recovers."""

from diagnostic_msgs.msg import DiagnosticStatus
from ma1400_ik.diagnostics import SolveWindow, WINDOW
import numpy as np
import pytest

OUTCOMES = ('success', 'no_solution', 'invalid_pose', 'internal_error')


class FakeClock:
    """A monotonic clock the test moves by hand (seconds)."""

    def __init__(self, t=1000.0):
        self.t = t

    def __call__(self):
        return self.t


def values(status):
    return {kv.key: kv.value for kv in status.values}


def test_one_failure_warns_until_it_leaves_the_window():
    clock = FakeClock()
    w = SolveWindow(OUTCOMES, window=10.0, clock=clock)
    w.record('success', 20e-6)
    w.record('invalid_pose', 5e-6, 'the target pose contains NaN')
    s = w.status('solver', 'arm')
    assert s.level == DiagnosticStatus.WARN
    v = values(s)
    assert (v['solves'], v['failures'], v['failures.invalid_pose']) == ('2', '1', '1')
    clock.t += 9.9
    w.record('success', 20e-6)
    assert w.status('solver', 'arm').level == DiagnosticStatus.WARN
    clock.t += 0.2                                  # the failure is now 10.1 s old
    s = w.status('solver', 'arm')
    assert s.level == DiagnosticStatus.OK
    v = values(s)
    assert (v['solves'], v['failures'], v['failures.invalid_pose']) == ('1', '0', '0')
    # The totals and the last error are history, not status.
    assert (v['solves_total'], v['failures_total']) == ('3', '1')
    assert v['last_error'] == 'invalid_pose: the target pose contains NaN'
    assert float(v['last_error_age_s']) == pytest.approx(10.1)


def test_counts_per_outcome_follow_the_window():
    clock = FakeClock()
    w = SolveWindow(OUTCOMES, window=5.0, clock=clock)
    for k in range(20):                              # one solve a second, every 4th failing
        w.record('no_solution' if k % 4 == 0 else 'success', 1e-5)
        clock.t += 1.0
    s = w.summary()
    # The window is the last 5 s, (15, 20]: solves k = 16..19, of which k = 16 failed.
    assert s['solves'] == 4 and s['failures'] == 1
    assert s['counts'] == {'success': 3, 'no_solution': 1, 'invalid_pose': 0,
                           'internal_error': 0}
    assert s['solves_total'] == 20 and s['failures_total'] == 5


def test_an_empty_window_is_ok_and_has_no_times():
    clock = FakeClock()
    w = SolveWindow(OUTCOMES, clock=clock)
    s = w.status('solver', 'arm')
    assert s.level == DiagnosticStatus.OK
    v = values(s)
    assert v['solves'] == '0' and 'solve_time_p50_us' not in v and 'last_error_age_s' not in v
    assert float(v['window_s']) == WINDOW


def test_solve_times_are_those_of_the_window():
    clock = FakeClock()
    w = SolveWindow(OUTCOMES, window=1.0, clock=clock)
    w.record('success', 1.0)                         # a slow solve, later out of the window
    clock.t += 2.0
    for _ in range(9):
        w.record('success', 10e-6)
    v = values(w.status('solver', 'arm'))
    assert float(v['solve_time_p50_us']) == pytest.approx(10.0)
    assert float(v['solve_time_p99_us']) == pytest.approx(10.0)


def test_the_number_of_solves_kept_is_bounded():
    clock = FakeClock()
    w = SolveWindow(OUTCOMES, window=10.0, clock=clock, max_events=100)
    for k in range(250):
        w.record('internal_error' if k < 150 else 'success', 1e-6, 'boom')
    s = w.summary()
    assert s['solves'] == 100 and s['failures'] == 0     # the newest 100 are successes
    assert s['solves_total'] == 250 and s['failures_total'] == 150


def test_a_window_must_be_positive():
    with pytest.raises(ValueError, match='window'):
        SolveWindow(OUTCOMES, window=0.0)


def test_percentile_is_numpys_linear_percentile():
    from ma1400_ik.diagnostics import _percentile
    rng = np.random.default_rng(0)
    for n in (1, 2, 3, 10, 1001):
        ordered = np.sort(rng.uniform(size=n))
        for p in (0.0, 50.0, 99.0, 100.0):
            assert _percentile(ordered, p) == pytest.approx(np.percentile(ordered, p), abs=1e-15)
