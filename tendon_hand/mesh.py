"""The procedural hand mesh and its skin weights (Blender layer).

Mesh
----
:func:`build_hand_mesh` models the skin as a signed distance field (SDF) in the hand frame of
the core skeleton's rest pose (millimetres), built from the bones and the digits' widths
(``spec.layout[digit].width``): tapered tubes of elliptical section along the phalanges with
palmar pads and nails; the palm as one wide, flattened tube along each metacarpal (so the
back of the hand arches over the metacarpals), with the knuckles, the pad under the
metacarpal heads, the hypothenar, the thenar eminence over the thumb's metacarpal, the
finger webs, the first web space, the carpus and a short wrist; all joined with smooth
minimums. The field is polygonised with *surface nets* on a regular grid (one vertex per grid
cell the surface crosses, one quad per grid edge it crosses: closed and manifold for
features thicker than a cell), the vertices projected onto the exact zero level set and
relaxed along the surface. Pure numpy, no operators and no modifiers, so the result is
deterministic and identical on every Blender version. A left hand mirrors the right one (the
core's left skeleton is its mirror).

Weights
-------
:func:`skin_weights` (pure numpy) weights a vertex by bone chains (the five digits):

1. its distance to each chain (the nearest bone segment of the digit; how far a vertex lies
   behind the head of the digit's root bone counts three times, so the wrist stays with the
   palm), turned into chain memberships proportional to ``distance ** -8`` (a web between
   two fingers is shared, a finger's own skin is not);
2. inside a chain, a smooth step across every joint: the joint plane passes through the child
   bone's head, normal to the bisector of the two bones, and the weight moves from parent to
   child over +-35 % of the shorter bone's length, a band up to twice as wide and centred a
   little further out on the flexion (palmar) side, where the skin folds (at +-25 % the
   palmar web between middle and ring finger pinched to 6 % of its length in a fist with
   the middle MCP at 74 degrees; +-35 % keeps every knuckle edge above 23 %);
3. the palm's share between the thumb's metacarpal and the static finger metacarpals is
   smoothed over the surface, and the thumb's metacarpal only holds skin near its axis and
   away from its base (the rest goes to the palm);
4. the three largest bone weights are kept (minus the fourth, so weights stay continuous)
   and normalised to sum 1.

So the palm is held by the (static) finger metacarpals, the thenar by the thumb's metacarpal,
and every joint bends over a band about as wide as the finger is thick. The Armature modifier
uses dual quaternions ("preserve volume") so bent joints keep their volume in a fist.
"""

import math

import bpy
import numpy as np

from .core.anatomy import DIGITS, FINGERS
from .core.skeleton import build_skeleton
from .rig import MM

GRID_MM = 1.65  # surface-nets cell size (mm) for the default hand size: ~20k faces
MATERIAL_NAME = "TendonHand Skin"
SKIN_COLOR = (0.80, 0.50, 0.37, 1.0)  # linear; about sRGB (0.91, 0.73, 0.64)


# ---------------------------------------------------------------------------------------------
# Signed distance primitives (numpy, points of shape (n, 3), millimetres)

def _smin(a, b, k):
    """Polynomial smooth minimum of two distance arrays, blend radius ``k``."""
    if k <= 0:
        return np.minimum(a, b)
    h = np.clip(k - np.abs(a - b), 0.0, None) / k
    return np.minimum(a, b) - h * h * k * 0.25


def _smax(a, b, k):
    return -_smin(-a, -b, k)


def _round_cone(p, a, b, ra, rb):
    """Exact distance to a capsule from ``a`` (radius ``ra``) to ``b`` (radius ``rb``)."""
    ba = np.asarray(b, float) - np.asarray(a, float)
    l2 = float(ba @ ba)
    rr = ra - rb
    a2 = l2 - rr * rr
    il2 = 1.0 / l2
    pa = p - a
    y = pa @ ba
    z = y - l2
    x2 = np.sum((pa * l2 - y[:, None] * ba) ** 2, axis=1)
    y2 = y * y * l2
    z2 = z * z * l2
    k = math.copysign(1.0, rr) * rr * rr * x2
    d_tail = np.sqrt(x2 + z2) * il2 - rb
    d_head = np.sqrt(x2 + y2) * il2 - ra
    d_side = (np.sqrt(np.maximum(x2 * a2 * il2, 0.0)) + y * rr) * il2 - ra
    return np.where(np.sign(z) * a2 * z2 > k, d_tail,
                    np.where(np.sign(y) * a2 * y2 < k, d_head, d_side))


def _ellipsoid(local, center, radii):
    """Approximate distance to an axis-aligned ellipsoid, in a local frame."""
    q = (local - np.asarray(center, float)) / np.asarray(radii, float)
    k0 = np.linalg.norm(q, axis=1)
    k1 = np.linalg.norm(q / np.asarray(radii, float), axis=1)
    return k0 * (k0 - 1.0) / np.maximum(k1, 1e-9)


class _Bone:
    """A rest bone frame: ``local(p)`` gives points in the bone's (X, Y, Z) coordinates."""

    def __init__(self, rest, length):
        self.R = rest[:3, :3]
        self.head = rest[:3, 3]
        self.length = float(length)

    def local(self, p):
        return (p - self.head) @ self.R

    def point(self, x, y, z):
        return self.head + self.R @ np.array([x, y, z], float)


