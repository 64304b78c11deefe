"""
Every parameter of the robot model and the node, in one table, and its validation.

One set of dotted names serves all sides: ``config/ma1400.yaml`` holds them under
``ma1400_ik: ros__parameters:`` (nested; read by ``config.parameters_from_yaml``), the node
declares them as ROS parameters with descriptors generated from :data:`PARAMETERS`, and
``RobotModel.from_parameters`` takes them as a flat dict checked by
:func:`validate_parameters`. SI units: metres and radians.

The table is the only place a default, a length, a range, the allowed choices, whether a
parameter may change while the node runs, or its description is written down.
"""

from dataclasses import dataclass
import math
import reprlib
from typing import Optional, Tuple

from .robots import MA1400


#: A quaternion whose norm differs from 1 by more than this is refused (parameters, targets
#: and the command line alike).
QUATERNION_NORM_TOLERANCE = 1e-6

# Values quoted in error messages are shortened: a parameter file can hold anything.
_REPR = reprlib.Repr()
_REPR.maxstring = 64
_REPR.maxother = 64
_REPR.maxlist = 8


@dataclass(frozen=True)
class ParameterSpec:
    """
    One parameter: its default and the rules its values obey.

    :ivar name: dotted name (``solver.tolerance``).
    :ivar default: the default value; its type is the parameter's type (str, float, int,
        or a list of str or of float).
    :ivar description: one line for ``ros2 param describe``.
    :ivar length: the number of entries of an array parameter, None for a scalar.
    :ivar bounds: closed interval ``(lo, hi)`` of a number, or None.
    :ivar choices: the allowed values of a string, or None.
    :ivar live: True when the parameter may change while the node runs (else read-only).
    """

    name: str
    default: object
    description: str
    length: Optional[int] = None
    bounds: Optional[Tuple[float, float]] = None
    choices: Optional[Tuple[str, ...]] = None
    live: bool = False

    @property
    def kind(self):
        """Name the value type: 'string', 'double', 'integer', 'string_array' or 'double_array'."""
        if isinstance(self.default, list):
            return 'string_array' if isinstance(self.default[0], str) else 'double_array'
        if isinstance(self.default, str):
            return 'string'
        if isinstance(self.default, int):
            return 'integer'
        return 'double'


