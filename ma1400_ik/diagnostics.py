"""
Solve statistics over a sliding time window, and the node's diagnostics status built on them.

Counts cover the last :data:`WINDOW` seconds only (a solve exactly ``WINDOW`` old has left),
so one bad target raises the status to WARN and the status returns to OK once that target
has left the window. The clock is injectable (``clock=``, seconds, monotonic) so tests move
time without sleeping.
"""

import collections
import time

from diagnostic_msgs.msg import DiagnosticStatus, KeyValue
import numpy as np

#: Length of the window (s) that the counts and solve times of the status cover.
WINDOW = 10.0
#: At most this many solves are kept in the window (the oldest go first beyond it).
MAX_EVENTS = 100000


class SolveWindow:
    """
    Solves of the last ``window`` seconds: counts per outcome, solve times, the last error.

    :param outcomes: names of every outcome, the success first (e.g. ``'success'``,
        ``'no_solution'``, ...); each is reported, with 0 when absent.
    :param window: float, seconds.
    :param clock: callable returning the time in seconds (monotonic).
    :param max_events: bound on the solves kept.
    """

    def __init__(self, outcomes, window=WINDOW, clock=time.monotonic, max_events=MAX_EVENTS):
        if not window > 0.0:
            raise ValueError('window must be > 0 s, got %r' % (window,))
        self.outcomes = tuple(outcomes)
        self.window = float(window)
        self._clock = clock
        self._max_events = int(max_events)
        self._events = collections.deque()          # (time s, outcome, solve time s)
        self._counts = collections.Counter()
        self._totals = collections.Counter()
        self._last_error = ''
        self._last_error_time = None

    def record(self, outcome, seconds, message=''):
        """
        Count one solve.

        :param outcome: one of ``outcomes``.
        :param seconds: float, how long the solve took (s).
        :param message: the reason of a failure (kept as the last error).
        """
        now = self._clock()
        self._events.append((now, outcome, seconds))
        self._counts[outcome] += 1
        self._totals[outcome] += 1
        if outcome != self.outcomes[0]:
            self._last_error = '%s: %s' % (outcome, message)
            self._last_error_time = now
        if len(self._events) > self._max_events:
            self._drop_oldest()

    def summary(self):
        """
        Summarise the window as it is now.

        :return: dict with ``solves``, ``failures``, ``counts`` (outcome -> int, every
            outcome), ``solve_times`` (ndarray of seconds), ``solves_total``,
            ``failures_total`` (since start), ``last_error`` and ``last_error_age``
            (s, or None before any error).
        """
        horizon = self._clock() - self.window
        while self._events and self._events[0][0] <= horizon:
            self._drop_oldest()
        solves = len(self._events)
        success = self.outcomes[0]
        total = sum(self._totals.values())
        return {
            'solves': solves,
            'failures': solves - self._counts[success],
            'counts': {name: self._counts[name] for name in self.outcomes},
            'solve_times': np.array([e[2] for e in self._events], dtype=float),
            'solves_total': total,
            'failures_total': total - self._totals[success],
            'last_error': self._last_error,
            'last_error_age': (None if self._last_error_time is None
                               else self._clock() - self._last_error_time),
        }

    def status(self, name, hardware_id):
        """
        Build a ``diagnostic_msgs/DiagnosticStatus`` of the window: WARN while it holds a failure.

        :param name: the status name. :param hardware_id: the hardware id.
        """
        s = self.summary()
        status = DiagnosticStatus(name=name, hardware_id=hardware_id)
        status.level = DiagnosticStatus.OK if s['failures'] == 0 else DiagnosticStatus.WARN
        status.message = '%d solves, %d failures in the last %g s' % (
            s['solves'], s['failures'], self.window)
        values = [('window_s', '%g' % self.window), ('solves', s['solves']),
                  ('failures', s['failures'])]
        values += [('failures.' + o, s['counts'][o]) for o in self.outcomes[1:]]
        times_us = s['solve_times'] * 1e6
        if times_us.size:
            ordered = np.sort(times_us)
            values += [('solve_time_p50_us', '%.1f' % _percentile(ordered, 50.0)),
                       ('solve_time_p99_us', '%.1f' % _percentile(ordered, 99.0))]
        values += [('solves_total', s['solves_total']), ('failures_total', s['failures_total']),
                   ('last_error', s['last_error'])]
        if s['last_error_age'] is not None:
            values.append(('last_error_age_s', '%.1f' % s['last_error_age']))
        status.values = [KeyValue(key=k, value=str(v)) for k, v in values]
        return status

    def _drop_oldest(self):
        _, outcome, _ = self._events.popleft()
        self._counts[outcome] -= 1


def _percentile(ordered, p):
    """
    Linear-interpolated percentile ``p`` (0..100) of a sorted, non-empty 1-D array.

    Numpy's default method, written out: ``np.percentile`` imports ``numpy.ma`` on its first
    call, which takes long enough inside a timer callback for a signal to land in it.
    """
    position = (ordered.size - 1) * p / 100.0
    lo = int(position)
    hi = min(lo + 1, ordered.size - 1)
    return float(ordered[lo] + (ordered[hi] - ordered[lo]) * (position - lo))
