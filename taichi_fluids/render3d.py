"""Headless 3D views of a solver's state, one colour per fluid.

GGUI (Vulkan, offscreen) draws the lattice's fluid interfaces as lit triangle
meshes where each fluid's concentration is ½ (marching cubes, scikit-image; with
three or more fluids, where its share stops being the largest),
SPH particles as spheres coloured by fluid, the obstacles as grey meshes and
the domain's edges as lines. Without Vulkan (or scikit-image) the built-in
renderer ray-marches the same surfaces of each fluid's concentration (or its
share of the particles per cell) on the Taichi backend, lit the same way;
one line says which was used. Fluids are carried into the obstacles from the
nearest fluid cell, so that where they meet the line follows the obstacle's
smooth surface. Both look through one ``Camera``, by default
framed on the scene's bounds from above and in front of the side facing +z.
"""

import importlib.util
from dataclasses import dataclass
from typing import TYPE_CHECKING, Optional, Sequence

import numpy as np
import taichi as ti
from scipy import ndimage

from . import render, runtime
from .analysis import fluid_fractions

if TYPE_CHECKING:
    from .simulation import Simulation

BACKGROUND = (1.0, 1.0, 1.0)
BOX_TINT = (0.93, 0.93, 0.93)  # rays through the domain that meet no surface
EDGE_COLOR = (0.45, 0.45, 0.45)
AMBIENT, DIFFUSE, SPECULAR = 0.35, 0.65, 0.25
SIZE = (800, 600)

_notice = {"said": False}


@dataclass(frozen=True)
class Camera:
    """A perspective camera: ``position`` and ``lookat`` in metres, ``up`` a direction,
    ``fov`` the vertical field of view in degrees."""

    position: tuple
    lookat: tuple
    up: tuple = (0.0, 1.0, 0.0)
    fov: float = 35.0

    @classmethod
    def framing(cls, scene, azimuth=30.0, elevation=25.0, zoom=1.0, fov=35.0):
        """Looking at the middle of ``scene``'s box from ``azimuth`` degrees round its up
        axis (against gravity; y without gravity) and ``elevation`` degrees above it, far
        enough back that the whole box fits (``zoom`` > 1 comes closer)."""
        if scene.dim != 3:
            raise ValueError(f"Camera.framing: the scene is {scene.dim}D; 3D views need a 3D scene")
        g = np.asarray(scene.gravity, float)
        axis = int(np.argmax(np.abs(g))) if np.any(g) else 1
        up = np.zeros(3)
        up[axis] = -np.sign(g[axis]) if np.any(g) else 1.0
        front, side = np.roll(np.eye(3), -1, 0)[axis], np.roll(np.eye(3), -2, 0)[axis]
        az, el = np.radians(azimuth), np.radians(elevation)
        direction = np.cos(el) * (np.cos(az) * front + np.sin(az) * side) + np.sin(el) * up
        centre = np.asarray(scene.size) / 2
        distance = np.linalg.norm(scene.size) / 2 / np.sin(np.radians(fov) / 2) / zoom
        return cls(*(tuple(float(v) for v in p) for p in (centre + distance * direction, centre, up)), fov)

    def basis(self):
        """Unit forward, right and up vectors of the view (looking along ``up``, the up
        of the picture becomes the axis least aligned with the view)."""
        forward = np.subtract(self.lookat, self.position).astype(float)
        if not np.linalg.norm(forward) > 0:
            raise ValueError(f"Camera: position {self.position} equals lookat; move one of them")
        forward /= np.linalg.norm(forward)
        right = np.cross(forward, self.up)
        if not np.linalg.norm(right) > 1e-6:
            right = np.cross(forward, np.eye(3)[np.argmin(np.abs(forward))])
        right /= np.linalg.norm(right)
        return forward, right, np.cross(right, forward)

    def project(self, points, size=SIZE):
        """Pixel coordinates (x to the right, y up, as images are indexed here) of
        ``points`` (..., 3) in an image of ``size`` (width, height)."""
        forward, right, up = self.basis()
        p = np.asarray(points, float) - self.position
        depth = p @ forward
        scale = size[1] / 2 / np.tan(np.radians(self.fov) / 2) / depth
        return np.stack([size[0] / 2 + scale * (p @ right), size[1] / 2 + scale * (p @ up)], -1)

    def light(self):
        """The point light: above and to the right of the camera."""
        forward, right, up = self.basis()
        reach = np.linalg.norm(np.subtract(self.lookat, self.position))
        return np.asarray(self.position) + 0.4 * reach * (up + 0.5 * right)


