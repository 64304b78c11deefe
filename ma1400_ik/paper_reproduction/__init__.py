"""
The paper's experiments recomputed with this package (``ma1400-ik report``, ``figures``).

``reproduce`` computes the cases, sweeps and claims of docs/reproduction.md; ``figures``
draws them (matplotlib, an optional extra).
"""