def _tube(local, y0, y1, r0, r1, zoff=0.0, flat=0.86):
    """Tapered tube along a bone's Y axis with an elliptical section (thickness ``flat``)."""
    q = local.copy()
    q[:, 2] = (q[:, 2] - zoff) / flat
    return _round_cone(q, np.array([0.0, y0, 0.0]), np.array([0.0, y1, 0.0]), r0, r1) * flat


_FAR = 20.0  # distances beyond this (mm, scaled) only need the right sign


class _Op:
    """One primitive joined to the field with a smooth minimum of radius ``k``.

    ``a``, ``b``, ``r``: a capsule containing the primitive, and ``slack`` <= 1 a factor with
    ``slack * (distance to the capsule)`` a lower bound of the primitive's distance, so the
    primitive is only evaluated where it can change the result.
    """

    def __init__(self, fn, k, a, b, r, slack=1.0):
        self.fn, self.k = fn, k
        self.a, self.b, self.r, self.slack = np.asarray(a, float), np.asarray(b, float), r, slack

    def apply(self, p, d, far):
        lower = self.slack * (_segment_distance(p, self.a, self.b) - self.r)
        near = np.nonzero(lower < np.minimum(d, far) + self.k)[0]
        if len(near):
            d[near] = _smin(d[near], self.fn(p[near]), self.k)
        return d


