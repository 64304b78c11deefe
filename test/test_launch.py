"""
The launch file: it compiles, starts the installed ik_node with a params file from config/.

There is no ``launch`` package here, so the file is read as Python source (ast), not run.
"""

import ast
import os

from ament_flake8.main import main_with_errors
from ament_index_python.packages import get_package_share_directory
from ament_pep257.main import main as pep257_main

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), '..')
LAUNCH = os.path.join(ROOT, 'launch', 'ik_node.launch.py')


def parse(path):
    with open(path, encoding='utf-8') as f:
        source = f.read()
    compile(source, path, 'exec')
    return ast.parse(source, path)


def node_actions(tree):
    """Return the keyword arguments of every ``Node(...)`` call, as {name: ast node}."""
    calls = [n for n in ast.walk(tree) if isinstance(n, ast.Call)
             and getattr(n.func, 'id', getattr(n.func, 'attr', None)) == 'Node']
    return [{k.arg: k.value for k in call.keywords} for call in calls]


def strings(tree):
    return [n.value for n in ast.walk(tree) if isinstance(n, ast.Constant)
            and isinstance(n.value, str)]


def console_scripts():
    """Map each executable name to its entry point, from setup.py's console_scripts."""
    tree = parse(os.path.join(ROOT, 'setup.py'))
    scripts = {}
    for s in strings(tree):
        if '=' in s and ':' in s:
            name, target = (part.strip() for part in s.split('=', 1))
            scripts[name] = target
    return scripts


def test_the_launch_file_starts_ik_node_of_this_package():
    tree = parse(LAUNCH)
    functions = [n.name for n in ast.walk(tree) if isinstance(n, ast.FunctionDef)]
    assert 'generate_launch_description' in functions
    nodes = node_actions(tree)
    assert len(nodes) == 1
    kw = nodes[0]
    assert kw['package'].value == 'ma1400_ik'
    assert kw['executable'].value == 'ik_node'
    assert kw['name'].value == 'ma1400_ik'             # the section name of the params file
    assert console_scripts()['ik_node'] == 'ma1400_ik.node:main'
    assert 'parameters' in kw


def test_the_default_params_file_exists_in_config():
    names = [s for s in strings(parse(LAUNCH)) if s.endswith('.yaml')]
    assert names
    for name in names:
        assert os.path.isfile(os.path.join(ROOT, 'config', name)), name
    assert 'config' in strings(parse(LAUNCH))


def test_the_launch_file_is_installed():
    share = get_package_share_directory('ma1400_ik')
    assert os.path.isfile(os.path.join(share, 'launch', 'ik_node.launch.py'))
    for name in [s for s in strings(parse(LAUNCH)) if s.endswith('.yaml')]:
        assert os.path.isfile(os.path.join(share, 'config', name)), name


def test_the_launch_file_passes_the_linters():
    rc, errors = main_with_errors(argv=[LAUNCH])
    assert rc == 0, '\n'.join(errors)
    assert pep257_main(argv=[LAUNCH]) == 0
