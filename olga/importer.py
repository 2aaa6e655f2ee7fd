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

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from olga.build import CharacterBuilder
from olga.errors import CharacterFileError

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


def _material_color(visual, notes: list[str], name: str):
    """(rgba linear color or None, vertex colours or None) of a trimesh visual."""
    kind = getattr(visual, "kind", None)
    if kind == "vertex":
        colors = np.asarray(visual.vertex_colors, dtype=np.float32) / 255.0
        return None, colors
    if kind == "face":
        fc = np.asarray(visual.face_colors, dtype=np.float32) / 255.0
        if np.allclose(fc, fc[0], atol=1 / 255):
            return tuple(float(c) for c in fc[0]), None
        notes.append(f"{name}: face colours became vertex colours (averaged at shared vertices)")
        return None, "face"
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


def import_mesh(path, scale: float | None = None, name: str | None = None):
    """Read ``path`` with trimesh and return ``(Character, ImportReport)``."""
    import trimesh

    path = Path(path)
    if not path.exists():
        raise CharacterFileError(path, "", "no such file")
    try:
        scene = trimesh.load(str(path), force="scene", process=False)
    except Exception as exc:  # trimesh raises many kinds; report them as one
        raise CharacterFileError(path, "", f"trimesh cannot read it: {exc}") from None
    suffix = path.suffix.lower()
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
    used = set()
    for node in scene.graph.nodes_geometry:
        transform, geom_name = scene.graph[node]
        geom = scene.geometry[geom_name]
        if not isinstance(geom, trimesh.Trimesh):
            report.notes.append(f"{geom_name}: {type(geom).__name__} (lines or points) not kept")
            continue
        if len(geom.faces) == 0:
            report.notes.append(f"{geom_name}: no faces, skipped")
            continue
        mesh = geom.copy()
        mesh.apply_transform(transform)
        part = str(node if node not in used else f"{node}_{len(used)}")
        used.add(part)
        color, vcolors = _material_color(mesh.visual, report.notes, part)
        if isinstance(vcolors, str):  # face colours: average onto vertices
            fc = np.asarray(mesh.visual.face_colors, dtype=np.float64) / 255.0
            acc = np.zeros((len(mesh.vertices), 4))
            cnt = np.zeros(len(mesh.vertices))
            for c in range(3):
                np.add.at(acc, mesh.faces[:, c], fc)
                np.add.at(cnt, mesh.faces[:, c], 1)
            vcolors = (acc / np.maximum(cnt, 1)[:, None]).astype(np.float32)
        builder.add_part(
            part,
            np.asarray(mesh.vertices, dtype=np.float64) * scale,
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