class HandField:
    """Signed distance (mm) to the skin of a right hand, from a core skeleton at rest.

    ``field(points)`` takes points of shape (n, 3) in the hand frame (mm) and returns their
    signed distances, negative inside. Exact near the surface; beyond ``_FAR`` mm only the
    sign is meaningful.
    """

    def __init__(self, spec):
        self.spec = spec
        sk = build_skeleton(spec, "R")
        self.skeleton = sk
        self.bones = {key: _Bone(sk.rest[i], sk.lengths[i]) for key, i in sk.index.items()}
        self.width = {d: float(spec.layout[d].width) for d in DIGITS}
        self.scale = float(np.mean([self.width[f] for f in FINGERS])) / 16.0
        self.far = _FAR * self.scale
        self.ops = []
        self.groups = []  # (ops, bounding capsule (a, b, r)) evaluated together
        self._palm_setup()
        self._group(self._palm_ops)
        self._group(self._thumb_ops)
        for f in FINGERS:
            self._group(lambda f=f: self._finger_ops(f))
        self._group(self._web_ops)
        self.group_k = max(op.k for op in self.ops)

    def _group(self, add_ops):
        """Run ``add_ops`` and bound the ops it added with one capsule (a, b, r)."""
        start = len(self.ops)
        add_ops()
        ops = self.ops[start:]
        ends = np.array([e for op in ops for e in (op.a, op.b)])
        reach = np.array([op.r / op.slack for op in ops for _ in (0, 1)])
        # The capsule along the two farthest-apart ends holds every op's capsule.
        dist = np.linalg.norm(ends[:, None] - ends[None], axis=2)
        i, j = np.unravel_index(np.argmax(dist), dist.shape)
        a, b = ends[i], ends[j]
        r = float(np.max(_segment_distance(ends, a, b) + reach))
        self.groups.append((ops, (a, b, r)))

    # -- primitives -----------------------------------------------------------------------
    def _sphere(self, c, r, k):
        c = np.asarray(c, float)
        self.ops.append(_Op(lambda p: np.linalg.norm(p - c, axis=1) - r, k, c, c, r))

    def _cone(self, a, b, ra, rb, k):
        a, b = np.asarray(a, float), np.asarray(b, float)
        self.ops.append(_Op(lambda p: _round_cone(p, a, b, ra, rb), k, a, b, max(ra, rb)))

    def _tube(self, bone, y0, y1, r0, r1, k, zoff=0.0, flat=0.86):
        self.ops.append(_Op(lambda p: _tube(bone.local(p), y0, y1, r0, r1, zoff, flat), k,
                            bone.point(0, y0, zoff), bone.point(0, y1, zoff), max(r0, r1),
                            slack=flat))

    def _ellipsoid(self, bone, center, radii, k):
        c = bone.point(*center)
        self.ops.append(_Op(lambda p: _ellipsoid(bone.local(p), center, radii), k, c, c,
                            max(radii), slack=0.5))

    # -- palm -----------------------------------------------------------------------------
    def _palm_setup(self):
        mc = {f: self.bones[(f, "metacarpal")] for f in FINGERS}
        self.knuckles = {f: mc[f].point(0.0, mc[f].length, 0.0) for f in FINGERS}
        self.bases = {f: mc[f].head for f in FINGERS}
        self.palm_z = float(np.mean([self.knuckles[f][2] for f in FINGERS]))

    def _palm_ops(self):
        b, w, s = self.bones, self.width, self.scale
        # Wrist: an elliptical stub behind the palm, cut flat, narrowing into the palm.
        cx = 0.5 * (self.bases["index"][0] + self.bases["pinky"][0])
        cz = self.palm_z - 2.0 * s
        # It tapers to y1 and ends (y1 + 10 mm) inside the carpus, so no rim shows.
        y0, y1 = -55.0 * s, -5.0 * s
        rx0, rz0, rx1, rz1 = 26.0 * s, 17.0 * s, 21.0 * s, 9.0 * s

        def wrist(p):
            t = np.clip((p[:, 1] - y0) / (y1 - y0), 0.0, 1.0)
            t = t * t * (3.0 - 2.0 * t)
            rx, rz = rx0 + (rx1 - rx0) * t, rz0 + (rz1 - rz0) * t
            q = np.stack([(p[:, 0] - cx) / rx, (p[:, 2] - cz) / rz], axis=1)
            ell = (np.linalg.norm(q, axis=1) - 1.0) * rz
            return _smax(ell, np.maximum(p[:, 1] - y1 - 10.0 * s, y0 - p[:, 1]), 3.0 * s)

        # The palm: one wide, flattened tube along each metacarpal, smoothly merged, so the
        # back of the hand arches over the metacarpals and the palm is one soft pad.
        for f in FINGERS:
            mc = b[(f, "metacarpal")]
            r1 = 0.64 * w[f]
            self._tube(mc, 0.0, mc.length - 0.45 * r1, 0.56 * w[f], r1, 12.0 * s,
                       zoff=0.10 * w[f], flat=0.80)
        # The middle of the palm, so it is a shallow hollow rather than a pit.
        mid = 0.5 * (b[("middle", "metacarpal")].head + self.knuckles["middle"])
        centre = _Bone(np.eye(4), 0.0)
        self._ellipsoid(centre, mid + np.array([2.0, -7.0, -4.5]) * s,
                        np.array([19.0, 16.0, 7.0]) * s, 10.0 * s)
        # The carpus, between the metacarpal bases and the wrist.
        carpus = _Bone(np.eye(4), 0.0)
        self._ellipsoid(carpus, (cx, -10.0 * s, cz), np.array([24.0, 16.0, 10.5]) * s, 12.0 * s)
        # Fleshy pad under the metacarpal heads, proximal to the finger bases.
        pads = [b[(f, "metacarpal")].point(0.0, b[(f, "metacarpal")].length - 0.55 * w[f],
                                           0.40 * w[f]) for f in FINGERS]
        for a_, b_ in zip(pads[:-1], pads[1:], strict=True):
            self._cone(a_, b_, 5.0 * s, 5.0 * s, 10.0 * s)
        self.ops.append(_Op(wrist, 12.0 * s, (cx, y0, cz), (cx, y1 + 10.0 * s, cz), rx0,
                            slack=0.5))
        # Knuckles: the metacarpal heads, a little dorsal.
        for f in FINGERS:
            mc = b[(f, "metacarpal")]
            self._sphere(mc.point(0.0, mc.length - 0.22 * w[f], -0.10 * w[f]), 0.36 * w[f],
                         4.0 * s)
        # Hypothenar eminence along the ulnar border.
        pinky = b[("pinky", "metacarpal")]
        self._ellipsoid(pinky, (-0.75 * w["pinky"], 0.35 * pinky.length, 0.30 * w["pinky"]),
                        (0.50 * w["pinky"], 0.70 * pinky.length, 0.50 * w["pinky"]), 12.0 * s)

    # -- thumb ----------------------------------------------------------------------------
    def _nail(self, bone, r_dip, tip_r, zoff, flat):
        """The nail: the back of the distal tube raised a little inside an oval outline."""
        s = self.scale
        length = bone.length
        end = length - 0.85 * tip_r  # where the fingertip's rounded cap begins
        center = np.array([0.0, end - 0.12 * length, zoff - flat * tip_r])
        radii = np.array([0.68 * tip_r, 0.36 * length, 0.75 * tip_r])
        raise_mm, edge = 0.7 * s, 0.6 * s

        def nail(p):
            local = bone.local(p)
            shell = _tube(local, 0.0, end, r_dip, tip_r, zoff, flat) - raise_mm
            return _smax(shell, _ellipsoid(local, center, radii), edge)

        c = bone.point(*center)
        self.ops.append(_Op(nail, 0.4 * s, c, c, float(radii.max()), slack=0.5))

    def _thumb_ops(self):
        b, s = self.bones, self.scale
        w = self.width["thumb"]
        mc, pr, di = (b[("thumb", seg)] for seg in ("metacarpal", "proximal", "distal"))
        self._tube(mc, 0.10 * mc.length, mc.length, 0.52 * w, 0.50 * w, 9.0 * s, flat=0.9)
        # The heel of the thenar, over the trapezium and scaphoid.
        base = mc.head
        heel = _Bone(np.eye(4), 0.0)
        self._ellipsoid(heel, base + np.array([1.0, -14.0, -1.0]) * s,
                        np.array([0.65, 0.85, 0.5]) * w, 10.0 * s)
        # Thenar eminence: palmar (local +X is palmar here) and ulnar (+Z) of the metacarpal.
        self._ellipsoid(mc, (0.25 * w, 0.45 * mc.length, 0.10 * w),
                        (0.50 * w, 0.80 * mc.length, 0.60 * w), 11.0 * s)
        flat = 0.92
        self._tube(pr, 0.0, pr.length, 0.50 * w, 0.47 * w, 3.0 * s, zoff=0.03 * w, flat=flat)
        self._ellipsoid(pr, (0.0, 0.55 * pr.length, 0.18 * w),
                        (0.38 * w, 0.38 * pr.length, 0.24 * w), 3.0 * s)
        tip_r = 0.43 * w
        self._tube(di, 0.0, di.length - 0.85 * tip_r, 0.47 * w, tip_r, 2.0 * s, zoff=0.03 * w,
                   flat=flat)
        self._ellipsoid(di, (0.0, 0.52 * di.length, 0.22 * w),
                        (0.38 * w, 0.34 * di.length, 0.26 * w), 3.0 * s)
        self._nail(di, 0.47 * w, tip_r, 0.03 * w, flat)

    # -- fingers --------------------------------------------------------------------------
    def _finger_ops(self, f):
        b, s = self.bones, self.scale
        w = self.width[f]
        pr, mi, di = (b[(f, seg)] for seg in ("proximal", "middle", "distal"))
        r_mcp, r_pip, r_dip, r_tip = 0.52 * w, 0.48 * w, 0.45 * w, 0.43 * w
        z = 0.04 * w
        self._tube(pr, 0.0, pr.length, r_mcp, r_pip, 5.0 * s, zoff=z)
        self._ellipsoid(pr, (0.0, 0.55 * pr.length, 0.19 * w),
                        (0.36 * w, 0.40 * pr.length, 0.22 * w), 4.0 * s)
        self._tube(mi, 0.0, mi.length, r_pip, r_dip, 1.5 * s, zoff=z)
        self._ellipsoid(mi, (0.0, 0.5 * mi.length, 0.18 * w),
                        (0.34 * w, 0.38 * mi.length, 0.22 * w), 4.0 * s)
        self._tube(di, 0.0, di.length - 0.85 * r_tip, r_dip, r_tip, 1.5 * s, zoff=z)
        self._ellipsoid(di, (0.0, 0.55 * di.length, 0.22 * w),
                        (0.37 * w, 0.33 * di.length, 0.26 * w), 3.0 * s)
        self._nail(di, r_dip, r_tip, z, 0.86)

    def _web_ops(self):
        b, w, s = self.bones, self.width, self.scale
        for f, g in zip(FINGERS[:-1], FINGERS[1:], strict=True):
            pf, pg = b[(f, "proximal")], b[(g, "proximal")]
            for at, radius, palmar in ((0.10, 0.30, 0.05), (0.30, 0.20, 0.10)):
                self._cone(pf.point(0.0, at * pf.length, palmar * w[f]),
                           pg.point(0.0, at * pg.length, palmar * w[g]),
                           radius * w[f], radius * w[g], 5.0 * s)
        # First web space, thumb to index, and a fill between it and the thenar.
        th, ix = b[("thumb", "proximal")], b[("index", "metacarpal")]
        tm = b[("thumb", "metacarpal")]
        wt = self.width["thumb"]
        self._cone(th.point(0.0, 0.15 * th.length, 0.0), ix.point(0.0, 0.80 * ix.length, 0.0),
                   0.28 * wt, 0.32 * w["index"], 12.0 * s)
        self._cone(tm.point(0.0, 0.70 * tm.length, 0.0), ix.point(0.0, 0.55 * ix.length, 0.0),
                   0.30 * wt, 0.32 * w["index"], 12.0 * s)

    def __call__(self, p):
        p = np.asarray(p, float)
        far = self.far
        d = np.full(len(p), far)
        for ops, (a, b, r) in self.groups:
            lower = _segment_distance(p, a, b) - r
            near = np.nonzero(lower < np.minimum(d, far) + self.group_k)[0]
            if len(near):
                q, e = p[near], d[near]
                for op in ops:
                    e = op.apply(q, e, far)
                d[near] = e
        return d

    def bounds(self, margin=14.0):
        sk = self.skeleton
        heads = sk.rest[:, :3, 3]
        tails = heads + sk.lengths[:, None] * sk.rest[:, :3, 1]
        pts = np.vstack([heads, tails, [[0.0, -57.0 * self.scale, 0.0]]])
        return pts.min(axis=0) - margin * self.scale, pts.max(axis=0) + margin * self.scale


