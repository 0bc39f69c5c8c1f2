"""MuJoCo's GL back end: EGL where libEGL exists, never forced where it does not (import would fail)."""
import ctypes.util

from lppa_jax import gl


def test_egl_only_where_libegl_exists_and_never_over_a_users_choice(monkeypatch):
    monkeypatch.delenv("MUJOCO_GL", raising=False)
    monkeypatch.setattr(ctypes.util, "find_library", lambda name: None)
    assert gl.prefer_egl() is None
    monkeypatch.setattr(ctypes.util, "find_library", lambda name: "libEGL.so.1" if name == "EGL" else None)
    assert gl.prefer_egl() == "egl"
    monkeypatch.setenv("MUJOCO_GL", "osmesa")
    assert gl.prefer_egl() == "osmesa"
