"""
The YAML parameter file of the node, read into the flat dict of dotted names.

``config/ma1400.yaml`` holds the parameters under ``ma1400_ik: ros__parameters:`` (nested).
What the names mean, their defaults and their rules live in :mod:`.parameters`; the names
``DEFAULTS`` and ``validate_parameters`` are re-exported here for existing importers.
"""

import yaml

from .parameters import DEFAULTS, validate_parameters  # noqa: F401 (re-exported)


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