# ---------------------------------------------------------------------------------------------
# Surface nets

_CORNERS = np.array([[i, j, k] for k in (0, 1) for j in (0, 1) for i in (0, 1)])
_EDGES = [(a, b) for a in range(8) for b in range(a + 1, 8)
          if np.sum(np.abs(_CORNERS[a] - _CORNERS[b])) == 1]


def _value_and_gradient(field, v, eps=0.02):
    """Field values and forward-difference gradients at ``v``, in one field call."""
    n = len(v)
    offsets = np.vstack([np.zeros(3), np.eye(3) * eps])
    f = field((v[None] + offsets[:, None]).reshape(-1, 3)).reshape(4, n)
    return f[0], ((f[1:] - f[0]) / eps).T


def _project(field, v, step_limit, iterations=3):
    """Newton steps onto the zero level set; returns the points and their unit normals."""
    for _ in range(iterations):
        f, g = _value_and_gradient(field, v)
        gg = np.maximum(np.sum(g * g, axis=1), 1e-12)
        step = (f / gg)[:, None] * g
        n = np.linalg.norm(step, axis=1)
        step *= np.minimum(1.0, step_limit / np.maximum(n, 1e-12))[:, None]
        v = v - step
    return v, g / np.sqrt(gg)[:, None]


def _grid_points(axes):
    g = np.meshgrid(*axes, indexing="ij")
    return np.stack([a.ravel() for a in g], axis=1)


