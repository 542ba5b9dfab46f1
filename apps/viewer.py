"""Polyscope glue for the ``halfedge`` commands: start a backend, lay meshes out
in panels, register quantities, and either open the window or write a PNG.

Polyscope can be initialised once per process, so :class:`Viewer` starts it
on first use and afterwards only clears the scene. Backends:

``auto``  a window when a display is there and ``--show`` asks for one,
          otherwise headless EGL (no GLFW error noise);
``egl``   headless EGL (Mesa) even with a display;
``glfw``  a window (fails without a display);
``mock``  polyscope's ``openGL_mock``: no pixels, for tests.

The environment variable ``HALFEDGE_GL`` gives the default of ``--gl``.
"""

from __future__ import annotations

import math
import os
import sys
from pathlib import Path

import numpy as np

__all__ = ["Viewer", "RenderError", "EGL_HINT", "has_display", "GL_BACKENDS"]

GL_BACKENDS = {"auto": "auto", "egl": "openGL3_egl", "glfw": "openGL3_glfw", "mock": "openGL_mock"}

EGL_HINT = ("install EGL and OpenGL (Debian/Ubuntu: apt-get install libegl1 libegl-mesa0 "
            "libgl1-mesa-dri libgl1 libopengl0 libx11-6)")

#: The polyscope backend this process was initialised with (it cannot change).
_STATE = {"backend": None}

_UP = {"x": (1.0, 0.0, 0.0), "y": (0.0, 1.0, 0.0), "z": (0.0, 0.0, 1.0)}
#: For each up axis: the direction the camera looks from ("front") and "right".
_FRAME = {
    "y": ((0.0, 0.0, 1.0), (1.0, 0.0, 0.0)),
    "z": ((0.0, -1.0, 0.0), (1.0, 0.0, 0.0)),
    "x": ((0.0, 0.0, 1.0), (0.0, 1.0, 0.0)),
}

#: Colours used across the commands (RGB in [0, 1]).
COLORS = {
    "surface": (0.83, 0.85, 0.88),
    "boundary": (0.85, 0.15, 0.15),
    "source": (0.95, 0.35, 0.10),
    "arrow": (0.10, 0.35, 0.85),
    "ring": (0.98, 0.80, 0.35),
    "vector": (0.12, 0.12, 0.12),
}


#: The window of ``--show``: polyscope's "Structures" panel starts folded to its title bar, the
#: right pane (the command's panel, then polyscope's selection panel) is this many pixels wide,
#: and the camera frames the model in the rest of the window, so that no panel covers it.
RIGHT_PANE_WIDTH = 350
LEFT_PANELS_HEIGHT = 215    # pixels taken at the top left by the "Polyscope" panel and the folded "Structures"
WINDOW_MARGIN = 12


class RenderError(RuntimeError):
    """Polyscope is missing or no OpenGL backend could start."""


def has_display() -> bool:
    """Whether a window can be opened (X11/Wayland display, or macOS/Windows)."""
    if sys.platform in ("darwin", "win32"):
        return True
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def _import_polyscope():
    try:
        import polyscope as ps
        import polyscope.imgui as psim
    except ImportError as exc:  # pragma: no cover - polyscope is installed here
        raise RenderError(f"polyscope is not installed ({exc}): pip install 'pyhalfedge[viz]' "
                          "(or use --no-screenshot for numbers only)") from None
    return ps, psim


def _ps_faces(mesh):
    """Faces as polyscope wants them: an (F, 3) array, or lists for polygons."""
    if mesh.is_triangle_mesh():
        return mesh.fv_indices()
    fv, sizes = mesh.fv_indices(), mesh.face_sizes()
    return [row[:k].tolist() for row, k in zip(fv, sizes)]