def view(
    sim: "Simulation",
    path,
    fields: Optional[dict] = None,
    camera: Optional["Camera"] = None,
    fluids: Optional[Sequence[str]] = None,
    size=SIZE,
    backend: str = "auto",
) -> str:
    """A PNG of a 3D solver's state seen through ``camera`` (default
    ``Camera.framing(scene)``): the ``fluids`` named (default every fluid but the
    fill), the obstacles and the domain's edges. ``fields``: the solver's
    ``fields()`` if already read. ``backend``: 'auto', 'ggui' (raise where it is
    missing) or 'builtin'. Returns the renderer used, 'ggui' or 'builtin'."""
    scene = sim.scene
    if scene.dim != 3:
        raise ValueError("render3d.view draws 3D scenes; use render.fluids_snapshot for 2D")
    if backend not in ("auto", "ggui", "builtin"):
        raise ValueError(f"backend={backend!r}: choose 'auto', 'ggui' or 'builtin'")
    names = [f.name for f in scene.fluids]
    drawn = fluids if fluids is not None else [n for n in names if n != scene.fill] or names
    unknown = [n for n in drawn if n not in names]
    if unknown:
        raise ValueError(f"render3d.view: unknown fluids {unknown}; the scene's fluids are {names}")
    camera = camera or Camera.framing(scene)
    runtime.require()
    f = sim.fields() if fields is None else fields
    if "position" not in f and "concentration" not in f:
        raise ValueError(
            "render3d.view: a single-fluid lattice has no interfaces to draw; "
            "render.snapshot shows its speed or vorticity on a slice"
        )
    c, solid = fluid_fractions(sim, f)
    spacing = np.asarray(scene.size) / c[0].shape
    colors = render.fluid_colors(scene)
    if solid.any() and not solid.all():  # carry each fluid into the solids from the nearest fluid
        nearest = ndimage.distance_transform_edt(solid, return_distances=False, return_indices=True)
        c = [ck[tuple(nearest)] for ck in c]
    layers = [(_dominance(c, names.index(n)), colors[names.index(n)]) for n in drawn]
    if scene.obstacles:
        layers.append((_obstacle_occupancy(scene, c[0].shape, spacing), render.SOLID_COLOR))
    if backend != "builtin":
        reason = render.ggui_unavailable() or _missing_skimage()
        if reason is None:
            particles = None
            if "position" in f:
                keep = np.isin(f["fluid"], [names.index(n) for n in drawn])
                particles = (
                    f["position"][keep],
                    np.asarray(colors, np.float32)[f["fluid"][keep]],
                    sim.spacing / 2,
                )
                layers = layers[len(drawn) :]
            _ggui(scene, path, layers, spacing, particles, camera, size)
            return "ggui"
        if backend == "ggui":
            raise RuntimeError(f"GGUI 3D views are unavailable here: {reason}")
    _builtin(path, layers, scene.size, camera, size)
    return "builtin"


def _dominance(c, k):
    """½ + ½ (c_k - the largest other c): above ½ where fluid k has the largest share,
    c_k itself with two fluids."""
    others = np.max([c[j] for j in range(len(c)) if j != k], axis=0) if len(c) > 1 else 1 - c[k]
    return (0.5 + 0.5 * (c[k] - others)).astype(np.float32)


def _missing_skimage():
    """Why GGUI's meshes cannot be made (said once), or None."""
    if importlib.util.find_spec("skimage") is None:
        if not _notice["said"]:
            print(
                "taichi_fluids: scikit-image is not installed; 3D views are ray-marched by the "
                "built-in renderer (pip install scikit-image for GGUI's meshes)"
            )
            _notice["said"] = True
        return "scikit-image is not installed"
    return None


def _obstacle_occupancy(scene, shape, spacing):
    """1 inside the obstacles, 0 outside, ramping linearly over four cells across their
    surface so that the ½ level lies on it."""
    points = scene.sample_points(n=shape)
    sdf = np.min([o.sdf(points) for o in scene.obstacles], axis=0)
    return np.clip(0.5 - sdf / (4 * spacing.min()), 0.0, 1.0).astype(np.float32)