def _sample(field, axes, coarse=3):
    """``field`` on the grid ``axes``: exactly near the surface, elsewhere from a coarser grid.

    The coarse grid takes every ``coarse``-th point; a fine point is evaluated only when the
    nearest coarse value is within reach of the surface (1.5 x the coarse cell diagonal), so
    the sign is right everywhere and the values are exact where the surface is.
    """
    shape = tuple(len(a) for a in axes)
    if coarse <= 1:
        return field(_grid_points(axes)).reshape(shape)
    f_coarse = field(_grid_points([a[::coarse] for a in axes]))
    f_coarse = f_coarse.reshape(tuple(len(a[::coarse]) for a in axes))
    idx = [np.minimum(np.round(np.arange(n) / coarse).astype(int), len(a[::coarse]) - 1)
           for n, a in zip(shape, axes, strict=True)]
    f = f_coarse[np.ix_(*idx)]
    h = axes[0][1] - axes[0][0]
    near = np.nonzero(np.abs(f.ravel()) < 1.5 * coarse * h * math.sqrt(3.0))[0]
    i, j, k = np.unravel_index(near, shape)
    pts = np.stack([axes[0][i], axes[1][j], axes[2][k]], axis=1)
    flat = f.ravel()
    flat[near] = np.concatenate([field(pts[a:a + 200000]) for a in range(0, len(pts), 200000)]
                                or [np.zeros(0)])
    return flat.reshape(shape)


def surface_nets(field, lo, hi, h, coarse=3):
    """Quad mesh of the zero level set of ``field`` inside the box [lo, hi], cell size ``h``.

    Returns (vertices (n, 3), quads (m, 4)) with outward-facing (counter-clockwise) quads.
    """
    axes = [np.arange(lo[i], hi[i] + h, h) for i in range(3)]
    nx, ny, nz = (len(a) for a in axes)
    f = _sample(field, axes, coarse)
    f[0], f[-1], f[:, 0], f[:, -1], f[:, :, 0], f[:, :, -1] = (1.0,) * 6  # closed surface
    inside = f < 0
    # Cells crossed by the surface.
    corner_in = [inside[i:nx - 1 + i, j:ny - 1 + j, k:nz - 1 + k] for i, j, k in _CORNERS]
    stack = np.stack(corner_in, axis=-1)
    active = stack.any(axis=-1) & ~stack.all(axis=-1)
    cell_ids = -np.ones(active.shape, dtype=np.int64)
    idx = np.argwhere(active)
    cell_ids[tuple(idx.T)] = np.arange(len(idx))
    # Vertex: the mean of the edge crossings of its cell.
    acc = np.zeros((len(idx), 3))
    cnt = np.zeros(len(idx))
    corner_f = [f[i:nx - 1 + i, j:ny - 1 + j, k:nz - 1 + k][tuple(idx.T)] for i, j, k in _CORNERS]
    for a, b in _EDGES:
        fa, fb = corner_f[a], corner_f[b]
        cross = (fa < 0) != (fb < 0)
        t = np.where(cross, fa / np.where(cross, fa - fb, 1.0), 0.0)
        pa = _CORNERS[a][None, :] + t[:, None] * (_CORNERS[b] - _CORNERS[a])[None, :]
        acc += np.where(cross[:, None], pa, 0.0)
        cnt += cross
    verts = np.asarray(lo, float) + (idx + acc / cnt[:, None]) * h
    # Quads: one per grid edge with a sign change, joining the four cells around it.
    quads = []
    for axis in range(3):
        sl_a = [slice(None)] * 3
        sl_b = [slice(None)] * 3
        sl_a[axis] = slice(0, -1)
        sl_b[axis] = slice(1, None)
        ia, ib = inside[tuple(sl_a)], inside[tuple(sl_b)]
        crossing = ia != ib
        u, v = [a for a in range(3) if a != axis]
        # Only edges with all four neighbouring cells inside the grid.
        mask = np.zeros_like(crossing)
        inner = [slice(None)] * 3
        inner[u] = slice(1, crossing.shape[u])
        inner[v] = slice(1, crossing.shape[v])
        mask[tuple(inner)] = True
        e = np.argwhere(crossing & mask)
        outward = ia[tuple(e.T)]  # inside at the lower end: normal along +axis
        ring = []
        for du, dv in ((-1, -1), (0, -1), (0, 0), (-1, 0)):
            c = e.copy()
            c[:, u] += du
            c[:, v] += dv
            ring.append(cell_ids[tuple(c.T)])
        ring = np.stack(ring, axis=1)
        # (u, v) order is right-handed about +axis except for axis 1 (z, x order).
        forward = outward if axis != 1 else ~outward
        ring = np.where(forward[:, None], ring, ring[:, ::-1])
        quads.append(ring)
    quads = np.concatenate(quads)
    return verts, quads


def _relax(field, verts, normals, quads, h, iterations=10, amount=0.5):
    """Tangential Laplacian smoothing, pulled back onto the surface after each step."""
    edges = np.concatenate([quads[:, [0, 1]], quads[:, [1, 2]], quads[:, [2, 3]],
                            quads[:, [3, 0]]])
    count = np.maximum(np.bincount(edges.ravel(), minlength=len(verts)), 1)[:, None]
    for _ in range(iterations):
        mean = np.stack([np.bincount(edges[:, 0], verts[edges[:, 1], c], len(verts))
                         + np.bincount(edges[:, 1], verts[edges[:, 0], c], len(verts))
                         for c in range(3)], axis=1) / count
        delta = mean - verts
        delta -= np.sum(delta * normals, axis=1)[:, None] * normals
        verts, normals = _project(field, verts + amount * delta, h, iterations=1)
    verts, _ = _project(field, verts, h, iterations=2)
    return verts


