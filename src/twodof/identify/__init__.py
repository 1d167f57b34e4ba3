"""From a logged run to an identified robot: ``twodof identify`` (and ``twodof excite``).

run → log → identify → design → verify. One module per concept:

- :mod:`.excitation`  Fourier-series excitation, condition number minimized (Swevers 1997)
- :mod:`.regressor`   τ = Y(q, q', q'') θ for planar2, scara4 and arms from a URDF
- :mod:`.base`        base parameters by QR with column pivoting (Gautier 1990)
- :mod:`.logs`        reading twodof's logs and a user's CSV, checked
- :mod:`.estimate`    filtering, differentiation, parallel decimation, weighted least
                      squares, the sandwich covariance
- :mod:`.consistent`  the physically consistent robot nearest to the estimate
- :mod:`.validate`    torque prediction and the identified robot simulated beside a log
- :mod:`.pipeline`    :func:`identify`, all of it in order
- :mod:`.output`      robot files, the URDF copy, the scenario and the sweep file
- :mod:`.page`        the HTML page

identify sits beside robot_design: it reads logs and robots and writes robots; it calls
the engine only to validate (:func:`.validate.simulated_beside`).
"""

from .pipeline import Identification, identify
from .regressor import IdentifyError, Regressor, regressor

__all__ = ["IdentifyError", "Regressor", "regressor", "Identification", "identify"]
