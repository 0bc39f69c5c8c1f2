"""Capsule–cylinder contacts for MJX's JAX backend, computed from the exact geometry.

MJX's JAX backend finds capsule–cylinder contacts by ten steps of gradient descent on a signed-distance
objective from two fixed starting points (``mjx._src.collision_sdf.capsule_cylinder``).  On the states of
the reference world's grasps it missed most of the contacts the C engine finds (the palm and most
phalanges against the held object) and under-reported the rest by about half their depth (measured on
C-engine states: docs/DESIGN.md, "Engines"), so the two engines' grasps parted from the first touch.
Every robot–object pair of the scene is capsule–cylinder, so this function replaces that entry of
MJX's collision table (``use_exact_capsule_cylinder``).

Geometry, in the cylinder's frame: the cylinder's signed distance is convex, so along the capsule's
segment it is a convex function of the segment parameter and a golden-section search finds its minimum
(the deepest point).  That gives one contact, with the cylinder's outward normal there — on the side,
the rim or the flat cap.  When the deepest point lies on a flat cap (a finger lying across the top of the
object), the contact is a line rather than a point; as the C engine does, it is then given as two contacts,
at the two ends of the part of the segment that lies over the cap's disk, each at its own depth below
the cap's plane (one of them the deepest point); the other end counts only where it penetrates.
"""
from __future__ import annotations

import jax
import jax.numpy as jnp

GOLDEN_ITERATIONS = 40          # 0.618^40 ≈ 4e-9 of the segment length
RIM_TOLERANCE = 1e-5            # m
_INVPHI = 0.6180339887498949


def _cylinder_sdf(p, radius, half_height):
    r = jnp.sqrt(p[0] * p[0] + p[1] * p[1])
    dr, dz = r - radius, jnp.abs(p[2]) - half_height
    outside = jnp.sqrt(jnp.maximum(dr, 0.0) ** 2 + jnp.maximum(dz, 0.0) ** 2)
    return outside + jnp.minimum(jnp.maximum(dr, dz), 0.0)


def _cylinder_normal(p, radius, half_height):
    """Outward normal of the cylinder's surface nearest to ``p`` (side, rim or cap), and whether it is a cap."""
    r = jnp.sqrt(p[0] * p[0] + p[1] * p[1])
    dr, dz = r - radius, jnp.abs(p[2]) - half_height
    sz = jnp.where(p[2] >= 0, 1.0, -1.0).astype(p.dtype)
    safe_r = jnp.where(r > 1e-12, r, 1.0)
    radial = jnp.where(r > 1e-12, jnp.stack([p[0] / safe_r, p[1] / safe_r, 0.0 * r]),
                       jnp.asarray([1.0, 0.0, 0.0], p.dtype))
    axial = jnp.stack([0.0 * r, 0.0 * r, sz])
    rim_vec = jnp.maximum(dr, 0.0) * radial + jnp.maximum(dz, 0.0) * axial
    rim_len = jnp.sqrt(jnp.sum(rim_vec * rim_vec))
    # A point over the cap's disk up to RIM_TOLERANCE counts as over the cap (a search converging on
    # a flat cap's edge lands there in float32).
    rim = (dr > RIM_TOLERANCE) & (dz > 0)
    cap = ~rim & (dz >= dr)
    n = jnp.where(rim, rim_vec / jnp.where(rim, rim_len, 1.0), jnp.where(cap, axial, radial))
    return n, cap, sz


def _frame(n):
    """A contact frame whose first row is ``n`` (as MuJoCo's: normal, then two tangents)."""
    a = jnp.where(jnp.abs(n[0]) < 0.5, jnp.asarray([1.0, 0.0, 0.0], n.dtype), jnp.asarray([0.0, 1.0, 0.0], n.dtype))
    t1 = jnp.cross(n, a)
    t1 = t1 / jnp.sqrt(jnp.sum(t1 * t1))
    return jnp.stack([n, t1, jnp.cross(n, t1)])