def hand_mesh_data(spec, side="R", cell=None):
    """Vertices (mm, hand frame of ``side``) and quads of the hand skin, without bpy.

    ``cell``: the surface-nets cell in mm for a hand of the default width (scaled with the
    hand's mean finger width; default :data:`GRID_MM`, about 20k quads).
    """
    field = HandField(spec)
    h = (cell or GRID_MM) * field.scale
    lo, hi = field.bounds()
    verts, quads = surface_nets(field, lo, hi, h)
    verts, normals = _project(field, verts, h)
    verts = _relax(field, verts, normals, quads, h)
    if side == "L":
        verts = verts * np.array([-1.0, 1.0, 1.0])
        quads = quads[:, ::-1]
    return verts, quads


# ---------------------------------------------------------------------------------------------
# Blender objects

def skin_material():
    """The shared skin material (Principled BSDF; its viewport colour serves Workbench)."""
    mat = bpy.data.materials.get(MATERIAL_NAME)
    if mat is not None:
        return mat
    mat = bpy.data.materials.new(MATERIAL_NAME)
    mat.diffuse_color = SKIN_COLOR
    mat.roughness = 0.55
    mat.use_nodes = True
    bsdf = next((n for n in mat.node_tree.nodes if n.type == "BSDF_PRINCIPLED"), None)
    if bsdf is not None:
        values = {
            "Base Color": SKIN_COLOR,
            "Roughness": 0.5,
            "Subsurface Weight": 0.25,
            "Subsurface Radius": (1.0, 0.35, 0.2),
            "Subsurface Scale": 0.004,
        }
        for key, value in values.items():
            socket = bsdf.inputs.get(key)
            if socket is not None:
                socket.default_value = value
    return mat


def build_hand_mesh(spec, side="R", name=None, collection=None):
    """A new mesh object: the skin of the hand ``spec`` in the rest pose, in metres.

    The mesh lies in the hand frame of ``side`` (the armature's space from
    :func:`tendon_hand.rig.build_armature`), smooth shaded, with the skin material.
    Not bound: see :func:`bind_mesh`.
    """
    if side not in ("R", "L"):
        raise ValueError(f"side must be 'R' or 'L', got {side!r}")
    verts, quads = hand_mesh_data(spec, side)
    name = name or f"TendonHandMesh.{side}"
    me = bpy.data.meshes.new(name)
    me.vertices.add(len(verts))
    me.vertices.foreach_set("co", (verts * MM).astype(np.float32).ravel())
    me.loops.add(quads.size)
    me.loops.foreach_set("vertex_index", quads.astype(np.int32).ravel())
    me.polygons.add(len(quads))
    me.polygons.foreach_set("loop_start", np.arange(0, quads.size, 4, dtype=np.int32))
    me.polygons.foreach_set("loop_total", np.full(len(quads), 4, dtype=np.int32))
    me.update(calc_edges=True)
    me.validate()
    me.polygons.foreach_set("use_smooth", np.ones(len(quads), dtype=bool))
    me.materials.append(skin_material())
    me.update()
    obj = bpy.data.objects.new(name, me)
    (collection or bpy.context.scene.collection).objects.link(obj)
    return obj


# ---------------------------------------------------------------------------------------------
# Skin weights

def _segment_distance(v, head, tail):
    """Distances of points ``v`` (n, 3) to the segment from ``head`` to ``tail``."""
    ba = np.asarray(tail, float) - np.asarray(head, float)
    pa = v - head
    proj = pa @ ba
    l2 = max(float(ba @ ba), 1e-18)
    t = np.clip(proj / l2, 0.0, 1.0)
    d2 = np.einsum("ij,ij->i", pa, pa) - 2.0 * t * proj + t * t * l2
    return np.sqrt(np.maximum(d2, 0.0))


def _smoothstep(e0, e1, x):
    t = np.clip((x - e0) / (e1 - e0), 0.0, 1.0)
    return t * t * (3.0 - 2.0 * t)


def bone_chains(parents):
    """Chains (lists of bone indices, root first) of a forest given by parent indices."""
    parents = list(parents)
    children = {i: [j for j, p in enumerate(parents) if p == i] for i in range(len(parents))}
    chains = []
    for root in (i for i, p in enumerate(parents) if p < 0):
        chain, bone = [root], root
        while len(children[bone]) == 1:
            bone = children[bone][0]
            chain.append(bone)
        if children[bone]:
            raise ValueError("skin_weights handles unbranched bone chains only")
        chains.append(chain)
    return chains


def _diffuse(values, edges, iterations):
    """``iterations`` steps of averaging each vertex half-half with its neighbours' mean."""
    n = len(values)
    i, j = edges[:, 0], edges[:, 1]
    degree = np.maximum(np.bincount(edges.ravel(), minlength=n), 1)[:, None]
    for _ in range(iterations):
        mean = np.stack([np.bincount(i, values[j, c], n) + np.bincount(j, values[i, c], n)
                         for c in range(values.shape[1])], axis=1) / degree
        values = 0.5 * (values + mean)
    return values