_SPECS = (
    ParameterSpec('base_frame', 'base_link',
                  'frame of the targets and of the DH base (header.frame_id must match or be '
                  'empty)'),
    # The robot: the real MA1400 by default (robots.MA1400, where each number's source is
    # cited).
    ParameterSpec('joint_names', list(MA1400['joint_names']),
                  'names of joints 1..6 in the JointState messages', length=6),
    ParameterSpec('dh.a', list(MA1400['dh.a']), 'DH link lengths a1..a6 (m)', length=6),
    ParameterSpec('dh.alpha', list(MA1400['dh.alpha']), 'DH twists alpha1..alpha6 (rad)',
                  length=6),
    ParameterSpec('dh.d', list(MA1400['dh.d']), 'DH offsets d1..d6 (m)', length=6),
    ParameterSpec('dh.theta_offset', list(MA1400['dh.theta_offset']),
                  'DH joint-angle offsets (rad)', length=6),
    ParameterSpec('joint_limits.lower', list(MA1400['joint_limits.lower']),
                  'lower joint limits (rad)', length=6),
    ParameterSpec('joint_limits.upper', list(MA1400['joint_limits.upper']),
                  'upper joint limits (rad)', length=6),
    ParameterSpec('joint_limits.velocity', list(MA1400['joint_limits.velocity']),
                  'joint speed limits of planned trajectories (rad/s, > 0)', length=6),
    ParameterSpec('joint_sign', list(MA1400['joint_sign']),
                  'DH angle = joint_sign * joint + joint_offset + theta_offset (+-1)', length=6),
    ParameterSpec('joint_offset', list(MA1400['joint_offset']),
                  'controller-to-DH joint offsets (rad)', length=6),
    ParameterSpec('tool.xyz', [0.0, 0.0, 0.0],
                  'tool point in the flange frame (m)', length=3, live=True),
    ParameterSpec('tool.quat_xyzw', [0.0, 0.0, 0.0, 1.0],
                  'tool orientation in the flange frame (x, y, z, w), unit length',
                  length=4, live=True),
    ParameterSpec('base.xyz', [0.0, 0.0, 0.0],
                  'DH base frame in base_frame (m)', length=3, live=True),
    ParameterSpec('base.quat_xyzw', [0.0, 0.0, 0.0, 1.0],
                  'DH base orientation in base_frame (x, y, z, w), unit length',
                  length=4, live=True),
    ParameterSpec('home', [0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
                  'cold-start reference configuration (rad)', length=6, live=True),
    ParameterSpec('solver.method', 'robust',
                  'robust (default, exact everywhere) or paper',
                  choices=('robust', 'paper'), live=True),
    # Below 1e-14 the FK of a metre-sized arm cannot be met in double precision.
    ParameterSpec('solver.tolerance', 1e-10,
                  'FK acceptance of every solution (m and rad)',
                  bounds=(1e-14, 1e-3), live=True),
    ParameterSpec('max_joint_step', 0.5,
                  'refuse a solution moving any joint further from the seed (rad); 0 = off',
                  bounds=(0.0, 2.0 * math.pi), live=True),
    ParameterSpec('seed_source', 'last_solution',
                  'last_solution (default) or joint_states',
                  choices=('last_solution', 'joint_states'), live=True),
    ParameterSpec('qos_depth', 50, 'queue depth of the topics', bounds=(1, 1000)),
)

#: Every parameter by name, in the order of the YAML file.
PARAMETERS = {spec.name: spec for spec in _SPECS}

#: Every parameter with its default (a fresh copy of the table's defaults).
DEFAULTS = {spec.name: list(spec.default) if isinstance(spec.default, list) else spec.default
            for spec in _SPECS}

#: The parameters that hold a unit quaternion.
QUATERNION_PARAMETERS = ('tool.quat_xyzw', 'base.quat_xyzw')


def validate_parameters(params):
    """
    Check a flat dict of parameters against :data:`PARAMETERS` and fill in defaults.

    :param params: dict of dotted names to values (lists, floats, ints, strings).
    :return: a new dict with every name of :data:`PARAMETERS`; numbers of a double or
        double-array parameter become float.
    :raises ValueError: naming the first wrong entry (unknown name, type, length, range,
        choice, a quaternion that is not unit length, lower limit above upper).
    """
    unknown = sorted(set(params) - set(PARAMETERS))
    if unknown:
        raise ValueError('unknown parameter %s (known: %s)'
                         % (_REPR.repr(unknown[0]), ', '.join(PARAMETERS)))
    out = {name: check_value(spec, params.get(name, spec.default))
           for name, spec in PARAMETERS.items()}
    for name in QUATERNION_PARAMETERS:
        norm = math.sqrt(sum(c * c for c in out[name]))
        if abs(norm - 1.0) > QUATERNION_NORM_TOLERANCE:
            raise ValueError('parameter %s must be a unit quaternion (x, y, z, w), got norm %.6g'
                             % (name, norm))
    for j, (lo, hi) in enumerate(zip(out['joint_limits.lower'], out['joint_limits.upper'])):
        if lo > hi:
            raise ValueError('joint limits of %s have lower %.6g > upper %.6g rad'
                             % (_REPR.repr(out['joint_names'][j]), lo, hi))
    for j, speed in enumerate(out['joint_limits.velocity']):
        if not speed > 0.0:
            raise ValueError('joint_limits.velocity of %s must be > 0 rad/s, got %.6g'
                             % (_REPR.repr(out['joint_names'][j]), speed))
    return out


def check_value(spec, value):
    """
    Check one value against its parameter's rules.

    :param spec: the :class:`ParameterSpec`.
    :param value: the candidate value.
    :return: the value, numbers as float for a double parameter, arrays as lists.
    :raises ValueError: naming the parameter and what is wrong with the value.
    """
    name, kind = spec.name, spec.kind
    if kind.endswith('_array'):
        strings = kind == 'string_array'
        if not isinstance(value, (list, tuple)) or len(value) != spec.length:
            raise ValueError('parameter %r must be a list of %d %s, got %s'
                             % (name, spec.length, 'strings' if strings else 'numbers',
                                _REPR.repr(value)))
        return [_element(name, v, strings) for v in value]
    if kind == 'string':
        if not isinstance(value, str):
            raise ValueError('parameter %r must be a string, got %s' % (name, _REPR.repr(value)))
        if spec.choices is not None and value not in spec.choices:
            raise ValueError('parameter %r must be one of %s, got %s'
                             % (name, ', '.join(spec.choices), _REPR.repr(value)))
        return value
    if kind == 'integer':
        if isinstance(value, bool) or not isinstance(value, int):
            raise ValueError('parameter %r must be an integer, got %s'
                             % (name, _REPR.repr(value)))
    elif isinstance(value, bool) or not isinstance(value, (int, float)) \
            or not math.isfinite(value):
        raise ValueError('parameter %r must be a finite number, got %s'
                         % (name, _REPR.repr(value)))
    else:
        value = float(value)
    if spec.bounds is not None and not spec.bounds[0] <= value <= spec.bounds[1]:
        raise ValueError('parameter %r must be in [%.6g, %.6g], got %s'
                         % (name, spec.bounds[0], spec.bounds[1], _REPR.repr(value)))
    return value


def _element(name, v, strings):
    if strings:
        if not isinstance(v, str) or not v:
            raise ValueError('parameter %r must hold non-empty strings, got %s'
                             % (name, _REPR.repr(v)))
        return v
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise ValueError('parameter %r must hold finite numbers, got %s' % (name, _REPR.repr(v)))
    return float(v)
