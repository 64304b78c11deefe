"""
The harness shared by the developer tools and the tests: the node under test and its seam.

``tools/`` is not installed (setup.py finds no package in it; colcon ignores it). The tools
run as ``python tools/<name>.py`` in a built, sourced workspace; the tests put this folder on
``sys.path`` (test/conftest.py). What a client of the node needs (pose messages, the
rate-paced streamer, the round-trip wait) is installed, in :mod:`ma1400_ik.client`.
"""

import os
import signal
import subprocess
import time

from ma1400_ik.client import default_config, find_executable, pose_msg, SOLVE_SERVICE
from ma1400_ik.client import Streamer
from ma1400_ik.demo import seam
import numpy as np


def seam_targets(model):
    """Return the demo's seam there and back, (2000, 4, 4), metres: a stream of any length."""
    Ts = seam(model, 500, 500)
    return np.concatenate([Ts, Ts[::-1]])


class NodeUnderTest:
    """A node in its own process (the installed ik_node by default) and a client in this one."""

    def __init__(self, config=None, start_node=True, client_name='stress_client',
                 command=None, service=True, env=None):
        """
        Start the node, then a client node in a private context; wait for the service.

        :param config: str or None: the parameter file (None: the package's ma1400.yaml).
        :param start_node: False to only make the client (another process runs the node).
        :param command: list of str or None: run this instead of the installed ik_node.
        :param service: False not to wait for ``solve_ik`` (a node that has none).
        :param env: dict or None: environment variables to add for the node's process.
        """
        import rclpy
        from ma1400_ik.node import make_executor
        from ma1400_ik_interfaces.srv import SolveIK
        self.proc = None
        if start_node:
            if command is None:
                command = [find_executable(), '--ros-args', '--params-file',
                           config or default_config()]
            self.proc = subprocess.Popen(command, stdout=subprocess.DEVNULL,
                                         stderr=subprocess.PIPE, text=True,
                                         env=dict(os.environ, **(env or {})))
        self.context = rclpy.context.Context()
        rclpy.init(context=self.context)
        self.client = rclpy.create_node(client_name, context=self.context)
        self.executor = make_executor(self.context)      # what the node spins
        self.executor.add_node(self.client)
        self.srv = self.client.create_client(SolveIK, SOLVE_SERVICE)
        self._params_client = None
        if service and not self.srv.wait_for_service(timeout_sec=30.0):
            raise RuntimeError('ik_node did not come up')

    def spin_once(self, timeout):
        """Spin the client once, waiting at most ``timeout`` s."""
        self.executor.spin_once(timeout_sec=timeout)

    def streamer(self, Ts, depth=50):
        """
        Make a :class:`ma1400_ik.client.Streamer` of the poses ``Ts`` on this client.

        It is connected (one target answered end to end) before it is returned.
        """
        s = Streamer(self.client, self.spin_once, [pose_msg(T) for T in Ts], depth)
        if not s.connect():
            raise RuntimeError('no target was answered within 10 s')
        return s

    def call(self, request, timeout=10.0):
        """One service call; returns (response or None, seconds)."""
        t = time.perf_counter()
        future = self.srv.call_async(request)
        end = time.monotonic() + timeout
        while not future.done() and time.monotonic() < end:
            self.executor.spin_once(timeout_sec=0.05)
        return (future.result() if future.done() else None), time.perf_counter() - t

    def alive(self):
        return self.proc is not None and self.proc.poll() is None

    def rss_mb(self):
        """Resident memory of the node process (MB), from /proc."""
        with open('/proc/%d/status' % self.proc.pid) as f:
            for line in f:
                if line.startswith('VmRSS:'):
                    return int(line.split()[1]) / 1024.0
        return float('nan')

    def set_parameters(self, params):
        from rcl_interfaces.srv import SetParameters
        from rclpy.parameter import Parameter
        if self._params_client is None:
            self._params_client = self.client.create_client(
                SetParameters, '/ma1400_ik/set_parameters')
            self._params_client.wait_for_service(timeout_sec=10.0)
        request = SetParameters.Request(
            parameters=[Parameter(k, value=v).to_parameter_msg() for k, v in params.items()])
        future = self._params_client.call_async(request)
        end = time.monotonic() + 10.0
        while not future.done() and time.monotonic() < end:
            self.executor.spin_once(timeout_sec=0.05)
        return future.result()

    def stop(self, sig=signal.SIGINT):
        """Stop the node with ``sig``; returns (exit code, stderr)."""
        import rclpy
        self.executor.shutdown()
        self.client.destroy_node()
        rclpy.try_shutdown(context=self.context)
        if self.proc is None:
            return 0, ''
        if self.alive():
            self.proc.send_signal(sig)
        try:
            _, err = self.proc.communicate(timeout=15)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            _, err = self.proc.communicate()
            return 'killed', err
        return self.proc.returncode, err