def skin_weights(verts, heads, tails, parents, static_roots=None, flexion_sides=None,
                 edges=None, max_bones=3, power=8.0, blend=0.35, behind=2.0,
                 palmar_widen=1.0, palmar_shift=0.3, root_spread=0.25):
    """Skin weights (n_verts, n_bones) of ``verts`` for bones given by heads and tails.

    Pure numpy; see the module docstring for the method. ``static_roots``: indices of root
    bones that never move (the finger metacarpals); the other roots (the thumb's
    metacarpal) only hold the skin near them. Rows sum to 1, with at most ``max_bones``
    non-zero entries.
    """
    verts = np.asarray(verts, float)
    heads, tails = np.asarray(heads, float), np.asarray(tails, float)
    n, nb = len(verts), len(heads)
    lengths = np.linalg.norm(tails - heads, axis=1)
    dirs = (tails - heads) / lengths[:, None]
    dist = np.stack([_segment_distance(verts, heads[b], tails[b]) for b in range(nb)], axis=1)
    chains = bone_chains(parents)
    roots = [chain[0] for chain in chains]
    chain_dist = []
    for chain in chains:
        root = chain[0]
        back = np.maximum(-(verts - heads[root]) @ dirs[root], 0.0)
        d = dist[:, chain].copy()
        d[:, 0] += behind * back
        chain_dist.append(d.min(axis=1))
    chain_dist = np.maximum(np.stack(chain_dist, axis=1), 1e-9 * lengths.mean())
    rel = chain_dist / chain_dist.min(axis=1, keepdims=True)
    member = rel ** -power
    member /= member.sum(axis=1, keepdims=True)
    weights = np.zeros((n, nb))
    for c, chain in enumerate(chains):
        carry = np.ones(n)  # weight still flowing down the chain past each joint
        for k, bone in enumerate(chain):
            if k + 1 < len(chain):
                child = chain[k + 1]
                normal = dirs[bone] + dirs[child]
                normal /= np.linalg.norm(normal)
                width = blend * min(lengths[bone], lengths[child])
                offset = verts - heads[child]
                along = offset @ normal
                if flexion_sides is not None:
                    # On the flexion side the skin folds: a wider band, centred further out.
                    side = offset @ flexion_sides[child]
                    across = np.linalg.norm(offset - along[:, None] * normal, axis=1)
                    palmar = np.clip(side / np.maximum(across, 1e-12), 0.0, 1.0)
                    center = palmar_shift * width * palmar
                    width = width * (1.0 + palmar_widen * palmar)
                    beyond = _smoothstep(center - width, center + width, along)
                else:
                    beyond = _smoothstep(-width, width, along)
            else:
                beyond = np.zeros(n)
            weights[:, bone] += member[:, c] * carry * (1.0 - beyond)
            carry = carry * beyond
    static = [r for r in roots if static_roots is not None and r in static_roots]
    if static and edges is not None and len(edges):
        # How the palm's skin divides between the thumb's metacarpal and the others changes
        # sharply where their distances cross: spread it over the surface (about
        # root_spread x the metacarpal length) so moving the thumb stretches a wide band.
        edges = np.asarray(edges, dtype=np.int64)
        total = weights[:, roots].sum(axis=1)
        share = np.where(total[:, None] > 1e-6,
                         weights[:, roots] / np.maximum(total, 1e-12)[:, None], member)
        spacing = float(np.mean(np.linalg.norm(verts[edges[:, 0]] - verts[edges[:, 1]],
                                               axis=1)))
        spread = root_spread * float(np.mean(lengths[roots]))
        share = _diffuse(share, edges, int(min(400, 2.0 * (spread / spacing) ** 2)))
        weights[:, roots] = total[:, None] * share / share.sum(axis=1, keepdims=True)
    if static:
        # A moving root (the thumb's metacarpal) holds the skin within 0.3 of its length of
        # its axis, none beyond 0.8, and lets go near its head (the CMC joint): that skin
        # goes to the static roots (the palm) in proportion to their chain memberships.
        static_member = np.stack([member[:, roots.index(r)] for r in static], axis=1)
        static_member = static_member / np.maximum(static_member.sum(axis=1,
                                                                     keepdims=True), 1e-12)
        fallback = np.zeros((n, len(static)))
        fallback[np.arange(n), np.argmin(dist[:, static], axis=1)] = 1.0
        static_member = np.where(static_member.sum(axis=1, keepdims=True) > 0.5,
                                 static_member, fallback)
        for r in roots:
            if r in static:
                continue
            length = lengths[r]
            along = (verts - heads[r]) @ dirs[r]
            keep = ((1.0 - _smoothstep(0.3 * length, 0.8 * length, dist[:, r]))
                    * _smoothstep(-0.05 * length, 0.3 * length, along))
            moved = weights[:, r] * (1.0 - keep)
            weights[:, r] -= moved
            weights[:, static] += moved[:, None] * static_member
    if max_bones < nb:
        # Subtracting the first weight left out keeps the weights continuous over the mesh
        # (a plain cut jumps where the ranking of two small weights swaps).
        cut = -np.sort(-weights, axis=1)[:, max_bones]
        weights = np.maximum(weights - cut[:, None], 0.0)
    weights /= weights.sum(axis=1, keepdims=True)
    return weights


def _armature_bones(armature_obj):
    bones = list(armature_obj.data.bones)
    index = {b.name: i for i, b in enumerate(bones)}
    heads = np.array([b.head_local for b in bones])
    tails = np.array([b.tail_local for b in bones])
    parents = [index[b.parent.name] if b.parent else -1 for b in bones]
    # Bone Z axes: the flexion (palmar) side of the tendon hand bones (core.skeleton).
    sides = np.array([[b.matrix_local[r][2] for r in range(3)] for b in bones])
    return [b.name for b in bones], heads, tails, parents, sides


def _mesh_coords_in_armature_space(mesh_obj, armature_obj):
    me = mesh_obj.data
    co = np.empty(len(me.vertices) * 3)
    me.vertices.foreach_get("co", co)
    co = co.reshape(-1, 3)
    m = np.array(armature_obj.matrix_world.inverted() @ mesh_obj.matrix_world)
    return co @ m[:3, :3].T + m[:3, 3]


