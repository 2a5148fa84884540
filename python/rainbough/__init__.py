"""rainbough: rain on tree branches, from Python.

Scenes (:class:`Scene`), worlds stepped frame by frame with numpy views of
their state (:class:`World`), and the command line's run (:func:`run`).
The same scene and seed give the same bits as ``rainbough run``. See
``python/README.md`` in the repository for the API.
"""

from ._rainbough import (
    Scene,
    SceneField,
    SimulationError,
    World,
    __version__,
    builtins,
    run,
)

__all__ = [
    "Scene",
    "SceneField",
    "SimulationError",
    "World",
    "__version__",
    "builtins",
    "run",
]
