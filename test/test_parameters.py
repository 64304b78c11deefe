"""
One parameter schema: the node's descriptors and the core's validation both come from it.

Each rule of the table (range, choices, live flag) is checked on both sides for every
parameter, so the node and ``validate_parameters`` cannot disagree.
"""

import os

from ma1400_ik.kinematics import RobotModel
from ma1400_ik.kinematics.config import parameters_from_yaml
from ma1400_ik.kinematics.model import DEFAULT_TOLERANCE
from ma1400_ik.kinematics.parameters import DEFAULTS, PARAMETERS, validate_parameters
from ma1400_ik.node import ConfigurationError, IKNode, LIVE_PARAMETERS
import pytest
from rcl_interfaces.msg import ParameterType
import rclpy
from rclpy.parameter import Parameter

CONFIG = os.path.join(os.path.dirname(os.path.abspath(__file__)), '..', 'config',
                      'ma1400.yaml')
TYPES = {'string': ParameterType.PARAMETER_STRING, 'double': ParameterType.PARAMETER_DOUBLE,
         'integer': ParameterType.PARAMETER_INTEGER,
         'string_array': ParameterType.PARAMETER_STRING_ARRAY,
         'double_array': ParameterType.PARAMETER_DOUBLE_ARRAY}
BOUNDED = [name for name, spec in PARAMETERS.items() if spec.bounds is not None]
WITH_CHOICES = [name for name, spec in PARAMETERS.items() if spec.choices is not None]


@pytest.fixture
def context():
    context = rclpy.context.Context()
    rclpy.init(context=context)
    yield context
    rclpy.shutdown(context=context)


@pytest.fixture
def node(context):
    node = IKNode(context=context)
    yield node
    node.destroy_node()


def outside(spec):
    """Return a value just below and one just above the range of a bounded parameter."""
    lo, hi = spec.bounds
    if spec.kind == 'integer':
        return [lo - 1, hi + 1]
    # Relative steps far beyond rclpy's own 1e-9 slack at a bound, but close enough that a
    # check with another bound (0 instead of 1e-14, say) would take them.
    return [lo * (1.0 - 1e-6) if lo > 0.0 else lo - 1e-6,
            hi * (1.0 + 1e-6) if hi > 0.0 else hi + 1e-6]


def node_accepts(context, node, name, value):
    """Whether the node takes ``value``: live, as a change; read-only, at construction."""
    if PARAMETERS[name].live:
        ok = node.set_parameters([Parameter(name, value=value)])[0].successful
        node.set_parameters([Parameter(name, value=DEFAULTS[name])])
        return ok
    try:
        other = IKNode(context=context, parameter_overrides=[Parameter(name, value=value)])
    except ConfigurationError:
        return False
    other.destroy_node()
    return True


def test_the_node_describes_every_parameter_as_the_table_does(node):
    for name, spec in PARAMETERS.items():
        d = node.describe_parameter(name)
        assert d.description == spec.description, name
        assert d.read_only == (not spec.live), name
        assert d.type == TYPES[spec.kind], name
        if spec.bounds is None:
            assert not d.floating_point_range and not d.integer_range, name
        else:
            r = d.integer_range if spec.kind == 'integer' else d.floating_point_range
            assert len(r) == 1 and (r[0].from_value, r[0].to_value) == spec.bounds, name
        for choice in spec.choices or ():
            assert choice in d.additional_constraints, name
        if spec.length is not None:
            assert str(spec.length) in d.additional_constraints, name
    assert set(LIVE_PARAMETERS) == {n for n, s in PARAMETERS.items() if s.live}


@pytest.mark.parametrize('name', BOUNDED)
def test_validation_and_node_agree_on_every_range(context, node, name):
    spec = PARAMETERS[name]
    for value in spec.bounds:
        assert validate_parameters({name: value})[name] == value
        assert node_accepts(context, node, name, value), (name, value)
    for value in outside(spec):
        with pytest.raises(ValueError, match=name):
            validate_parameters({name: value})
        assert not node_accepts(context, node, name, value), (name, value)


@pytest.mark.parametrize('name', WITH_CHOICES)
def test_validation_and_node_agree_on_every_choice(context, node, name):
    for value in PARAMETERS[name].choices:
        assert validate_parameters({name: value})[name] == value
        assert node_accepts(context, node, name, value), (name, value)
    with pytest.raises(ValueError, match=name):
        validate_parameters({name: 'bogus'})
    assert not node_accepts(context, node, name, 'bogus')


def test_only_live_parameters_change_while_running(node):
    for name, spec in PARAMETERS.items():
        result = node.set_parameters([Parameter(name, value=DEFAULTS[name])])[0]
        assert result.successful == spec.live, (name, result.reason)


def test_defaults_are_the_table_and_valid():
    assert list(DEFAULTS) == list(PARAMETERS)
    for name, spec in PARAMETERS.items():
        assert DEFAULTS[name] == spec.default, name
        if isinstance(spec.default, list):      # a copy: editing DEFAULTS leaves the table
            assert DEFAULTS[name] is not spec.default, name
    assert validate_parameters({}) == DEFAULTS
    assert DEFAULT_TOLERANCE == PARAMETERS['solver.tolerance'].default


def test_the_shipped_file_sets_exactly_the_table_parameters():
    assert set(parameters_from_yaml(CONFIG)) == set(PARAMETERS)


def test_the_model_takes_the_tolerance_range_of_the_table():
    m = RobotModel.ma1400()
    lo, hi = PARAMETERS['solver.tolerance'].bounds
    for tol in (lo, hi):
        assert RobotModel(m.dh, m.joint_names, m.qlim, tolerance=tol).tolerance == tol
    for tol in outside(PARAMETERS['solver.tolerance']) + [0.0]:
        with pytest.raises(ValueError, match='solver.tolerance'):
            RobotModel(m.dh, m.joint_names, m.qlim, tolerance=tol)


def test_array_lengths_are_checked():
    for name, spec in PARAMETERS.items():
        if spec.length is not None:
            with pytest.raises(ValueError, match=name):
                validate_parameters({name: list(spec.default) + list(spec.default[:1])})
