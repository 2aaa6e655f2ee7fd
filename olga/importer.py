"""Import any static polygon model (OBJ, PLY, STL, OFF, glTF/GLB, ... through trimesh) as a
character without parameters, ready for the deformation editor.

What is kept: every mesh of a scene (with its scene transform) as a part, its material colour
(PBR base colour, or a Phong diffuse colour), vertex colours.  What cannot be kept is reported:
textures (their average colour is used instead), lines and points, non-triangle faces (they are
triangulated by trimesh), animation.

Units: Olga works in millimetres.  glTF files are in metres by definition, so they are scaled
by 1000; for other formats the numbers are taken as millimetres unless ``scale`` says otherwise.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from olga import charfile
from olga.build import CharacterBuilder
from olga.errors import CharacterFileError, OlgaError

if TYPE_CHECKING:
    import trimesh

FORMATS = (".obj", ".ply", ".stl", ".off", ".gltf", ".glb", ".dae", ".3mf")


@dataclass
class ImportReport:
    source: str
    parts: list[str] = field(default_factory=list)
    vertices: int = 0
    triangles: int = 0
    scale: float = 1.0
    notes: list[str] = field(default_factory=list)

    def lines(self) -> list[str]:
        out = [
            f"imported {self.source}: {self.vertices} vertices, {self.triangles} triangles, "
            f"{len(self.parts)} part(s): {', '.join(self.parts)}",
            f"scale: x{self.scale:g} to millimetres",
        ]
        out += [f"note: {n}" for n in self.notes]
        return out


def _face_colors_on_vertices(faces: np.ndarray, face_colors: np.ndarray,
                             n_vertices: int) -> NDArray[np.float32]:
    """``(n_vertices, 4) float32``: each vertex the mean of the colours of the faces that use
    it (``faces (m, 3)`` indices, ``face_colors (m, 4)``); 0 for a vertex no face uses."""
    acc = np.zeros((n_vertices, 4))
    cnt = np.zeros(n_vertices)
    for c in range(3):
        np.add.at(acc, faces[:, c], face_colors)
        np.add.at(cnt, faces[:, c], 1)
    return (acc / np.maximum(cnt, 1)[:, None]).astype(np.float32)


def _material_color(mesh: trimesh.Trimesh, notes: list[str], name: str
                    ) -> tuple[tuple[float, ...] | None, NDArray[np.float32] | None]:
    """(rgba linear color or None, ``(n, 4)`` vertex colours or None) of a trimesh mesh's
    visual; varying face colours become vertex colours."""
    from trimesh.visual import ColorVisuals

    visual = mesh.visual
    if isinstance(visual, ColorVisuals) and visual.kind == "vertex":
        colors = np.asarray(visual.vertex_colors, dtype=np.float32) / 255.0
        return None, colors
    if isinstance(visual, ColorVisuals) and visual.kind == "face":
        fc = np.asarray(visual.face_colors, dtype=np.float32) / 255.0
        if np.allclose(fc, fc[0], atol=1 / 255):
            return tuple(float(c) for c in fc[0]), None
        notes.append(f"{name}: face colours became vertex colours (averaged at shared vertices)")
        fc64 = np.asarray(visual.face_colors, dtype=np.float64) / 255.0
        return None, _face_colors_on_vertices(mesh.faces, fc64, len(mesh.vertices))
    material = getattr(visual, "material", None)
    if material is None:
        return None, None
    color = None
    base = getattr(material, "baseColorFactor", None)
    if base is not None:
        color = np.asarray(base, dtype=np.float32).reshape(-1)
        if color.max() > 1.0:
            color = color / 255.0
    elif getattr(material, "diffuse", None) is not None:
        color = np.asarray(material.diffuse, dtype=np.float32).reshape(-1) / 255.0
    has_texture = any(
        getattr(material, attr, None) is not None
        for attr in ("baseColorTexture", "image", "normalTexture")
    )
    if has_texture:
        image = getattr(material, "baseColorTexture", None) or getattr(material, "image", None)
        if image is not None:
            try:
                avg = np.asarray(image.convert("RGBA"), dtype=np.float32).reshape(-1, 4).mean(0) / 255
                color = avg if color is None else color * avg
            except Exception:  # an unreadable image: keep the factor alone
                pass
        notes.append(f"{name}: textures are not kept; their average colour is used")
    if color is None:
        return None, None
    if color.size == 3:
        color = np.append(color, 1.0)
    return tuple(float(np.clip(c, 0, 1)) for c in color[:4]), None


#: the largest input file read (bytes)
MAX_INPUT_BYTES = 2 << 30
#: the largest ``scale`` (and the smallest is its inverse)
MAX_SCALE = 1.0e6

_OBJ_FACE = re.compile(rb"^[ \t]*f[ \t]+(.*)$", re.MULTILINE)


def check_scale(scale) -> float:
    """A factor to millimetres: finite, positive, within 1e-6..1e6."""
    try:
        value = float(scale)
    except (TypeError, ValueError):
        raise OlgaError(f"--scale: expected a number, got {scale!r}") from None
    if not math.isfinite(value) or not 1.0 / MAX_SCALE <= value <= MAX_SCALE:
        raise OlgaError(f"--scale must be a finite factor within {1 / MAX_SCALE:g}.."
                        f"{MAX_SCALE:g}, got {scale!r}")
    return value


def _check_obj_faces(path: Path, data: bytes) -> None:
    """OBJ indices count from 1 (negative ones from the end): a 0 is invalid, and trimesh
    would silently read it as another vertex."""
    for m in _OBJ_FACE.finditer(data):
        for word in m[1].split():
            ref = word.split(b"/")[0]
            digits = ref.lstrip(b"+-")
            if digits and not digits.strip(b"0"):  # "0", "-0", "00"
                line = data.count(b"\n", 0, m.start()) + 1
                raise CharacterFileError(path, f"line {line}", f"face index {ref.decode(errors='replace')}: "
                                         "OBJ vertex indices start at 1 (0 is invalid)")


def import_mesh(path, scale: float | None = None, name: str | None = None):
    """Read ``path`` with trimesh and return ``(Character, ImportReport)``.

    Checked before anything is built: the scale, the file's size, finite coordinates within
    the character file's limits (``charfile.MAX_COORD`` mm after scaling), face indices in
    range (and no index 0 in an OBJ file)."""
    import trimesh

    path = Path(path)
    if scale is not None:
        scale = check_scale(scale)
    if not path.exists():
        raise CharacterFileError(path, "", "no such file")
    if not path.is_file():
        raise CharacterFileError(path, "", "not a file")
    size = path.stat().st_size
    if size > MAX_INPUT_BYTES:
        raise CharacterFileError(path, "", f"{size} bytes: larger than the {MAX_INPUT_BYTES} "
                                           "bytes olga import reads")
    suffix = path.suffix.lower()
    if suffix == ".obj":
        try:
            _check_obj_faces(path, path.read_bytes())
        except OSError as exc:
            raise CharacterFileError(path, "", f"cannot read: {exc.strerror or exc}") from None
    try:
        with np.errstate(all="ignore"):
            scene = trimesh.load(str(path), force="scene", process=False)
    except ImportError as exc:  # an optional reader of trimesh that is not installed
        raise CharacterFileError(path, "", f"cannot read it: trimesh needs {exc.name or exc} "
                                           "for this file, which is not installed") from None
    except Exception as exc:  # trimesh raises many kinds; report them as one
        raise CharacterFileError(path, "", f"trimesh cannot read it: {type(exc).__name__}: "
                                           f"{str(exc)[:200]}") from None
    if not isinstance(scene, trimesh.Scene):  # what force="scene" promises
        raise CharacterFileError(path, "", f"trimesh read it as a {type(scene).__name__}, "
                                           "not as a scene")
    if suffix == ".glb":  # a blendshape avatar: its morph targets become morph deformators
        from olga.avatar import import_avatar

        try:
            got = import_avatar(path, name)
        except (ValueError, KeyError, IndexError, TypeError) as exc:
            raise CharacterFileError(path, "meshes", f"cannot read its morph targets: {exc}") \
                from None
        if got is not None:
            character, notes = got
            if scale not in (None, 1000.0):
                raise CharacterFileError(path, "", "--scale is not supported for avatars with "
                                                   "morph targets (glTF is in metres)")
            report = ImportReport(source=str(path), scale=1000.0, notes=notes,
                                  parts=[p.name for p in character.parts],
                                  vertices=character.n_vertices,
                                  triangles=len(character.triangles))
            report.notes.append(f"{sum(len(p.deformators) for p in character.parameters)} "
                                "morph deformators in "
                                f"{len(character.parameters)} parameters")
            return character, report
    if scale is None:
        scale = 1000.0 if suffix in (".gltf", ".glb") else 1.0
    report = ImportReport(source=str(path), scale=scale)
    builder = CharacterBuilder(name or path.stem)
    used: set[str] = set()
    for node in scene.graph.nodes_geometry:
        transform, geom_name = scene.graph[node]
        geom = scene.geometry[geom_name]
        if not isinstance(geom, trimesh.Trimesh):
            report.notes.append(f"{geom_name}: {type(geom).__name__} (lines or points) not kept")
            continue
        if len(geom.faces) == 0:
            report.notes.append(f"{geom_name}: no faces, skipped")
            continue
        faces = np.asarray(geom.faces)
        if faces.size and (faces.min() < 0 or faces.max() >= len(geom.vertices)):
            bad = int(faces.min()) if faces.min() < 0 else int(faces.max())
            raise CharacterFileError(path, f"mesh {geom_name!r}", f"face vertex index {bad} out of range "
                                     f"(the mesh has {len(geom.vertices)} vertices)")
        if not np.all(np.isfinite(np.asarray(geom.vertices, dtype=np.float64))):
            raise CharacterFileError(path, f"mesh {geom_name!r}", "vertex coordinates that are not finite")
        if not np.all(np.isfinite(np.asarray(transform, dtype=np.float64))):
            raise CharacterFileError(path, f"mesh {geom_name!r}", "a scene transform that is not finite")
        mesh = geom.copy()
        with np.errstate(all="ignore"):
            mesh.apply_transform(transform)
            scaled = np.asarray(mesh.vertices, dtype=np.float64) * scale
        if not np.all(np.isfinite(scaled)) or (scaled.size and np.abs(scaled).max() > charfile.MAX_COORD):
            raise CharacterFileError(
                path, f"mesh {geom_name!r}",
                f"coordinates beyond {charfile.MAX_COORD:g} mm after the scene transform and "
                f"scale x{scale:g}: give a smaller --scale (the numbers are taken as mm)")
        part = str(node if node not in used else f"{node}_{len(used)}")
        used.add(part)
        color, vcolors = _material_color(mesh, report.notes, part)
        builder.add_part(
            part,
            scaled,
            mesh.faces,
            color=color or (0.8, 0.8, 0.8, 1.0),
            vertex_colors=vcolors,
            two_sided=not mesh.is_watertight,
        )
        report.parts.append(part)
    if not report.parts:
        raise CharacterFileError(path, "", "no triangle mesh found in the file")
    character = builder.build()
    if not np.all(np.isfinite(character.rest_vertices)):
        raise CharacterFileError(path, "", "vertex coordinates that are not finite")
    report.vertices = character.n_vertices
    report.triangles = len(character.triangles)
    return character, report


#: a face narrower or wider than this (mm) is probably in other units
FACE_MM = (50.0, 500.0)
#: units tried when guessing: factor to mm, name
UNITS = ((1.0, "mm"), (10.0, "cm"), (1000.0, "m"), (25.4, "inches"))


def guess_scale(width: float) -> tuple[float, str | None]:
    """(factor, warning) for a head ``width`` wide in the file's units (after any scale already
    applied): 1 when it looks like mm, else the unit that makes it a plausible face
    (100..300 mm), with a warning; a warning alone when no unit fits."""
    lo, hi = FACE_MM
    if lo <= width <= hi:
        return 1.0, None
    for factor, unit in UNITS[1:]:
        if 100.0 <= width * factor <= 300.0:
            return factor, (f"the model is {width:g} units wide: taken as {unit} (x{factor:g} to "
                            f"mm, {width * factor:.0f} mm); give --scale if that is wrong")
    return 1.0, (f"the model is {width:g} mm wide, outside {lo:g}..{hi:g} mm for a face: are the "
                 "units mm? (give --scale)")


def import_guessing_scale(path, scale: float | None = None, name: str | None = None):
    """:func:`import_mesh`, and without ``scale`` the unit guessed from the width
    (:func:`guess_scale`): ``(character, report)``, the guess and its warning in the notes."""
    character, report = import_mesh(path, scale=scale, name=name)
    if scale is not None:
        return character, report
    width = float(np.ptp(character.rest_vertices[:, 0])) if character.n_vertices else 0.0
    factor, warning = guess_scale(width)
    if factor != 1.0:
        character, report = import_mesh(path, scale=report.scale * factor, name=name)
    if warning:
        report.notes.insert(0, f"warning: {warning}")
    return character, report