def _prepare_bind(mesh_obj, armature_obj):
    """Parent to the armature keeping the mesh in place, and one Armature modifier."""
    world = mesh_obj.matrix_world.copy()
    mesh_obj.parent = armature_obj
    mesh_obj.parent_type = "OBJECT"
    mesh_obj.matrix_parent_inverse = armature_obj.matrix_world.inverted()
    mesh_obj.matrix_world = world
    mods = [m for m in mesh_obj.modifiers if m.type == "ARMATURE"]
    mod = mods[0] if mods else mesh_obj.modifiers.new("Armature", "ARMATURE")
    for extra in mods[1:]:
        mesh_obj.modifiers.remove(extra)
    mod.object = armature_obj
    mod.use_vertex_groups = True
    mod.use_bone_envelopes = False
    mod.use_deform_preserve_volume = True
    return mod


def set_weights(mesh_obj, names, weights, threshold=1e-6):
    """Replace ``mesh_obj``'s vertex groups named ``names`` with the columns of ``weights``."""
    for name in names:
        group = mesh_obj.vertex_groups.get(name)
        if group is not None:
            mesh_obj.vertex_groups.remove(group)
    for b, name in enumerate(names):
        group = mesh_obj.vertex_groups.new(name=name)
        column = weights[:, b]
        nonzero = np.nonzero(column > threshold)[0]
        # One add() per distinct weight value keeps this fast for large meshes.
        values = np.round(column[nonzero], 5)
        for value in np.unique(values):
            group.add(nonzero[values == value].tolist(), float(value), "REPLACE")


def bind_mesh(mesh_obj, armature_obj):
    """Bind ``mesh_obj`` to ``armature_obj`` with computed distance weights.

    Creates one vertex group per bone (named like the bones), weights from
    :func:`skin_weights`, an Armature modifier (dual quaternion, vertex groups) and parents
    the mesh to the armature keeping its world placement. Returns the modifier.
    """
    bpy.context.view_layer.update()  # current world matrices
    names, heads, tails, parents, sides = _armature_bones(armature_obj)
    verts = _mesh_coords_in_armature_space(mesh_obj, armature_obj)
    static = [i for i, name in enumerate(names) if parents[i] < 0
              and all(armature_obj.pose.bones[name].lock_rotation)]
    edges = np.empty(len(mesh_obj.data.edges) * 2, dtype=np.int64)
    mesh_obj.data.edges.foreach_get("vertices", edges)
    weights = skin_weights(verts, heads, tails, parents, static_roots=static,
                           flexion_sides=sides, edges=edges.reshape(-1, 2))
    set_weights(mesh_obj, names, weights)
    return _prepare_bind(mesh_obj, armature_obj)


def _unweighted_vertices(mesh_obj):
    return sum(1 for v in mesh_obj.data.vertices if not any(g.weight > 0 for g in v.groups))


def _heat_weights():
    """Parent the selected mesh to the active armature with automatic (heat) weights."""
    return bpy.ops.object.parent_set(type="ARMATURE_AUTO", keep_transform=True)


def bind_mesh_automatic(mesh_obj, armature_obj):
    """Bind a user's mesh with Blender's automatic (bone heat) weights.

    Runs ``object.parent_set(type='ARMATURE_AUTO')`` with the mesh selected and the armature
    active (the selection and active object are restored afterwards), then turns on the
    Armature modifier's "preserve volume". If the operator fails or leaves vertices without
    weight (heat weighting can fail on meshes with holes or intersecting parts, often only
    with a warning), the mesh is bound with :func:`bind_mesh` instead.
    Returns None on success, or a warning message saying why the fallback was used.
    """
    context = bpy.context
    view_layer = context.view_layer
    view_layer.update()  # current world matrices
    if context.object is not None and context.object.mode != "OBJECT":
        bpy.ops.object.mode_set(mode="OBJECT")
    previous_active = view_layer.objects.active
    previous_selection = [o for o in view_layer.objects if o.select_get()]
    problem = None
    try:
        for o in previous_selection:
            o.select_set(False)
        mesh_obj.select_set(True)
        armature_obj.select_set(True)
        view_layer.objects.active = armature_obj
        result = _heat_weights()
        if "FINISHED" not in result:
            problem = f"automatic weights did not run ({', '.join(sorted(result))})"
        else:
            missing = _unweighted_vertices(mesh_obj)
            if missing:
                problem = (f"bone heat weighting left {missing} of "
                           f"{len(mesh_obj.data.vertices)} vertices without weights")
    except RuntimeError as error:
        problem = f"automatic weights failed: {str(error).strip()}"
    finally:
        for o in view_layer.objects:
            o.select_set(o in previous_selection)
        view_layer.objects.active = previous_active
    if problem is None:
        for mod in mesh_obj.modifiers:
            if mod.type == "ARMATURE" and mod.object == armature_obj:
                mod.use_deform_preserve_volume = True  # as bind_mesh: joints keep volume
        return None
    bind_mesh(mesh_obj, armature_obj)
    return f"{problem}; used distance weights instead"


__all__ = ["HandField", "bind_mesh", "bind_mesh_automatic", "build_hand_mesh",
           "hand_mesh_data", "set_weights", "skin_material", "skin_weights", "surface_nets"]
