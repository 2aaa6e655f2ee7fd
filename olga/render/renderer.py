"""The one renderer: draws a character's current deformed vertices into the current GL context.

The renderer never creates a context; the views (:mod:`olga.render.offscreen`,
:mod:`olga.render.tkview`) do, make it current and then call :meth:`Renderer.draw`.  It needs
OpenGL 3.3 (core or compatibility profile).

Buffers: positions and normals live in two ``GL_DYNAMIC_DRAW`` vertex buffers allocated once and
refreshed with ``glBufferSubData`` by :meth:`Renderer.update`.  Materials (part colour x vertex
colour, highlight shape) are baked into static per-vertex attributes, and the index buffer,
uploaded once, holds the one-sided parts then the two-sided ones, so each pass is one draw call
per group (per run of the clusters drawn when some are hidden or outside the view), not one
per part.  Big meshes are cut into clusters of nearby triangles (:data:`CLUSTER_FROM`).

Look: cartoon shading in linear light, written out sRGB-encoded (part colours are glTF
``baseColorFactor``, linear); an inverted-hull outline; back faces culled except on two-sided
parts.  Conventions: millimetres, +Y up; arrays ``vertices (n, 3) float32``,
``normals (n, 3) float32``.

Only ``raw`` PyOpenGL entry points are used where PyOpenGL would otherwise keep per-context
bookkeeping (``glVertexAttribPointer``, ``glDrawElements``): under PyOpenGL's GLX platform an
EGL context is invisible to that bookkeeping, and the same renderer must draw in both.
"""

from __future__ import annotations

import ctypes
import sys
import threading
from importlib import resources

import numpy as np
from OpenGL import GL
from OpenGL.raw.GL.VERSION.GL_1_1 import glDrawArrays as _draw_arrays
from OpenGL.raw.GL.VERSION.GL_1_1 import glDrawElements as _draw_elements
from OpenGL.raw.GL.VERSION.GL_2_0 import glVertexAttribPointer as _attrib_pointer

from olga.errors import OlgaError
from olga.render import detail as lod
from olga.render import scene
from olga.render.camera import Camera
from olga.render.framebuffer import Framebuffer  # also imported from here, its first home
from olga.render.partial import KeptPicture

#: key light, eye space, towards the light: from the upper left, in front
KEY_LIGHT = np.array([-0.60, 0.55, 0.58], dtype=np.float32) / np.linalg.norm([-0.60, 0.55, 0.58])
#: eye space +Z, towards the viewer
_EYE_Z = np.array([0, 0, 1], np.float32)
#: Blinn half vector of the key light and a viewer straight ahead (the highlight and rim take
#: the view direction as eye-space +Z: cheaper, and the same within the 15 degrees of the fov)
HALF_VECTOR = (KEY_LIGHT + _EYE_Z) / np.linalg.norm(KEY_LIGHT + _EYE_Z)


#: triangles per cluster (:func:`olga.render.scene.clustered_layout`) ...
CLUSTER_TRIANGLES = 256
#: ... for meshes of at least this many triangles; smaller ones get one cluster per part: for
#: Olga (24,927 triangles) clusters made the drawing of only what changed slower (issuing 4.7
#: against 3.9 ms a frame: more boxes and draw calls than triangles saved)
CLUSTER_FROM = 50_000


#: meshes of at least this many triangles get a level of detail (:mod:`olga.render.detail`)
#: besides the full mesh; smaller ones (Olga, 24,927) are always drawn whole
DETAIL_FROM = CLUSTER_FROM


class _Mesh:
    """What one level draws: its layout (:class:`~olga.render.scene.MeshLayout`: its own GPU
    vertices, gathered from the character's), its vertex array and buffers, the cluster
    boxes' vertex lists, and ``level`` (the :class:`~olga.render.detail.Level`, None for the
    full mesh).  ``uploaded``: the positions and normals in its buffers, in its GPU order
    (None: not yet those of the renderer's current vertices)."""

    def __init__(self, layout: scene.MeshLayout, level: lod.Level | None):
        self.layout, self.level = layout, level
        self.indices = scene.vertex_cache_order(layout.triangles, layout.clusters)
        if self.indices.size and int(self.indices.max()) >= layout.n_gpu:
            raise OlgaError(f"the triangles index vertex {int(self.indices.max())} but the "
                            f"mesh has {layout.n_gpu} vertices")
        self.bounds_index, self.bounds_offsets = scene.cluster_vertices(
            layout.triangles, layout.clusters)
        self.one_sided_clusters = layout.clusters[:, 0] < layout.n_one_sided
        self.vao = self.index_buffer = self.position_buffer = self.normal_buffer = 0
        self.buffers: list[int] = []
        self.uploaded: tuple[np.ndarray, np.ndarray] | None = None
        #: moved vertices -> their triangles' vertices (:mod:`olga.render.partial`)
        self.damage_regions: dict[bytes, np.ndarray] = {}

    @property
    def name(self) -> str:
        """``"full"`` (every triangle) or ``"detail"`` (the level of detail)."""
        return "full" if self.level is None else "detail"


def _shader_source(name: str) -> str:
    return resources.files("olga.render").joinpath("shaders", name).read_text(encoding="utf-8")


