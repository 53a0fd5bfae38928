"""mtlc from Python: compile MTL missions, check traces held in numpy arrays or pandas
DataFrames, monitor a live stream, emit and solve the planning problem.

>>> import mtlc, numpy as np
>>> m = mtlc.compile("signal x;\\nspec s = G[0, 2] (x > 0);")
>>> r = m.check("s", {"x": np.array([1.0, 2.0, 3.0, -1.0])})
>>> r["verdict"], r["verdicts"].tolist()
('satisfied', [1, -1, -1, -1])

Every diagnostic is raised as :class:`MtlcError` (``code``, ``message``, ``help``, ``labels``
as byte spans into the mission text, and the rendered text as ``str(error)``). Verdict arrays
hold int8 codes: 1 satisfied, 0 undetermined, -1 violated (see :data:`VERDICTS`).
"""

from ._mtlc import Mission, Monitor, MtlcError, compile, verdict_names

VERDICTS = verdict_names()
"""The names of the verdict codes: ``{1: 'satisfied', 0: 'undetermined', -1: 'violated'}``."""

__all__ = ["Mission", "Monitor", "MtlcError", "VERDICTS", "compile"]
