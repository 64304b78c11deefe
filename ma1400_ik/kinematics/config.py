"""
The robot/solver parameters: names, defaults, validation and the YAML parameter file.

One set of dotted names serves both sides: ``config/ma1400.yaml`` holds them under
``ma1400_ik: ros__parameters:`` (nested), the node declares them as ROS parameters, and
``RobotModel.from_parameters`` takes them as a flat dict. SI units: metres and radians.
"""

import math

import yaml

_D2R = math.pi / 180.0

#: Every parameter with its default: the MA1400 (paper's Table I in metres; limits from
#: public MA1400 models). The order here is the order of the YAML file.
DEFAULTS = {
    'base_frame': 'base_link',
    'joint_names': ['joint_1_s', 'joint_2_l', 'joint_3_u', 'joint_4_r', 'joint_5_b',
                    'joint_6_t'],
    'dh.a': [0.150, 0.760, 0.220, 0.0, 0.045, 0.0],
    'dh.alpha': [-90 * _D2R, 0.0, -90 * _D2R, 90 * _D2R, -90 * _D2R, 0.0],
    'dh.d': [0.555, 0.0, 0.0, 0.870, 0.0, 0.185],
    'dh.theta_offset': [0.0, -90 * _D2R, 0.0, 0.0, 0.0, 0.0],
    'joint_limits.lower': [-170 * _D2R, -90 * _D2R, -175 * _D2R, -150 * _D2R, -45 * _D2R,
                           -200 * _D2R],
    'joint_limits.upper': [170 * _D2R, 155 * _D2R, 190 * _D2R, 150 * _D2R, 180 * _D2R,
                           200 * _D2R],
    # Largest joint speeds (rad/s) for planned trajectories. S 220, L 200, U 220, R 185,
    # B 164, T 610 deg/s, from the MA1400 URDF of github.com/kleinma/ma1400_sim
    # (urdf/ma1400/ma1400.urdf.xacro, <limit velocity>). TODO: check against Yaskawa's MA1400
    # datasheet, which we could not find; lower R and B than other MA-series sheets suggest.
    'joint_limits.velocity': [220 * _D2R, 200 * _D2R, 220 * _D2R, 185 * _D2R, 164 * _D2R,
                              610 * _D2R],
    'joint_sign': [1.0, 1.0, 1.0, 1.0, 1.0, 1.0],
    'joint_offset': [0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    'tool.xyz': [0.0, 0.0, 0.0],
    'tool.quat_xyzw': [0.0, 0.0, 0.0, 1.0],
    'base.xyz': [0.0, 0.0, 0.0],
    'base.quat_xyzw': [0.0, 0.0, 0.0, 1.0],
    'home': [0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    'solver.method': 'robust',
    'solver.tolerance': 1e-10,
    'max_joint_step': 0.5,
    'seed_source': 'last_solution',
    'qos_depth': 50,
}

#: Length of each array parameter.
_LENGTHS = {'joint_names': 6, 'dh.a': 6, 'dh.alpha': 6, 'dh.d': 6, 'dh.theta_offset': 6,
            'joint_limits.lower': 6, 'joint_limits.upper': 6, 'joint_limits.velocity': 6,
            'joint_sign': 6,
            'joint_offset': 6, 'tool.xyz': 3, 'tool.quat_xyzw': 4, 'base.xyz': 3,
            'base.quat_xyzw': 4, 'home': 6}
_CHOICES = {'solver.method': ('robust', 'paper'),
            'seed_source': ('last_solution', 'joint_states')}


def validate_parameters(params):
    """
    Check a flat dict of parameters and fill in defaults.

    :param params: dict of dotted names to values (lists, floats, ints, strings).
    :return: a new dict with every name of :data:`DEFAULTS`.
    :raises ValueError: naming the first wrong entry (unknown name, type, length, range).
    """
    unknown = sorted(set(params) - set(DEFAULTS))
    if unknown:
        raise ValueError('unknown parameter %r (known: %s)' % (unknown[0], ', '.join(DEFAULTS)))
    out = {}
    for name, default in DEFAULTS.items():
        value = params.get(name, default)
        if isinstance(default, list):
            value = _array(name, value, str if name == 'joint_names' else float)
        elif isinstance(default, str):
            if not isinstance(value, str):
                raise ValueError('parameter %r must be a string, got %r' % (name, value))
            if name in _CHOICES and value not in _CHOICES[name]:
                raise ValueError('parameter %r must be one of %s, got %r'
                                 % (name, ', '.join(_CHOICES[name]), value))
        elif isinstance(default, bool) or isinstance(default, int):
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ValueError('parameter %r must be a positive integer, got %r'
                                 % (name, value))
        else:
            if isinstance(value, bool) or not isinstance(value, (int, float)) \
                    or not math.isfinite(value):
                raise ValueError('parameter %r must be a finite number, got %r' % (name, value))
            value = float(value)
        out[name] = value
    if not 0.0 < out['solver.tolerance'] <= 1e-3:
        raise ValueError('parameter solver.tolerance must be in (0, 1e-3], got %r'
                         % out['solver.tolerance'])
    if out['max_joint_step'] < 0.0:
        raise ValueError('parameter max_joint_step must be >= 0 (0 = no limit), got %r'
                         % out['max_joint_step'])
    if not all(v > 0.0 for v in out['joint_limits.velocity']):
        raise ValueError('parameter joint_limits.velocity must hold speeds > 0 (rad/s), got %r'
                         % out['joint_limits.velocity'])
    for name in ('tool.quat_xyzw', 'base.quat_xyzw'):
        norm = math.sqrt(sum(c * c for c in out[name]))
        if abs(norm - 1.0) > 1e-6:
            raise ValueError('parameter %s must be a unit quaternion (x, y, z, w), got norm %.6g'
                             % (name, norm))
    for j, (lo, hi) in enumerate(zip(out['joint_limits.lower'], out['joint_limits.upper'])):
        if lo > hi:
            raise ValueError('joint limits of %s have lower %.6g > upper %.6g rad'
                             % (out['joint_names'][j], lo, hi))
    return out


def parameters_from_yaml(path, node_name='ma1400_ik'):
    """
    Read a ROS 2 parameter file and return its parameters as a flat dict of dotted names.

    Accepts ``<node_name>:`` or ``/**:`` at the top, each with ``ros__parameters:``.

    :raises ValueError: when the file cannot be read or does not have that shape.
    """
    try:
        with open(path, 'r', encoding='utf-8') as f:
            doc = yaml.safe_load(f)
    except OSError as e:
        raise ValueError('cannot read parameter file %s: %s' % (path, e.strerror)) from None
    except yaml.YAMLError as e:
        raise ValueError('parameter file %s is not valid YAML: %s'
                         % (path, str(e).splitlines()[0])) from None
    if not isinstance(doc, dict):
        raise ValueError('parameter file %s must map a node name to ros__parameters' % path)
    section = None
    for key in (node_name, '/' + node_name, '/**'):
        if isinstance(doc.get(key), dict) and 'ros__parameters' in doc[key]:
            section = doc[key]['ros__parameters']
            break
    if not isinstance(section, dict):
        raise ValueError('parameter file %s has no "%s: ros__parameters:" section'
                         % (path, node_name))
    flat = {}
    _flatten(section, '', flat)
    return flat


def _flatten(tree, prefix, out):
    for key, value in tree.items():
        name = prefix + str(key)
        if isinstance(value, dict):
            _flatten(value, name + '.', out)
        else:
            out[name] = value


def _array(name, value, kind):
    want = _LENGTHS[name]
    if not isinstance(value, (list, tuple)) or len(value) != want:
        raise ValueError('parameter %r must be a list of %d %s, got %r'
                         % (name, want, 'strings' if kind is str else 'numbers', value))
    out = []
    for v in value:
        if kind is str:
            if not isinstance(v, str) or not v:
                raise ValueError('parameter %r must hold non-empty strings, got %r' % (name, v))
            out.append(v)
        else:
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise ValueError('parameter %r must hold finite numbers, got %r' % (name, v))
            out.append(float(v))
    return out