def _compile(vertex: str, fragment: str) -> int:
    """Link the program of two shader files of ``olga/render/shaders``."""
    program = GL.glCreateProgram()
    shaders = []
    for name, kind in ((vertex, GL.GL_VERTEX_SHADER), (fragment, GL.GL_FRAGMENT_SHADER)):
        shader = GL.glCreateShader(kind)
        GL.glShaderSource(shader, _shader_source(name))
        GL.glCompileShader(shader)
        if not GL.glGetShaderiv(shader, GL.GL_COMPILE_STATUS):
            log = GL.glGetShaderInfoLog(shader).decode(errors="replace")
            raise OlgaError(f"shader olga/render/shaders/{name} does not compile: {log}")
        GL.glAttachShader(program, shader)
        shaders.append(shader)
    GL.glLinkProgram(program)
    for shader in shaders:
        GL.glDetachShader(program, shader)
        GL.glDeleteShader(shader)
    if not GL.glGetProgramiv(program, GL.GL_LINK_STATUS):
        log = GL.glGetProgramInfoLog(program).decode(errors="replace")
        raise OlgaError(f"shaders {vertex} + {fragment} do not link: {log}")
    return program


class _Program:
    """A linked program and its uniform locations."""

    def __init__(self, vertex: str, fragment: str, uniforms: tuple[str, ...]):
        self.id = _compile(vertex, fragment)
        self.loc = {name: GL.glGetUniformLocation(self.id, name) for name in uniforms}

    def release(self):
        GL.glDeleteProgram(self.id)


def _say(line: str) -> None:
    """A line for the user on stderr (a level of detail being made: it takes a while)."""
    print(line, file=sys.stderr)


def _srgb_rgba(rgba) -> tuple[float, float, float, float]:
    r, g, b = scene.srgb_encode(np.asarray(rgba[:3]))
    return float(r), float(g), float(b), float(rgba[3]) if len(rgba) > 3 else 1.0


