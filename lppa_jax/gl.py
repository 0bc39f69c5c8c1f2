"""The GL back end of MuJoCo's offscreen renderer (Fig. 8.6, the preliminary study's postures).

It must be chosen before ``mujoco`` is first imported.  EGL renders headless, but where the machine has no
libEGL (e.g. a GPU image without GL libraries) ``MUJOCO_GL=egl`` makes ``import mujoco`` itself fail — the
physics too, not only the figures — so EGL is chosen only where libEGL can be found.
"""
from __future__ import annotations

import ctypes.util
import os


def prefer_egl() -> str | None:
    """Set ``MUJOCO_GL=egl`` unless the user chose a back end or no libEGL exists; the value in force."""
    if "MUJOCO_GL" not in os.environ and ctypes.util.find_library("EGL"):
        os.environ["MUJOCO_GL"] = "egl"
    return os.environ.get("MUJOCO_GL")