def capsule_cylinder_local(a, b, cap_radius, radius, half_height):
    """Contacts of the capsule (segment a–b, radius ``cap_radius``) with a cylinder at the origin, axis z.

    Returns dist (2,), pos (2, 3), normal (2, 3) in the cylinder frame; the normal points from the
    capsule into the cylinder (MuJoCo's geom1 → geom2 for the pair (capsule, cylinder)); an unused
    second contact has a large positive distance."""
    d = b - a

    def f(t):
        return _cylinder_sdf(a + t * d, radius, half_height)

    def golden(_, lohi):
        lo, hi = lohi
        x1, x2 = hi - _INVPHI * (hi - lo), lo + _INVPHI * (hi - lo)
        left = f(x1) <= f(x2)
        return jnp.where(left, lo, x1), jnp.where(left, x2, hi)

    zero = jnp.zeros((), a.dtype)
    lo, hi = jax.lax.fori_loop(0, GOLDEN_ITERATIONS, golden, (zero, zero + 1.0))
    t = 0.5 * (lo + hi)
    ends = jnp.stack([zero, zero + 1.0, t])            # the minimum may sit at an end of the segment
    vals = jax.vmap(f)(ends)
    t = ends[jnp.argmin(vals)]
    p = a + t * d
    s = f(t)
    n_out, on_cap, sz = _cylinder_normal(p, radius, half_height)

    # Over a flat cap: both ends of the part of the segment above the cap's disk, at plane depth.
    qa = d[0] * d[0] + d[1] * d[1]
    qb = 2.0 * (a[0] * d[0] + a[1] * d[1])
    qc = a[0] * a[0] + a[1] * a[1] - radius * radius
    disc = jnp.maximum(qb * qb - 4.0 * qa * qc, 0.0)
    flat = qa < 1e-12
    safe_qa = jnp.where(flat, 1.0, qa)
    t0 = jnp.where(flat, zero, jnp.clip((-qb - jnp.sqrt(disc)) / (2.0 * safe_qa), 0.0, 1.0))
    t1 = jnp.where(flat, zero + 1.0, jnp.clip((-qb + jnp.sqrt(disc)) / (2.0 * safe_qa), 0.0, 1.0))
    cap_t = jnp.stack([t0, t1])
    cap_p = a[None, :] + cap_t[:, None] * d[None, :]
    cap_s = sz * cap_p[:, 2] - half_height                           # height above the cap's plane
    axial = jnp.stack([zero, zero, sz])
    distinct = jnp.abs(t1 - t0) * jnp.sqrt(jnp.sum(d * d)) > 1e-6

    s_pair = jnp.where(on_cap, cap_s, jnp.stack([s, zero + 1.0]))
    p_pair = jnp.where(on_cap, cap_p, jnp.stack([p, p]))
    n_pair = jnp.where(on_cap, jnp.stack([axial, axial]), jnp.stack([n_out, n_out]))
    dist = s_pair - cap_radius
    # One contact where the cap part is a single point; the unused slot is far from contact.
    unused = jnp.stack([jnp.zeros((), bool), ~on_cap | ~distinct])
    dist = jnp.where(unused, 1.0, dist)
    pos = p_pair - n_pair * (0.5 * (cap_radius + s_pair))[:, None]
    return dist, pos, -n_pair


def capsule_cylinder(capsule, cylinder):
    """MJX collider body: GeomInfo of a capsule and a cylinder → (dist (2,), pos (2, 3), frame (2, 3, 3))."""
    axis = capsule.mat[:, 2] * capsule.size[1]
    rot, origin = cylinder.mat, cylinder.pos
    a = rot.T @ (capsule.pos - axis - origin)
    b = rot.T @ (capsule.pos + axis - origin)
    dist, pos, normal = capsule_cylinder_local(a, b, capsule.size[0], cylinder.size[0], cylinder.size[1])
    pos = pos @ rot.T + origin
    normal = normal @ rot.T
    return dist, pos, jax.vmap(_frame)(normal)


def use_exact_capsule_cylinder() -> None:
    """Put ``capsule_cylinder`` into MJX's (JAX backend) collision table, before any model is put.

    MJX offers no per-model hook for a collision function, so the module-level table is edited; the
    entry replaced is checked to be MJX's own SDF collider, so that an MJX release that changes the
    table fails here rather than silently."""
    from mujoco.mjx._src import collision_driver, collision_sdf
    from mujoco.mjx._src.types import GeomType

    key = (GeomType.CAPSULE, GeomType.CYLINDER)
    current = collision_driver._COLLISION_FUNC.get(key)
    if getattr(current, "lppa_exact", False):
        return
    if current is not collision_sdf.capsule_cylinder:
        raise RuntimeError("MJX's capsule–cylinder collider is not the one lppa_jax replaces; check the MJX version")
    fn = collision_sdf.collider(ncon=2)(capsule_cylinder)
    fn.lppa_exact = True
    collision_driver._COLLISION_FUNC[key] = fn