def _surface(occupancy, spacing):
    """Vertices, unit normals and triangles of the ½ level of a cell-centred
    ``occupancy``, closed where it meets the domain's sides."""
    from skimage import measure

    padded = np.pad(occupancy, 1)
    if padded.max() <= 0.5:
        return np.zeros((0, 3)), np.zeros((0, 3)), np.zeros((0, 3), int)
    verts, faces, normals, _ = measure.marching_cubes(padded, 0.5, spacing=tuple(spacing))
    return verts - spacing / 2, normals, faces


_buffers = {}


def _buffer(name, data, dtype=ti.f32):
    """``data`` copied into a reused Taichi field of at least its length (GGUI draws
    from fields; they grow by doubling)."""
    data = np.ascontiguousarray(data, np.float32 if dtype == ti.f32 else np.int32)
    n = max(len(data), 1)
    field = _buffers.get(name)
    if field is None or field.shape[0] < n:
        capacity = 1 << (n - 1).bit_length()
        field = ti.Vector.field(3, dtype, capacity) if data.ndim == 2 else ti.field(dtype, capacity)
        _buffers[name] = field
    padded = np.zeros((field.shape[0],) + data.shape[1:], data.dtype)
    padded[: len(data)] = data
    field.from_numpy(padded)
    return field


def _box_edges(size):
    corners = np.array([[i, j, k] for i in (0, 1) for j in (0, 1) for k in (0, 1)], float) * size
    pairs = [(a, b) for a in range(8) for b in range(a + 1, 8) if bin(a ^ b).count("1") == 1]
    return corners[np.array(pairs).ravel()]


def _ggui(scene, path, layers, spacing, particles, camera, size):
    """Draw the ``layers`` (occupancy, colour) as meshes, the ``particles`` (positions,
    colours, radius) as spheres and the domain's edges with GGUI, and save the PNG."""
    window = render.ggui_window(size)
    canvas, s, cam = window.get_canvas(), window.get_scene(), ti.ui.Camera()
    cam.position(*camera.position)
    cam.lookat(*camera.lookat)
    cam.up(*camera.basis()[2])
    cam.fov(camera.fov)
    reach = np.linalg.norm(np.subtract(camera.lookat, camera.position)) + np.linalg.norm(scene.size)
    cam.z_near(reach * 1e-3)
    cam.z_far(reach * 2)
    s.set_camera(cam)
    s.ambient_light((AMBIENT,) * 3)
    s.point_light(tuple(camera.light()), (DIFFUSE,) * 3)
    verts, normals, colors, faces, start = [], [], [], [], 0
    for occupancy, color in layers:
        v, n, t = _surface(occupancy, spacing)
        verts.append(v), normals.append(n), faces.append(t + start)
        colors.append(np.broadcast_to(color, v.shape))
        start += len(v)
    if start:
        s.mesh(
            _buffer("verts", np.concatenate(verts)),
            _buffer("faces", np.concatenate(faces).ravel(), ti.i32),
            normals=_buffer("normals", np.concatenate(normals)),
            per_vertex_color=_buffer("colors", np.concatenate(colors)),
            two_sided=True,
            vertex_count=start,
            index_count=sum(t.size for t in faces),
        )
    if particles is not None and len(particles[0]):
        x, rgb, radius = particles
        s.particles(
            _buffer("particles", x),
            radius,
            per_vertex_color=_buffer("particle_colors", rgb),
            index_count=len(x),
        )
    s.lines(_buffer("edges", _box_edges(scene.size)), width=2, color=EDGE_COLOR, vertex_count=24)
    canvas.set_background_color(BACKGROUND)
    canvas.scene(s)
    window.save_image(str(path))


def _builtin(path, layers, box, camera, size):
    """Ray-march the ``layers`` (occupancy, colour) through the box and write the PNG."""
    forward, right, up = camera.basis()
    occupancy = np.stack([o for o, _ in layers]) if layers else np.zeros((1, 2, 2, 2), np.float32)
    colors = np.array([c for _, c in layers] or [BOX_TINT], np.float32)
    img = np.zeros((size[0], size[1], 3), np.float32)
    vec = ti.math.vec3
    _march(
        occupancy,
        colors,
        img,
        vec(camera.position),
        vec(forward),
        vec(right),
        vec(up),
        np.tan(np.radians(camera.fov) / 2),
        vec(box),
        vec(camera.light()),
        len(layers),
    )
    render.write_png(img, path, backend="builtin")


