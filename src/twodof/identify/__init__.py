"""From a logged run to an identified robot: ``twodof identify`` (issue 20).

run → log → identify → design → verify. The modules, one per concept:

- :mod:`.regressor`   τ = Y(q, q', q'') θ for planar2, scara4 and arms from a URDF
- :mod:`.base`        base parameters by QR with column pivoting (Gautier 1990)
"""

from .regressor import IdentifyError, Regressor, regressor

__all__ = ["IdentifyError", "Regressor", "regressor"]