class Viewer:
    """One polyscope scene: panels of meshes side by side, then a PNG or a window.

    Parameters
    ----------
    log : halfedge.apps.common.Log
    backend : str
        One of :data:`GL_BACKENDS`.
    interactive : bool
        ``--show`` was asked: prefer a window.
    size : (int, int)
        Window / picture size in pixels.
    up : str
        "x", "y" or "z": the up axis of the mesh.
    """

    def __init__(self, log, backend: str = "auto", interactive: bool = False,
                 size=(1024, 768), up: str = "y", azimuth: float | None = None):
        self.log = log
        self.ps, self.psim = _import_polyscope()
        self.size = (int(size[0]), int(size[1]))
        self.up = up
        self.interactive = interactive
        self._labels: list = []
        self._gui = None
        self._capturing = False
        self._panel_step = np.zeros(2)
        self._cols = 1
        self._extent: list = []
        self._n_panels = 1
        self._last_frame = None
        self._collapse_panels = 0   # frames to wait before folding polyscope's "Structures" panel
        self.azimuth = -55.0
        self._azimuth_given = azimuth is not None
        if azimuth is not None:
            self.azimuth = float(azimuth)
        self._start(backend)
        ps = self.ps
        ps.remove_all_structures()
        ps.set_up_dir(f"{up}_up")
        ps.set_front_dir({"y": "z_front", "z": "neg_y_front", "x": "z_front"}[up])
        ps.set_window_size(*self.size)
        ps.set_ground_plane_mode("shadow_only")
        ps.set_shadow_darkness(0.25)
        ps.set_background_color((1.0, 1.0, 1.0))
        ps.set_build_default_gui_panels(True)
        ps.set_open_imgui_window_for_user_callback(True)
        ps.set_user_callback(self._callback)

    @classmethod
    def from_args(cls, args, log, up: str):
        """A viewer configured by the common command-line options."""
        return cls(log, args.gl, args.show, args.size, args.up or up, getattr(args, "azimuth", None))

    # ----------------------------------------------------------- backend
    def _start(self, backend: str) -> None:
        ps = self.ps
        if backend not in GL_BACKENDS:
            raise ValueError(f"unknown --gl backend {backend!r} (choose from {', '.join(GL_BACKENDS)})")
        if _STATE["backend"] is not None:
            return
        if backend == "auto":
            name = "auto" if (self.interactive and has_display()) else "openGL3_egl"
        else:
            name = GL_BACKENDS[backend]
        if name == "openGL3_glfw" and not has_display():
            raise RenderError("--gl glfw needs a display (DISPLAY is not set); use --gl egl to render headless")
        ps.set_verbosity(2 if self.log.verbosity >= 3 else 0)
        ps.set_print_prefix("[polyscope] ")
        ps.set_allow_headless_backends(True)
        ps.set_use_prefs_file(False)
        ps.set_program_name("halfedge")
        ps.set_errors_throw_exceptions(True)
        ps.set_give_focus_on_show(True)
        try:
            ps.init(name)
        except Exception as exc:
            msg = str(exc).strip().splitlines()[-1] if str(exc).strip() else type(exc).__name__
            raise RenderError(f"cannot start OpenGL backend {name} ({msg}); {EGL_HINT}; "
                              "or use --no-screenshot for numbers only") from None
        _STATE["backend"] = name
        # ImGui would write its window layout to imgui.ini in the user's current directory
        self.psim.GetIO().IniFilename = ""

    @property
    def headless(self) -> bool:
        return bool(self.ps.is_headless())

    @property
    def is_mock(self) -> bool:
        return _STATE["backend"] == "openGL_mock"

    # ----------------------------------------------------------- layout
    def _basis(self, elevation: float = 25.0, azimuth: float | None = None, direction=None):
        """Camera frame: (view direction towards the camera, right, up of the picture, world up)."""
        front, right = (np.asarray(v) for v in _FRAME[self.up])
        up = np.asarray(_UP[self.up])
        if direction is not None:
            view = np.asarray(direction, float)
        else:
            az = math.radians(self.azimuth if azimuth is None else azimuth)
            el = math.radians(elevation)
            view = math.cos(el) * (math.cos(az) * front + math.sin(az) * right) + math.sin(el) * up
        view = view / np.linalg.norm(view)
        if abs(view @ up) > 0.999:  # looking straight along the up axis: tilt a little
            view = view + 0.05 * right
            view /= np.linalg.norm(view)
        cam_right = np.cross(up, view)
        cam_right /= np.linalg.norm(cam_right)
        cam_up = np.cross(view, cam_right)
        return view, cam_right, cam_up, up

    def azimuth_facing(self, mesh, vertices, candidates=(-55.0, 35.0, 125.0, -145.0)) -> float:
        """The camera azimuth, among three-quarter views, that best faces ``vertices``
        (so the sources of a distance are in sight). ``--azimuth`` wins if given."""
        if self._azimuth_given or not mesh.is_triangle_mesh():
            return self.azimuth
        from halfedge import operators as ops

        n = ops.vertex_normals(mesh, degenerate="clamp")[list(vertices)[:1]].sum(axis=0)
        x = mesh.positions
        outward = x[list(vertices)[0]] - 0.5 * (x.min(axis=0) + x.max(axis=0))
        n = n + 0.5 * outward / (np.linalg.norm(outward) or 1.0)
        scores = [self._basis(25.0, a)[0] @ n for a in candidates]
        return float(candidates[int(np.argmax(scores))])

    def layout(self, mesh, n_panels: int = 1, cols: int | None = None, elevation: float = 25.0,
               azimuth: float | None = None) -> None:
        """Place ``n_panels`` copies of ``mesh`` in a grid (row-major, 0 top left), side by side
        as seen from the camera of :meth:`frame` with the same ``elevation`` and ``azimuth``."""
        self._view = (elevation, azimuth)
        _, cam_right, cam_up, up = self._basis(elevation, azimuth)
        x = mesh.positions
        height = float(np.ptp(x @ up)) if x.size else 0.0
        if height <= 1e-9 * (float(np.ptp(x, axis=0).max()) if x.size else 1.0):
            self.ps.set_ground_plane_mode("none")  # a flat mesh would lie in the shadow plane (z-fighting)
        u, w = x @ cam_right, x @ cam_up
        width, height = float(np.ptp(u)) or 1.0, float(np.ptp(w)) or 1.0
        gap = 0.12 * max(width, height)
        self._cols = cols or n_panels
        self._n_panels = n_panels
        self._panel_step = np.array([width + gap, height + gap])
        self._panel_axes = (cam_right, cam_up)

    def offset(self, panel: int) -> np.ndarray:
        """World translation of panel ``panel`` (0 is top left)."""
        row, col = divmod(int(panel), self._cols)
        right, up = getattr(self, "_panel_axes", (np.array([1.0, 0, 0]), np.asarray(_UP[self.up])))
        return col * self._panel_step[0] * right - row * self._panel_step[1] * up

    # ----------------------------------------------------------- structures
    def surface(self, name: str, mesh, panel: int = 0, smooth: bool = True, edges: bool = False,
                color=None, transparency: float | None = None):
        """Register ``mesh`` in ``panel``; returns the polyscope SurfaceMesh."""
        s = self.ps.register_surface_mesh(name, mesh.positions, _ps_faces(mesh),
                                          color=color or COLORS["surface"], smooth_shade=smooth,
                                          edge_width=1.0 if edges else 0.0)
        if transparency is not None:
            s.set_transparency(transparency)
        self._place(s, panel)
        self._track(mesh.positions, panel)
        return s

    def _place(self, structure, panel: int) -> None:
        """Move a structure to its panel. Polyscope remembers a structure's transform by
        name across re-registrations, so set it from scratch."""
        structure.reset_transform()
        structure.translate(self.offset(panel))

    def _track(self, points, panel: int) -> None:
        """Remember (a sample of) what was drawn, for :meth:`frame`."""
        pts = np.asarray(points, float).reshape(-1, 3)
        if pts.shape[0] > 4000:
            pts = pts[np.linspace(0, pts.shape[0] - 1, 4000).astype(int)]
        self._extent.append(pts + self.offset(panel))

    def curve(self, name: str, nodes, edges, panel: int = 0, radius: float = 0.003,
              color=None, node_values=None, cmap: str = "viridis", vminmax=None):
        """A curve network (boundary loops, arrows' shafts); optional node scalar."""
        c = self.ps.register_curve_network(name, np.asarray(nodes, float), np.asarray(edges),
                                           radius=radius, color=color or COLORS["boundary"])
        if node_values is not None:
            kw = {"vminmax": vminmax} if vminmax is not None else {}
            c.add_scalar_quantity(name + " values", np.asarray(node_values, float), enabled=True,
                                  cmap=cmap, **kw)
        self._place(c, panel)
        return c

    def loops(self, name: str, mesh, panel: int = 0, radius: float = 0.004, values=None,
              cmap: str = "viridis", vminmax=None):
        """Draw every boundary loop of ``mesh`` (values: optional (V,) vertex scalar)."""
        loops = mesh.boundary_loop_vertices()
        if not loops:
            return None
        nodes, edges, vals = [], [], []
        start = 0
        for loop in loops:
            k = len(loop)
            nodes.append(mesh.positions[loop])
            idx = np.arange(start, start + k)
            edges.append(np.stack([idx, np.roll(idx, -1)], axis=1))
            if values is not None:
                vals.append(np.asarray(values)[loop])
            start += k
        return self.curve(name, np.vstack(nodes), np.vstack(edges), panel=panel, radius=radius,
                          node_values=np.concatenate(vals) if values is not None else None,
                          cmap=cmap, vminmax=vminmax)

    def points(self, name: str, points, panel: int = 0, radius: float = 0.008, color=None):
        p = self.ps.register_point_cloud(name, np.atleast_2d(np.asarray(points, float)), radius=radius,
                                         color=color or COLORS["source"])
        self._place(p, panel)
        return p

    def arrows(self, name: str, tails, vectors, panel: int = 0, color=None, radius: float = 0.004):
        """Arrows from ``tails`` along ``vectors`` (true length, world units)."""
        tails = np.atleast_2d(np.asarray(tails, float))
        p = self.ps.register_point_cloud(name, tails, radius=radius * 1.2, color=color or COLORS["arrow"])
        p.add_vector_quantity(name + " arrows", np.atleast_2d(np.asarray(vectors, float)),
                              vectortype="ambient", enabled=True, radius=radius,
                              color=color or COLORS["arrow"])
        self._place(p, panel)
        return p

    def label(self, position, text: str, panel: int = 0, color=(0.05, 0.05, 0.05)) -> None:
        """A text label at a world position (drawn in pictures and in the window)."""
        self._labels.append((np.asarray(position, float) + self.offset(panel), str(text), color))

    def label_above(self, mesh, text: str, panel: int = 0) -> None:
        """A text label just above ``mesh`` in ``panel`` (as the camera of :meth:`layout` sees it)."""
        up = getattr(self, "_panel_axes", (None, np.asarray(_UP[self.up])))[1]
        x = mesh.positions
        top = x[np.argmax(x @ up)]
        self.label(top + 0.08 * self._panel_step[1] * up, text, panel=panel)

    # ----------------------------------------------------------- camera
    def frame(self, elevation: float | None = None, azimuth: float | None = None, zoom: float = 1.0,
              focus=None, direction=None, region=(0.0, 1.0, 0.0, 1.0)) -> None:
        """Point the camera at everything registered.

        ``azimuth`` (degrees) turns the camera around the up axis, from the
        front (0) towards the right (positive); ``elevation`` (degrees) raises
        it. Defaults: those given to :meth:`layout`, else ``--azimuth`` (or
        -55: a three-quarter view from the left) and 25. ``focus``: (n, 3)
        points of panel 0 to fit instead of everything; ``direction``: the
        direction from the target to the camera, instead of the angles.
        ``region``: (left, right, top, bottom) fractions of the window to fit
        the model in (the window of ``--show`` keeps its panels' area free).
        """
        ps = self.ps
        self._last_frame = dict(elevation=elevation, azimuth=azimuth, zoom=zoom, focus=focus, direction=direction)
        if focus is not None:
            pts = np.atleast_2d(np.asarray(focus, float)) + self.offset(0)
        elif self._extent:
            pts = np.vstack(self._extent)
        else:
            return
        el0, az0 = getattr(self, "_view", (25.0, None))
        view, cam_right, cam_up, up = self._basis(el0 if elevation is None else elevation,
                                                  az0 if azimuth is None else azimuth, direction)
        center = 0.5 * (pts.min(axis=0) + pts.max(axis=0))
        rel = pts - center
        u, w, d = rel @ cam_right, rel @ cam_up, rel @ view
        center = center + 0.5 * (u.max() + u.min()) * cam_right + 0.5 * (w.max() + w.min()) * cam_up
        half_w, half_h = 0.5 * (u.max() - u.min()), 0.5 * (w.max() - w.min())
        # several panels: a narrow field of view (a far camera), so every copy is seen from
        # nearly the same angle
        fov_deg = 45.0 if self._n_panels == 1 else 16.0
        ps.set_vertical_fov_degrees(fov_deg)
        fov_v = math.radians(fov_deg)
        aspect = self.size[0] / self.size[1]
        tan_v = math.tan(fov_v / 2.0)
        tan_h = tan_v * aspect
        left, right, top, bottom = region
        dist = max(half_w / (tan_h * (right - left)), half_h / (tan_v * (bottom - top))) * 1.08 / zoom + d.max()
        # move the camera sideways so that the model's centre falls on the region's centre
        shift = (left + right - 1.0) * tan_h * cam_right + (1.0 - top - bottom) * tan_v * cam_up
        eye = center + dist * (view - shift)
        ps.set_view_projection_mode("perspective")
        ps.look_at_dir(eye, eye - dist * view, up)

    def window_region(self) -> tuple:
        """The (left, right, top, bottom) fractions of the ``--show`` window that no panel covers."""
        w, h = self.size
        left = WINDOW_MARGIN / w
        right = max(left + 0.2, 1.0 - (RIGHT_PANE_WIDTH + 2 * WINDOW_MARGIN) / w)
        top = min(0.5, LEFT_PANELS_HEIGHT / h)
        return (left, right, top, 1.0 - WINDOW_MARGIN / h)

    def _screen(self, world) -> tuple | None:
        """Pixel coordinates of a world point (None when behind the camera)."""
        V = np.asarray(self.ps.get_camera_view_matrix(), float)
        p = V @ np.append(world, 1.0)
        if p[2] >= 0:
            return None
        w, h = self.ps.get_window_size()
        f = 1.0 / math.tan(math.radians(self.ps.get_view_camera_parameters().get_fov_vertical_deg()) / 2)
        x_ndc = f / (w / h) * p[0] / -p[2]
        y_ndc = f * p[1] / -p[2]
        return ((x_ndc + 1.0) * 0.5 * w, (1.0 - y_ndc) * 0.5 * h)

    # ----------------------------------------------------------- GUI and output
    def set_gui(self, build) -> None:
        """``build()`` is called every frame of the window to draw ImGui widgets."""
        self._gui = build

    def _callback(self) -> None:
        if self._labels:
            psim = self.psim
            draw = psim.GetForegroundDrawList()
            font = psim.GetFont()
            size = max(14.0, self.size[1] / 40.0)
            for world, text, color in self._labels:
                xy = self._screen(world)
                if xy is None:
                    continue
                tw = len(text) * size * 0.5
                pos = (xy[0] - tw / 2, xy[1] - size / 2)
                draw.AddRectFilled((pos[0] - 3, pos[1] - 1), (pos[0] + tw + 3, pos[1] + size + 1),
                                   psim.GetColorU32((1.0, 1.0, 1.0, 0.8)), 3.0)
                draw.AddText(font, size, pos, psim.GetColorU32((*color, 1.0)), text)
        if self._collapse_panels:
            # fold polyscope's "Structures" panel once it exists (after the first frame)
            self._collapse_panels -= 1
            if self._collapse_panels == 0:
                self.psim.SetWindowCollapsed("Structures", True)
        if self._gui is not None and not self._capturing:
            self._gui()

    def screenshot(self, path) -> Path:
        """Write the scene to ``path`` (PNG), labels included, no GUI panels."""
        ps = self.ps
        path = Path(path)
        if path.parent and not path.parent.exists():
            path.parent.mkdir(parents=True, exist_ok=True)
        if path.suffix.lower() != ".png":
            raise ValueError(f"--screenshot {path}: pictures are written as PNG (use a .png name)")
        self._capturing = True
        ps.set_build_default_gui_panels(False)
        ps.set_open_imgui_window_for_user_callback(False)
        try:
            ps.screenshot(str(path), transparent_bg=False, include_UI=bool(self._labels))
        finally:
            self._capturing = False
            ps.set_build_default_gui_panels(True)
            ps.set_open_imgui_window_for_user_callback(True)
        if not path.exists():
            raise RenderError(f"polyscope did not write {path}")
        return path

    def finish(self, args, default_png: str, quiet_name: bool = False):
        """After registering everything: open the window (``--show``) or write the PNG.

        Returns the path of the picture written, or None.
        """
        frames = getattr(args, "frames", None)
        if args.show and (not self.headless or frames):
            self.log.info("opening the polyscope window (close it to exit)")
            self.ps.set_right_gui_pane_width(RIGHT_PANE_WIDTH)
            self._collapse_panels = 2
            if self._last_frame is not None:
                self.frame(**self._last_frame, region=self.window_region())
            if frames:
                self.ps.show(int(frames))
            else:
                self.ps.show()
            if not getattr(args, "screenshot", None):
                return None
        elif args.show:
            why = (f"no window could open on DISPLAY={os.environ.get('DISPLAY') or os.environ.get('WAYLAND_DISPLAY')}"
                   " (polyscope fell back to headless EGL; -vv shows why)" if has_display()
                   else "no display available (DISPLAY is not set)")
            if getattr(args, "no_screenshot", False):
                self.log.warn(f"{why}: no window can open, and --no-screenshot asks for no picture")
                return None
            where = args.screenshot or default_png
            self.log.warn(f"{why}: rendering headless to {where} instead")
        if getattr(args, "no_screenshot", False):
            return None
        path = self.screenshot(args.screenshot or default_png)
        if not quiet_name:
            self.log.info(f"wrote {path} ({self.size[0]}x{self.size[1]})")
        return path