@ti.func
def _sample(occ: ti.template(), k, p, h):
    """Trilinear value of layer ``k`` at point ``p`` (cell centres at (i + ½) h)."""
    n = ti.Vector([occ.shape[1], occ.shape[2], occ.shape[3]])
    g = ti.math.clamp(p / h - 0.5, 0.0, ti.cast(n - 1, ti.f32))
    i = ti.min(ti.cast(ti.floor(g), ti.i32), n - 2)
    w = g - i
    v = 0.0
    for a, b, c in ti.static(ti.ndrange(2, 2, 2)):
        v += (
            occ[k, i[0] + a, i[1] + b, i[2] + c]
            * (w[0] if a else 1 - w[0])
            * (w[1] if b else 1 - w[1])
            * (w[2] if c else 1 - w[2])
        )
    return v


@ti.kernel
def _march(
    occ: ti.types.ndarray(dtype=ti.f32, ndim=4),
    color: ti.types.ndarray(dtype=ti.math.vec3, ndim=1),
    img: ti.types.ndarray(dtype=ti.math.vec3, ndim=2),
    eye: ti.math.vec3,
    forward: ti.math.vec3,
    right: ti.math.vec3,
    up: ti.math.vec3,
    tan_half: ti.f32,
    box: ti.math.vec3,
    light: ti.math.vec3,
    layers: ti.i32,
):
    """Per pixel: the first ½ crossing of any layer along the ray (steps of half a
    cell, then bisection), lit by ambient, diffuse and specular light."""
    h = box / ti.Vector([occ.shape[1], occ.shape[2], occ.shape[3]])
    ds = 0.5 * ti.min(h[0], h[1], h[2])
    width, height = img.shape[0], img.shape[1]
    for i, j in ti.ndrange(width, height):
        sx = (2 * (i + 0.5) / width - 1) * tan_half * width / height
        sy = (2 * (j + 0.5) / height - 1) * tan_half
        d = (forward + sx * right + sy * up).normalized()
        d = ti.select(ti.abs(d) < 1e-9, 1e-9, d)
        ta, tb = -eye / d, (box - eye) * (1 / d)
        near, far = ti.min(ta, tb), ti.max(ta, tb)
        t0 = ti.max(near[0], near[1], near[2], 0.0)
        t1 = ti.min(far[0], far[1], far[2])
        rgb = ti.Vector(BACKGROUND)
        if t0 < t1:
            rgb = ti.Vector(BOX_TINT)
            hit, t = -1, t0
            while t < t1 and hit < 0:
                for k in range(layers):
                    if hit < 0 and _sample(occ, k, eye + t * d, h) > 0.5:
                        hit = k
                if hit < 0:
                    t += ds
            if hit >= 0:
                normal = ti.Vector([0.0, 0.0, 0.0])
                if t == t0:  # entered inside: the box's face
                    a = 0 if near[0] >= near[1] and near[0] >= near[2] else (1 if near[1] >= near[2] else 2)
                    normal[a] = -1.0 if d[a] > 0 else 1.0
                else:
                    lo, hi = t - ds, t
                    for _ in range(6):
                        mid = 0.5 * (lo + hi)
                        if _sample(occ, hit, eye + mid * d, h) > 0.5:
                            hi = mid
                        else:
                            lo = mid
                    t = hi
                    p = eye + t * d
                    for a in ti.static(range(3)):
                        e = ti.Vector([0.0, 0.0, 0.0])
                        e[a] = 0.5 * h[a]
                        normal[a] = _sample(occ, hit, p - e, h) - _sample(occ, hit, p + e, h)
                    normal = normal.normalized(1e-12)
                p = eye + t * d
                to_light = (light - p).normalized()
                diffuse = ti.max(normal.dot(to_light), 0.0)
                specular = ti.max(normal.dot((to_light - d).normalized()), 0.0) ** 32
                rgb = ti.min(color[hit] * (AMBIENT + DIFFUSE * diffuse) + SPECULAR * specular, 1.0)
        img[i, j] = rgb
