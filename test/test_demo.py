"""The main job, ``./run.sh demo``, end to end on the built-in MA1400 config (shortened)."""

import os
import subprocess
import sys

import pytest


@pytest.mark.slow
def test_demo_streams_the_seam_and_plans_the_torch_turn():
    env = dict(os.environ)
    out = subprocess.run([sys.executable, '-m', 'ma1400_ik.demo', '--seconds', '0.8'],
                         capture_output=True, text=True, timeout=240, env=env)
    assert out.returncode == 0, out.stdout + out.stderr
    assert 'Traceback' not in out.stderr, out.stderr
    lines = out.stdout.splitlines()
    sent = [ln for ln in lines if 'targets sent' in ln]
    assert sent, out.stdout
    numbers = [int(w.strip(',')) for w in sent[0].split() if w.strip(',').isdigit()]
    assert len(numbers) == 2 and numbers[0] == numbers[1] > 0, sent[0]     # all solved
    plan = [ln for ln in lines if 'plan_path service: fraction' in ln]
    assert plan and 'fraction 1.000' in plan[0], out.stdout
    assert 'exit code 0' in out.stdout