class Renderer:
    """Draws one character.  Construct, update and draw with a GL context current.

    Parameters
    ----------
    character
        Anything with ``rest_vertices (n, 3)``, ``triangles (m, 3)``, ``parts`` (``name, first,
        count, color, two_sided``, optionally ``roughness``), optionally ``vertex_colors (n, 4)``.
    outline
        Draw the inverted-hull outline (``outline_width`` pixels at a 600-pixel-high view,
        scaled with the view height).
    background
        ``(top, bottom)`` linear RGB of the vertical background gradient, or one RGB for a flat
        clear colour (cheapest).
    frustum_cull
        Skip the clusters of triangles whose bounding box (of the current vertices, widened by
        the outline) lies wholly outside the view: they would give no pixel, so the image is
        the same and their vertices are not shaded (the body below the "face" preset's frame).
    cluster_triangles
        Cut each part into clusters of about this many triangles that lie close together
        (:func:`olga.render.scene.clustered_layout`; the GPU vertices are renumbered so that a
        cluster's own vertices are contiguous), so that the view test and a scissored draw of
        only what changed leave out clusters, not only whole parts.  0: one cluster per part;
        None (default): :data:`CLUSTER_TRIANGLES` for meshes of :data:`CLUSTER_FROM`
        triangles or more, else 0.
    background_last
        Draw the gradient after the opaque passes, at the far plane with ``GL_LEQUAL`` and no
        colour clear, so it is shaded only where nothing else was drawn (early depth test);
        the image is the same pixel for pixel.  False draws it first, over every pixel, as
        before (kept as the baseline of ``olga bench render``).
    detail
        ``"auto"``: a mesh of :data:`DETAIL_FROM` triangles or more also gets a level of
        detail (:func:`olga.render.detail.level_of_detail`: each part decimated, a subset of
        its vertices), drawn instead of the full mesh whenever its measured error projects to
        at most :data:`olga.render.detail.MAX_ERROR_PX` pixels of the view and no wireframe
        or overlay is shown; ``"full"``: every triangle, always.  None (default): the
        ``OLGA_DETAIL`` environment variable, else ``"auto"``.  The vertices, normals and
        everything read back from the renderer stay those of the full mesh.  A level not yet
        in the cache is made first (one line on stderr says so; about 35 s for the dense Olga)
        ...
    detail_in_background
        ... or, if True (the window's views), on a thread of its own while every triangle is
        drawn; the first draw after it is ready uploads it and uses it from then on.
    """

    def __init__(self, character, *, outline: bool = True, outline_width: float = 2.0,
                 background=((0.80, 0.84, 0.90), (0.46, 0.50, 0.58)),
                 background_last: bool = True, frustum_cull: bool = True,
                 cluster_triangles: int | None = None, detail: str | None = None,
                 detail_in_background: bool = False):
        self.character = character
        self.n = len(character.rest_vertices)
        self.detail = lod.default_detail() if detail is None else lod.check_detail(detail)
        rest = scene.checked_vertices(character.rest_vertices, self.n, "rest vertices")
        base = scene.mesh_layout(character)
        if cluster_triangles is None:
            big = len(base.triangles) >= CLUSTER_FROM
            cluster_triangles = CLUSTER_TRIANGLES if big else 0
        layout = base
        if cluster_triangles > 0:
            layout = scene.clustered_layout(base, base.gather(rest), cluster_triangles)
        self.layout = layout
        self._meshes = [_Mesh(layout, None)]
        self._base, self._cluster_size, self._rest = base, cluster_triangles, rest
        #: a level being made on its own thread: ``[level or exception]`` once it is done
        self._level_made: list = []
        self._level_thread: threading.Thread | None = None
        if self.detail == "auto" and len(base.triangles) >= DETAIL_FROM:
            maker = lod.LevelMaker(base, character, lod.TOLERANCE)
            level = maker.cached()
            if level is None and detail_in_background:
                _say(maker.notice("every triangle is drawn until then"))
                self._level_thread = threading.Thread(
                    target=self._make_level, args=(maker,), daemon=True,
                    name="olga-level-of-detail")
                self._level_thread.start()
            elif level is None:
                _say(maker.notice("drawing waits for it"))
                level = maker.make(_say)
            if level is not None:
                self._meshes.append(self._level_mesh(level))
        self._mesh = self._meshes[0]
        self.ranges = self.layout.parts
        self.outline = outline
        self.outline_width = float(outline_width)
        self.background = background
        self.background_last = bool(background_last)
        self.frustum_cull = bool(frustum_cull)
        self.wireframe = False
        self._visible = {r.name: True for r in self.ranges}
        self._spans: tuple | None = None  # (one-sided, two-sided) spans of the visible parts
        self._markers = np.zeros((0, 8), dtype=np.float32)
        self._marker_capacity = 0
        self._overlay_on = False
        #: (array or None,) waiting for the next draw
        self._pending_overlay: tuple[np.ndarray | None] | None = None
        self._markers_dirty = False
        self._released = False
        self.vertices = rest
        normals_of = getattr(character, "normals", None)
        self.normals = (
            scene.checked_vertices(normals_of(self.vertices), self.n, "normals")
            if callable(normals_of) else np.tile(_EYE_Z, (self.n, 1))
        )
        #: the positions and normals in the buffers, in GPU vertex order (what the part boxes
        #: and a kept picture are made of; set by :meth:`update`)
        for mesh in self._meshes:
            mesh.uploaded = (mesh.layout.gather(self.vertices), mesh.layout.gather(self.normals))
        self._clusters = layout.clusters
        self._cluster_bounds: np.ndarray | None = None  # (clusters, 2, 3), current positions
        #: clusters left out of the last draw ``(k,) bool``, and the parts left out whole
        self._cluster_culled = np.zeros(len(layout.clusters), dtype=bool)
        self._culled: tuple = ()
        self._box: np.ndarray | None = None  # (2, 3): the box of the positions uploaded
        #: settings changed so far (wireframe, visibility, overlay, markers): part of what a
        #: kept picture was drawn with
        self._settings = 0
        #: the picture the target holds, if the last draw kept it
        self._picture: KeptPicture | None = None
        #: the rectangle the last draw covered, ``(x, y, w, h)`` window pixels (y up); None
        #: when nothing had changed
        self.drawn_rect: tuple[int, int, int, int] | None = None
        self._create_gl()

    def _level_mesh(self, level: lod.Level) -> _Mesh:
        coarse = scene.level_layout(self._base, level.triangles, level.counts)
        if self._cluster_size > 0:
            coarse = scene.clustered_layout(coarse, coarse.gather(self._rest), self._cluster_size)
        return _Mesh(coarse, level)

    def _make_level(self, maker: lod.LevelMaker) -> None:
        """On the level's own thread: make it (numpy only, no GL) and hand it over."""
        try:
            self._level_made.append(maker.make(_say))
        except Exception as exc:  # noqa: BLE001  (reported by the next draw, which goes on)
            self._level_made.append(exc)

    def _take_level(self) -> None:
        """A level made on its own thread, once ready: its buffers made (the context is
        current in :meth:`draw`) and drawn from then on; an error is said and every triangle
        drawn."""
        if self._level_thread is None or not self._level_made:
            return
        made = self._level_made.pop()
        self._level_thread = None
        if isinstance(made, Exception):
            _say(f"olga: the level of detail could not be made ({type(made).__name__}: {made});"
                 " drawing every triangle")
            return
        mesh = self._level_mesh(made)
        mesh.uploaded = (mesh.layout.gather(self.vertices), mesh.layout.gather(self.normals))
        self._mesh_buffers(mesh)
        self._meshes.append(mesh)

    # ------------------------------------------------------------------ GL setup

    def _create_gl(self):
        self.mesh_program = _Program(
            "mesh.vert", "mesh.frag", ("u_view", "u_projection", "u_light", "u_half"),
        )
        self.line_program = _Program(
            "line.vert", "line.frag",
            ("u_view", "u_projection", "u_viewport", "u_width", "u_color", "u_shade"),
        )
        self.marker_program = _Program(
            "marker.vert", "marker.frag", ("u_view", "u_projection", "u_scale"),
        )
        self.background_program = _Program(
            "background.vert", "background.frag", ("u_top", "u_bottom"),
        )
        for mesh in self._meshes:  # a vertex array of its own for each level
            self._mesh_buffers(mesh)
        full = self._meshes[0]
        self.vao, self.index_buffer = full.vao, full.index_buffer
        self.position_buffer, self.normal_buffer = full.position_buffer, full.normal_buffer
        #: the overlay is drawn on the full mesh only (a level is never drawn with one)
        self.overlay_buffer = full.buffers[3]

        self.marker_vao = GL.glGenVertexArrays(1)
        self.marker_buffer = GL.glGenBuffers(1)
        GL.glBindVertexArray(self.marker_vao)
        GL.glBindBuffer(GL.GL_ARRAY_BUFFER, self.marker_buffer)
        GL.glBufferData(GL.GL_ARRAY_BUFFER, 32, None, GL.GL_DYNAMIC_DRAW)
        for location, size, offset in ((0, 3, 0), (1, 4, 12), (2, 1, 28)):
            _attrib_pointer(location, size, GL.GL_FLOAT, GL.GL_FALSE, 32, ctypes.c_void_p(offset))
            GL.glEnableVertexAttribArray(location)
        GL.glBindVertexArray(0)
        self.empty_vao = GL.glGenVertexArrays(1)  # the background triangle has no attributes
        GL.glBindBuffer(GL.GL_ARRAY_BUFFER, 0)

    def _mesh_buffers(self, mesh: _Mesh) -> None:
        """The vertex array of ``mesh``: positions, normals, colours, overlay (off), materials
        and its triangles."""
        layout = mesh.layout
        assert mesh.uploaded is not None
        mesh.vao = GL.glGenVertexArrays(1)
        GL.glBindVertexArray(mesh.vao)
        mesh.position_buffer = self._vertex_buffer(0, 3, mesh.uploaded[0], GL.GL_DYNAMIC_DRAW)
        mesh.normal_buffer = self._vertex_buffer(1, 3, mesh.uploaded[1], GL.GL_DYNAMIC_DRAW)
        colors = self._vertex_buffer(2, 4, layout.colors, GL.GL_STATIC_DRAW)
        overlay = self._vertex_buffer(
            3, 4, np.zeros((layout.n_gpu, 4), dtype=np.float32), GL.GL_DYNAMIC_DRAW)
        GL.glDisableVertexAttribArray(3)
        GL.glVertexAttrib4f(3, 0.0, 0.0, 0.0, 0.0)
        materials = self._vertex_buffer(4, 4, layout.materials, GL.GL_STATIC_DRAW)
        mesh.index_buffer = GL.glGenBuffers(1)
        GL.glBindBuffer(GL.GL_ELEMENT_ARRAY_BUFFER, mesh.index_buffer)
        GL.glBufferData(GL.GL_ELEMENT_ARRAY_BUFFER, max(mesh.indices.nbytes, 4), mesh.indices,
                        GL.GL_STATIC_DRAW)
        GL.glBindVertexArray(0)
        mesh.buffers = [mesh.position_buffer, mesh.normal_buffer, colors, overlay, materials,
                        mesh.index_buffer]

    def _vertex_buffer(self, location: int, size: int, data: np.ndarray, usage) -> int:
        buffer = GL.glGenBuffers(1)
        GL.glBindBuffer(GL.GL_ARRAY_BUFFER, buffer)
        GL.glBufferData(GL.GL_ARRAY_BUFFER, max(data.nbytes, 4), data, usage)
        _attrib_pointer(location, size, GL.GL_FLOAT, GL.GL_FALSE, 0, ctypes.c_void_p(0))
        GL.glEnableVertexAttribArray(location)
        return buffer

    def release(self) -> None:
        """Delete the GL objects (the context that made them must be current).  Idempotent."""
        if self._released:
            return
        self._released = True
        buffers = [self.marker_buffer, *(b for mesh in self._meshes for b in mesh.buffers)]
        GL.glDeleteBuffers(len(buffers), buffers)
        arrays = [self.marker_vao, self.empty_vao, *(mesh.vao for mesh in self._meshes)]
        GL.glDeleteVertexArrays(len(arrays), arrays)
        for program in (self.mesh_program, self.line_program, self.marker_program,
                        self.background_program):
            program.release()

    # ------------------------------------------------------------------ state

    def update(self, vertices: np.ndarray, normals: np.ndarray) -> None:
        """Upload the current ``vertices (n, 3)`` and ``normals (n, 3)`` (float32, copied into
        the existing buffers with ``glBufferSubData``): into those of the level drawn last; a
        draw that chooses another level uploads into its buffers first."""
        self._check_alive()
        self.vertices = scene.checked_vertices(vertices, self.n)
        self.normals = scene.checked_vertices(normals, self.n, "normals")
        self._cluster_bounds = None
        self._box = None
        for mesh in self._meshes:
            mesh.uploaded = None
        self._upload(self._mesh)

    def _upload(self, mesh: _Mesh) -> None:
        """The current vertices and normals into ``mesh``'s buffers, in its GPU order."""
        positions = mesh.layout.gather(self.vertices)
        directions = mesh.layout.gather(self.normals)
        mesh.uploaded = (positions, directions)
        GL.glBindBuffer(GL.GL_ARRAY_BUFFER, mesh.position_buffer)
        GL.glBufferSubData(GL.GL_ARRAY_BUFFER, 0, positions.nbytes, positions)
        GL.glBindBuffer(GL.GL_ARRAY_BUFFER, mesh.normal_buffer)
        GL.glBufferSubData(GL.GL_ARRAY_BUFFER, 0, directions.nbytes, directions)
        GL.glBindBuffer(GL.GL_ARRAY_BUFFER, 0)

    @property
    def _uploaded(self) -> tuple[np.ndarray, np.ndarray]:
        """The positions and normals in the buffers of the level drawn, in its GPU vertex
        order (what the cluster boxes and a kept picture are made of)."""
        uploaded = self._mesh.uploaded
        assert uploaded is not None, "draw() uploads the level it chooses"
        return uploaded

    def set_wireframe(self, on: bool) -> None:
        """Draw the triangle edges over the shaded surface."""
        self.wireframe = bool(on)
        self._settings += 1

    def set_part_visible(self, name: str, visible: bool) -> None:
        if name not in self._visible:
            raise OlgaError(
                f"no part {name!r} to show or hide: the parts are {', '.join(self._visible)}"
            )
        self._visible[name] = bool(visible)
        self._spans = None
        self._settings += 1

    def part_visible(self, name: str) -> bool:
        return self._visible[name]

    def set_overlay_colors(self, rgba) -> None:
        """Per-vertex overlay ``(n, 4)`` linear RGBA (alpha = how much it hides the material),
        ``(n, 3)``, or ``(n,)`` weights shown as a heat map; ``None`` removes the overlay.
        Checked now, uploaded by the next :meth:`draw` (so it may be called with no context
        current)."""
        self._check_alive()
        self._pending_overlay = (None if rgba is None else scene.overlay_array(rgba, self.n),)
        self._settings += 1

    def set_markers(self, markers) -> None:
        """Point markers ``[(xyz, rgba, size_px), ...]`` drawn over the mesh (``[]`` clears).
        Checked now, uploaded by the next :meth:`draw`."""
        self._check_alive()
        self._markers = scene.marker_array(markers)
        self._markers_dirty = True
        self._settings += 1

    def _upload_pending(self) -> None:
        if self._pending_overlay is not None:
            (data,) = self._pending_overlay
            self._pending_overlay = None
            GL.glBindVertexArray(self.vao)
            if data is None:
                GL.glDisableVertexAttribArray(3)
                GL.glVertexAttrib4f(3, 0.0, 0.0, 0.0, 0.0)
            else:
                data = self.layout.gather(data)
                GL.glBindBuffer(GL.GL_ARRAY_BUFFER, self.overlay_buffer)
                GL.glBufferSubData(GL.GL_ARRAY_BUFFER, 0, data.nbytes, data)
                GL.glBindBuffer(GL.GL_ARRAY_BUFFER, 0)
                GL.glEnableVertexAttribArray(3)
            GL.glBindVertexArray(0)
            self._overlay_on = data is not None
        if self._markers_dirty and len(self._markers):
            GL.glBindBuffer(GL.GL_ARRAY_BUFFER, self.marker_buffer)
            if len(self._markers) > self._marker_capacity:
                self._marker_capacity = max(16, 2 * len(self._markers))
                GL.glBufferData(GL.GL_ARRAY_BUFFER, self._marker_capacity * 32, None,
                                GL.GL_DYNAMIC_DRAW)
            GL.glBufferSubData(GL.GL_ARRAY_BUFFER, 0, self._markers.nbytes, self._markers)
            GL.glBindBuffer(GL.GL_ARRAY_BUFFER, 0)
        self._markers_dirty = False

    def _check_alive(self):
        if self._released:
            raise OlgaError("this renderer was released; make a new Renderer(character)")

    # ------------------------------------------------------------------ drawing

    def draw(self, camera: Camera, width: int, height: int, *, scale: float = 1.0,
             keep_picture: bool = False, changes_only: bool = False
             ) -> tuple[int, int, int, int] | None:
        """Clear and draw the character into the bound framebuffer, a ``width x height``
        viewport at the origin.  ``scale``: device pixels per logical pixel (outline width and
        marker sizes follow it).

        ``keep_picture``: the caller keeps the target's picture for the next draw (a video
        export's framebuffer): the renderer remembers what it drew (the camera, the size, the
        settings, the positions and normals).  ``changes_only``: the bound target still holds
        that kept picture; only the rectangle that the vertices and normals changed since then
        can differ (every triangle with a moved corner, before and after, widened by the
        outline's push and two pixels), so only it is cleared and drawn, scissored; parts
        wholly outside it are skipped.  Every pixel is the one a full draw gives.  A full draw
        is made whenever that cannot be known (no kept picture, another camera, size or
        setting, a moved vertex behind the eye).  Returns the rectangle drawn, ``(x, y, w, h)``
        in window pixels (y up), or None when nothing changed (nothing is drawn); also in
        :attr:`drawn_rect`.
        """
        self._check_alive()
        self._upload_pending()
        self._take_level()
        width, height = max(int(width), 1), max(int(height), 1)
        view = camera.view_matrix()
        projection = camera.projection_matrix(width / height)
        self._use(self._choose_mesh(camera, view, height))
        if self._mesh.uploaded is None:
            self._upload(self._mesh)
        drawn_with = (view.tobytes(), projection.tobytes(), width, height, float(scale),
                      self._settings, self._mesh.name)
        rect = self._changed_rect(drawn_with, view, projection, width, height, scale) \
            if changes_only else None
        self._picture = None
        if keep_picture:
            self._picture = KeptPicture(drawn_with, *self._uploaded)
        if rect is not None and rect[2] * rect[3] == 0:
            self.drawn_rect = None
            return None
        whole = (0, 0, width, height)
        part = rect if rect is not None and rect != whole else None
        GL.glViewport(0, 0, width, height)
        if part is not None:
            GL.glEnable(GL.GL_SCISSOR_TEST)
            GL.glScissor(*part)
        try:
            self._draw_all(view, projection, width, height, scale, part)
        finally:
            if part is not None:
                GL.glDisable(GL.GL_SCISSOR_TEST)
        self.drawn_rect = whole if part is None else part
        return self.drawn_rect

    def _changed_rect(self, drawn_with, view, projection, width, height, scale
                      ) -> tuple[int, int, int, int] | None:
        """What :meth:`draw` with ``changes_only`` draws (:mod:`olga.render.partial`): None
        everything, else ``(x, y, w, h)``, empty when nothing changed."""
        if self._picture is None:
            return None
        clip_from_world = np.asarray(projection, np.float64) @ np.asarray(view, np.float64)
        return self._picture.changed_rect(
            drawn_with, *self._uploaded, self._mesh.indices,
            self._mesh.damage_regions, clip_from_world, width, height,
            self._outline_px(height, scale) + 2.0)

    def _draw_all(self, view, projection, width, height, scale, rect) -> None:
        GL.glDepthMask(GL.GL_TRUE)
        GL.glColorMask(GL.GL_TRUE, GL.GL_TRUE, GL.GL_TRUE, GL.GL_TRUE)
        gradient = np.shape(self.background) != (3,)
        behind = gradient and self.background_last
        if behind:
            # every pixel is written below (the character or the gradient): depth only
            GL.glClear(GL.GL_DEPTH_BUFFER_BIT)
        else:
            self._draw_background()
        GL.glEnable(GL.GL_DEPTH_TEST)
        GL.glDepthFunc(GL.GL_LESS)
        GL.glFrontFace(GL.GL_CCW)
        GL.glCullFace(GL.GL_BACK)
        GL.glDisable(GL.GL_BLEND)
        culled = (self._outside_view(view, projection, width, height, scale, rect)
                  if self.frustum_cull or rect is not None
                  else np.zeros(len(self._clusters), dtype=bool))
        if self._spans is None or not np.array_equal(culled, self._cluster_culled):
            parts = self._mesh.layout.cluster_parts
            shown = np.array([self._visible[r.name] for r in self.ranges], dtype=bool)
            keep = ~culled & shown[parts]
            one = self._mesh.one_sided_clusters
            self._spans = (scene.cluster_spans(self._clusters, keep & one),
                           scene.cluster_spans(self._clusters, keep & ~one))
            self._cluster_culled = culled
            total = np.bincount(parts, minlength=len(self.ranges))
            left_out = np.bincount(parts[culled], minlength=len(self.ranges))
            self._culled = tuple(int(i) for i in np.flatnonzero((left_out == total) & (total > 0)))
        one_sided, two_sided = self._spans

        GL.glBindVertexArray(self._mesh.vao)
        self._draw_lit(one_sided, two_sided, view, projection)
        if self.outline and one_sided:
            self._draw_outline(one_sided, view, projection, width, height, scale)
        if behind:
            self._draw_background_behind()
            GL.glBindVertexArray(self._mesh.vao)
        if self.wireframe:
            self._draw_wireframe(one_sided, two_sided, view, projection, width, height)
        GL.glBindVertexArray(0)
        if len(self._markers):
            self._draw_markers(view, projection, scale)
        GL.glUseProgram(0)

    def _choose_mesh(self, camera: Camera, view: np.ndarray, height: int) -> _Mesh:
        """The level to draw: the coarsest whose error projects to at most
        :data:`~olga.render.detail.MAX_ERROR_PX` pixels at the nearest point of the box of the
        current positions (infinite when the eye is inside it: a close-up), the full mesh
        with a wireframe or an overlay (the editor's views of the mesh itself).  A level not
        drawn last is taken only at :data:`~olga.render.detail.RETURN_SHARE` of that, so that
        a view near the limit does not switch levels frame after frame (each switch redraws
        the whole kept picture and moves a few pixels); the error drawn stays within it."""
        if len(self._meshes) == 1 or self.wireframe or self._overlay_on \
                or self._pending_overlay is not None and self._pending_overlay[0] is not None:
            return self._meshes[0]
        if self._box is None:
            v = self.vertices  # per column: ``min(axis=0)`` of (n, 3) rows is 25x slower
            self._box = np.array([[v[:, k].min() for k in range(3)],
                                  [v[:, k].max() for k in range(3)]])
        nearest = lod.nearest_depth(self._box, view)
        for mesh in reversed(self._meshes[1:]):
            level = mesh.level
            limit = lod.MAX_ERROR_PX * (1.0 if mesh is self._mesh else lod.RETURN_SHARE)
            if level is not None and level.projected_error(camera, height, nearest) <= limit:
                return mesh
        return self._meshes[0]

    def _use(self, mesh: _Mesh) -> None:
        """Make ``mesh`` the one drawn: its vertex array, its clusters."""
        if mesh is self._mesh:
            return
        self._mesh = mesh
        self._clusters = mesh.layout.clusters
        self._cluster_bounds = None
        self._cluster_culled = np.zeros(len(self._clusters), dtype=bool)
        self._spans = None

    @property
    def drawn_detail(self) -> str:
        """The level the last draw used: ``"full"`` or ``"detail"`` (the level of detail)."""
        return self._mesh.name

    @property
    def drawn_parts(self) -> list[scene.DrawRange]:
        """The parts as the last draw drew them (of the level of detail, or :attr:`ranges`):
        ``first, count`` in its triangles."""
        return self._mesh.layout.parts

    @property
    def detail_level(self) -> lod.Level | None:
        """The level of detail this renderer may draw (None: the full mesh only)."""
        return self._meshes[-1].level

    @property
    def culled_triangles(self) -> int:
        """How many triangles the last draw left out (their clusters lay outside the view or
        the scissored rectangle; hidden parts not counted)."""
        return int(self._clusters[self._cluster_culled, 1].sum())

    def _bounds(self) -> np.ndarray:
        """``(clusters, 2, 3)``: min and max corner of each cluster's box, of the positions
        last uploaded."""
        if self._cluster_bounds is None:
            mesh = self._mesh
            rows = np.take(self._uploaded[0], mesh.bounds_index, axis=0)
            lo = np.minimum.reduceat(rows, mesh.bounds_offsets, axis=0)
            hi = np.maximum.reduceat(rows, mesh.bounds_offsets, axis=0)
            self._cluster_bounds = np.stack([lo, hi], axis=1)
        return self._cluster_bounds

    def _outside_view(self, view, projection, width, height, scale, rect=None) -> np.ndarray:
        """``(clusters,) bool``: the clusters whose bounding box lies wholly on the outer side
        of one clip plane, the side planes widened by the outline's push (plus a pixel): a
        linear test in clip space, exact for any box, also one partly behind the camera.  With
        ``rect`` ``(x, y, w, h)`` (a scissored draw) the side planes are those of the
        rectangle."""
        if not len(self._clusters):
            return np.zeros(0, dtype=bool)
        b = self._bounds()
        corners = b[:, scene.BOX_CORNERS, np.arange(3)]  # (clusters, 8, 3)
        clip_from_world = (np.asarray(projection, np.float64) @ np.asarray(view, np.float64))
        clip = corners @ clip_from_world[:3, :3].T + clip_from_world[:3, 3]
        w = corners @ clip_from_world[3, :3] + clip_from_world[3, 3]
        push = 2.0 * (self._outline_px(height, scale) + 1.0)
        mx, my = 1.0 + push / width, 1.0 + push / height
        # the side planes in NDC: [-1, 1] widened by the push, or the rectangle's
        left, right, bottom, top = -mx, mx, -my, my
        if rect is not None:
            rx, ry, rw, rh = rect
            left = max(left, 2.0 * rx / width - 1.0 - push / width)
            right = min(right, 2.0 * (rx + rw) / width - 1.0 + push / width)
            bottom = max(bottom, 2.0 * ry / height - 1.0 - push / height)
            top = min(top, 2.0 * (ry + rh) / height - 1.0 + push / height)
        x, y, z = clip[..., 0], clip[..., 1], clip[..., 2]
        return ((x < left * w).all(1) | (x > right * w).all(1) | (y < bottom * w).all(1)
                | (y > top * w).all(1) | (z < -w).all(1) | (z > w).all(1))

    def _outline_px(self, height: int, scale: float) -> float:
        """How far the outline's hull pushes each vertex, in window pixels."""
        return self.outline_width * max(height / 600.0, 0.75 * scale)

    def _draw_background(self):
        bg = np.asarray(self.background, dtype=np.float64)
        if bg.shape == (3,):
            r, g, b, _ = _srgb_rgba(bg)
            GL.glClearColor(r, g, b, 1.0)
            GL.glClear(GL.GL_COLOR_BUFFER_BIT | GL.GL_DEPTH_BUFFER_BIT)
            return
        GL.glClear(GL.GL_DEPTH_BUFFER_BIT)
        p = self.background_program
        GL.glUseProgram(p.id)
        GL.glUniform3f(p.loc["u_top"], *_srgb_rgba(bg[0])[:3])
        GL.glUniform3f(p.loc["u_bottom"], *_srgb_rgba(bg[1])[:3])
        GL.glDisable(GL.GL_DEPTH_TEST)
        GL.glDisable(GL.GL_CULL_FACE)
        GL.glDepthMask(GL.GL_FALSE)
        GL.glBindVertexArray(self.empty_vao)
        _draw_arrays(GL.GL_TRIANGLES, 0, 3)
        GL.glDepthMask(GL.GL_TRUE)

    def _draw_background_behind(self):
        """The gradient where the depth buffer is still clear (far plane, ``GL_LEQUAL``): only
        the pixels no opaque pass covered are shaded."""
        bg = np.asarray(self.background, dtype=np.float64)
        p = self.background_program
        GL.glUseProgram(p.id)
        GL.glUniform3f(p.loc["u_top"], *_srgb_rgba(bg[0])[:3])
        GL.glUniform3f(p.loc["u_bottom"], *_srgb_rgba(bg[1])[:3])
        GL.glEnable(GL.GL_DEPTH_TEST)
        GL.glDepthFunc(GL.GL_LEQUAL)
        GL.glDisable(GL.GL_CULL_FACE)
        GL.glDepthMask(GL.GL_FALSE)
        GL.glBindVertexArray(self.empty_vao)
        _draw_arrays(GL.GL_TRIANGLES, 0, 3)
        GL.glDepthMask(GL.GL_TRUE)
        GL.glDepthFunc(GL.GL_LESS)
        GL.glEnable(GL.GL_CULL_FACE)

    @staticmethod
    def _elements(spans):
        for first, count in spans:
            _draw_elements(GL.GL_TRIANGLES, 3 * count, GL.GL_UNSIGNED_INT, ctypes.c_void_p(12 * first))

    def _draw_groups(self, one_sided, two_sided):
        """One-sided parts with back faces culled, then two-sided parts with none culled."""
        if one_sided:
            GL.glEnable(GL.GL_CULL_FACE)
            self._elements(one_sided)
        if two_sided:
            GL.glDisable(GL.GL_CULL_FACE)
            self._elements(two_sided)
            GL.glEnable(GL.GL_CULL_FACE)

    def _draw_lit(self, one_sided, two_sided, view, projection):
        p = self.mesh_program
        GL.glUseProgram(p.id)
        GL.glUniformMatrix4fv(p.loc["u_view"], 1, GL.GL_TRUE, view)
        GL.glUniformMatrix4fv(p.loc["u_projection"], 1, GL.GL_TRUE, projection)
        GL.glUniform3f(p.loc["u_light"], *KEY_LIGHT)
        GL.glUniform3f(p.loc["u_half"], *HALF_VECTOR)
        if self.wireframe:
            GL.glEnable(GL.GL_POLYGON_OFFSET_FILL)
            GL.glPolygonOffset(1.0, 1.0)
        self._draw_groups(one_sided, two_sided)
        GL.glDisable(GL.GL_POLYGON_OFFSET_FILL)

    def _line_uniforms(self, view, projection, width, height, line_width, color, shade):
        p = self.line_program
        GL.glUseProgram(p.id)
        GL.glUniformMatrix4fv(p.loc["u_view"], 1, GL.GL_TRUE, view)
        GL.glUniformMatrix4fv(p.loc["u_projection"], 1, GL.GL_TRUE, projection)
        GL.glUniform2f(p.loc["u_viewport"], float(width), float(height))
        GL.glUniform1f(p.loc["u_width"], float(line_width))
        GL.glUniform4f(p.loc["u_color"], *color)
        GL.glUniform1f(p.loc["u_shade"], float(shade))

    def _draw_outline(self, one_sided, view, projection, width, height, scale):
        line_width = self._outline_px(height, scale)
        # a dark shade (12 %) of each part's own colour
        self._line_uniforms(view, projection, width, height, line_width, (0, 0, 0, 1), 0.12)
        GL.glEnable(GL.GL_CULL_FACE)
        GL.glCullFace(GL.GL_FRONT)  # the hull's back faces show around the silhouette
        self._elements(one_sided)
        GL.glCullFace(GL.GL_BACK)

    def _draw_wireframe(self, one_sided, two_sided, view, projection, width, height):
        color = (*_srgb_rgba((0.0, 0.01, 0.04))[:3], 0.45)  # see-through, the shading shows
        self._line_uniforms(view, projection, width, height, 0.0, color, 0.0)
        GL.glEnable(GL.GL_BLEND)
        GL.glBlendFunc(GL.GL_SRC_ALPHA, GL.GL_ONE_MINUS_SRC_ALPHA)
        GL.glDepthMask(GL.GL_FALSE)
        GL.glPolygonMode(GL.GL_FRONT_AND_BACK, GL.GL_LINE)
        self._draw_groups(one_sided, two_sided)
        GL.glPolygonMode(GL.GL_FRONT_AND_BACK, GL.GL_FILL)
        GL.glDepthMask(GL.GL_TRUE)
        GL.glDisable(GL.GL_BLEND)

    def _draw_markers(self, view, projection, scale):
        p = self.marker_program
        GL.glUseProgram(p.id)
        GL.glUniformMatrix4fv(p.loc["u_view"], 1, GL.GL_TRUE, view)
        GL.glUniformMatrix4fv(p.loc["u_projection"], 1, GL.GL_TRUE, projection)
        GL.glUniform1f(p.loc["u_scale"], float(scale))
        GL.glEnable(GL.GL_PROGRAM_POINT_SIZE)
        GL.glDisable(GL.GL_DEPTH_TEST)
        GL.glEnable(GL.GL_BLEND)
        GL.glBlendFunc(GL.GL_SRC_ALPHA, GL.GL_ONE_MINUS_SRC_ALPHA)
        GL.glBindVertexArray(self.marker_vao)
        _draw_arrays(GL.GL_POINTS, 0, len(self._markers))
        GL.glBindVertexArray(0)
        GL.glDisable(GL.GL_BLEND)
        GL.glEnable(GL.GL_DEPTH_TEST)


def render_image(renderer: Renderer, camera: Camera, framebuffer: Framebuffer) -> np.ndarray:
    """Draw into ``framebuffer``, resolve and read back ``(h, w, 3) uint8`` (top row first)."""
    framebuffer.bind()
    renderer.draw(camera, framebuffer.width, framebuffer.height)
    framebuffer.resolve()
    return framebuffer.read()


def gl_info() -> dict:
    """Vendor, renderer and version strings of the current context."""
    def text(name):
        value = GL.glGetString(name)
        return value.decode(errors="replace") if value else ""

    return {"vendor": text(GL.GL_VENDOR), "renderer": text(GL.GL_RENDERER),
            "version": text(GL.GL_VERSION), "max_samples": int(GL.glGetIntegerv(GL.GL_MAX_SAMPLES))}
