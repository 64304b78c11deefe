#!/usr/bin/env bash
# The project's two commands (and two helpers). Each sets everything up first:
# a project-local .venv from the pinned wheels and a colcon build of both packages
# (idempotent; seconds when already done).
#
#   ./run.sh demo    set up, then stream a weld seam through the running node and report
#   ./run.sh test    set up, then run the whole test suite (what CI runs)
#   ./run.sh bench   set up, then print the solver and node benchmarks
#   ./run.sh stress  set up, then the long reliability runs (fuzz, flood, 10-minute soak)
# bench and stress run the developer tools of tools/ (not installed); for a shorter run, call
# one directly in the set-up shell, e.g. python tools/stress.py soak --seconds 30.
#   ./run.sh setup   set up only
set -eo pipefail
cd "$(dirname "$0")"

setup() {
    if [ ! -x .venv/bin/python ]; then
        python3 -m venv .venv
    fi
    local want
    want=$(cat requirements.txt requirements-lock.txt | sha256sum | cut -d' ' -f1)
    if [ "$(cat .venv/.requirements.sha 2>/dev/null)" != "$want" ]; then
        echo "[setup] installing the pinned wheels into .venv (about a minute the first time)"
        .venv/bin/pip install -q --disable-pip-version-check -r requirements.txt \
            -c requirements-lock.txt
        echo "$want" > .venv/.requirements.sha
    fi
    # shellcheck disable=SC1091
    . .venv/bin/activate
    export AMENT_PREFIX_PATH="$VIRTUAL_ENV" CMAKE_PREFIX_PATH="$VIRTUAL_ENV"
    echo "[setup] colcon build (ma1400_ik_interfaces, ma1400_ik)"
    if ! colcon build --event-handlers console_cohesion- console_stderr- status- \
            > log/colcon_build_output.txt 2>&1 < /dev/null; then
        cat log/colcon_build_output.txt
        echo "[setup] colcon build failed" >&2
        exit 1
    fi
    # Byte-compile the installed packages: with PYTHONDONTWRITEBYTECODE set (as on this
    # project's machines) neither the install nor an import writes .pyc files, and the
    # node would compile its Python source at every start (about 0.2 s).
    if ! python -m compileall -q install; then
        echo '[setup] byte-compiling install/ failed' >&2
        exit 1
    fi
    # shellcheck disable=SC1091
    . install/setup.bash
    # ROS writes a log file per process: keep them inside the project.
    export ROS_HOME="${ROS_HOME:-$PWD/.ros_home}"
    export ROS_AUTOMATIC_DISCOVERY_RANGE="${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}"
    # Compile the numba kernels now (cached on disk), not on the first solve: the source
    # tree's copy (tests, tools) and the installed one (the node), which cache apart.
    python -m ma1400_ik.kinematics --compile
    (cd / && python -m ma1400_ik.kinematics --compile)
}

mkdir -p log
case "${1:-}" in
    setup) setup ;;
    demo) setup; shift; exec python -m ma1400_ik.demo "$@" ;;
    test) setup; shift; exec python -m pytest -q test "$@" ;;
    bench)
        setup
        if [ "$(cat .venv/.bench.sha 2>/dev/null)" != "$(sha256sum < requirements-bench.txt)" ]; then
            .venv/bin/pip install -q --disable-pip-version-check -r requirements-bench.txt \
                && sha256sum < requirements-bench.txt > .venv/.bench.sha \
                || echo "[bench] peers not installed: comparing without them"
        fi
        python tools/bench.py
        exec python tools/bench_node.py ;;
    stress)
        setup
        python tools/stress.py fuzz --count 10000
        python tools/stress.py flood --rate 2000 --seconds 30
        exec python tools/stress.py soak --seconds 600 ;;
    *) echo "usage: ./run.sh demo | test | bench | stress | setup" >&2; exit 2 ;;
esac
