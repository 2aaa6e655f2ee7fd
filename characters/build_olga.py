"""Build ``characters/olga.glb``: Olga, the cartoon robot lady of the paper.

"An embodied cartoon-like female agent ... intentionally modelled as a cartoon, with exaggerated
proportions as well as some extravagant features such as antennas."  A big round head with a
helmet-like hairdo, ear discs carrying the antennas, big eyes with lids and lashes, a clear
mouth (lips, teeth, tongue, hard palate, dark cavity), a ball-jointed neck, a torso with a
flared skirt, and two arms with a thumb, an index finger and a group of two fingers per hand.
The standard parameter set is documented in docs/parameters.md; everything is built from code,
deterministically, so this script reproduces the committed file.

    python characters/build_olga.py [-o characters/olga.glb]
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import parts  # noqa: E402

from olga.build import CharacterBuilder  # noqa: E402
from olga.character import Character  # noqa: E402

SHELL = (0.86, 0.84, 0.92, 1.0)      # pearl-lilac head and body shell
HAIR = (0.30, 0.16, 0.52, 1.0)       # the helmet hairdo
ACCENT = (0.95, 0.36, 0.55, 1.0)     # pink accents: antenna balls, ear centres, collar
METAL = (0.55, 0.58, 0.68, 1.0)      # neck, joints
IRIS = (0.10, 0.62, 0.70, 1.0)

SPEC = parts.FaceSpec(
    head_center=(0.0, 0.0, 0.0),
    head_radii=(96.0, 100.0, 96.0),
    narrow=lambda ry: 1.0 - 0.16 * parts.smoothstep(-10.0, -100.0, ry),
    mouth_y=-47.0,
    mouth_half_width=23.0,
    upper_lip_height=4.5,
    lower_lip_height=5.2,
    lip_depth=4.4,
    lip_smile=1.8,
    spread=1.5,
    spread_thin=0.85,
    protrusion=13.0,
    incisor_show=3.0,
    hinge=(0.0, -16.0, -8.0),
    eye_x=35.0,
    eye_y=9.0,
    eye_radius=22.0,
    eye_depth=11.0,
    iris_deg=31.0,
    pupil_deg=16.0,
    lid_open_deg=24.0,
    lower_lid_deg=-36.0,
    brow_y=44.0,
    brow_length=32.0,
    brow_thickness=3.3,
    nose=(8.0, 7.0, 8.0),
    nose_y=-19.0,
    iris_color=IRIS,
    colors={"skin": SHELL, "nose": SHELL, "lower_lid": SHELL,
            "lid": (0.64, 0.50, 0.86, 1.0), "brow": HAIR, "lip": (0.86, 0.12, 0.30, 1.0)},
)

ARMS = parts.ArmSpec(shoulder=(86.0, -166.0, -6.0), color=SHELL, joint_color=METAL,
                     hand_color=(0.95, 0.94, 0.98, 1.0), upper_radius=13.0, fore_radius=11.0,
                     joint_radius=14.0, palm=(12.0, 25.0, 24.0), finger_radius=6.4,
                     finger_lengths=(19.0, 16.0), thumb_lengths=(16.0, 13.0))


def head_extras(b: CharacterBuilder, face: parts.Face) -> None:
    """Hairdo, ear discs, antennas with balls: the extravagant robot parts (all rigid with the
    head)."""
    c, r = face.c, face.r
    # the hairdo: a shell slightly larger than the head, over the top and the back, its front
    # edge swept into a fringe
    def edge(phi):
        # high over the forehead (a scalloped fringe), low at the back
        back = ((1 - np.cos(phi)) / 2) ** 1.5
        return 43.0 + 81.0 * back + 5.0 * np.abs(np.sin(4.5 * phi)) * (1 - back) ** 3

    hv, hf = parts.hair_shell(c + (0, 3.0, -2.0), r * (1.06, 1.06, 1.07), edge, rows=10, cols=48)
    b.add_part("hair", hv, hf, color=HAIR, roughness=0.35)
    for side, sx in (("left", 1.0), ("right", -1.0)):
        ear = c + (sx * (r[0] - 4.0), -4.0, -6.0)
        b.add_part(f"ear_{side}", *parts.cylinder(ear, ear + (sx * 13.0, 0, 0), 25.0, cols=32,
                                                  bevel=2.5), color=METAL, roughness=0.3)
        b.add_part(f"ear_cap_{side}", *parts.cylinder(ear + (sx * 12.0, 0, 0),
                                                      ear + (sx * 17.0, 0, 0), 14.0, cols=28,
                                                      bevel=1.5), color=ACCENT, roughness=0.3)
        base = ear + (sx * 8.0, 20.0, 0.0)
        top = base + (sx * 22.0, 88.0, -4.0)
        mid = (base + top) / 2 + (sx * 4.0, 0, 0)
        t = np.linspace(0, 1, 12)[:, None]
        pts = (1 - t) ** 2 * base + 2 * t * (1 - t) * mid + t ** 2 * top
        b.add_part(f"antenna_{side}", *parts.tube(pts, np.linspace(3.2, 2.2, 12), cols=10),
                   color=METAL, roughness=0.3)
        b.add_part(f"antenna_ball_{side}", *parts.ellipsoid((9.0, 9.0, 9.0), top + (sx * 2, 7, 0),
                                                           rows=10, cols=14),
                   color=ACCENT, roughness=0.25)
    # cheeks: soft pink discs just in front of the skin
    for side, sx in (("left", 1.0), ("right", -1.0)):
        p = face.front_point(sx * 50.0, -22.0)[0]
        n = face.normal_at(sx * 50.0, -22.0)[0]
        b.add_part(f"cheek_{side}", *parts.sphere_cap(60.0, p - n * 59.6, n, 10.0, rows=3,
                                                        cols=20),
                   color=(0.97, 0.62, 0.72, 1.0), roughness=0.6)


def heart_on_torso(ys, rx, rz, center_y, size, torso_z, n=48, thickness=2.2):
    """A little heart-shaped light lying on the front of the torso (a closed slab)."""
    t = np.linspace(0, 2 * np.pi, n + 1)[:-1]
    hx = 16 * np.sin(t) ** 3
    hy = 13 * np.cos(t) - 5 * np.cos(2 * t) - 2 * np.cos(3 * t) - np.cos(4 * t)
    outline = np.stack([hx, hy + 2.0], -1) * size

    def on_torso(xy, lift):
        y = center_y + xy[:, 1]
        ax, az = np.interp(-y, -ys, rx), np.interp(-y, -ys, rz)
        z = torso_z + az * np.sqrt(np.clip(1 - (xy[:, 0] / ax) ** 2, 0, 1)) + lift
        return np.stack([xy[:, 0], y, z], -1)

    rings = [outline * k for k in (0.35, 0.7, 1.0)]
    top = np.concatenate([on_torso(r, thickness) for r in rings])
    bottom = on_torso(outline, -1.0)
    centre_top = on_torso(np.zeros((1, 2)) + (0, 2.0 * size), thickness)
    centre_bottom = on_torso(np.zeros((1, 2)) + (0, 2.0 * size), -1.0)
    v = np.concatenate([top, bottom, centre_top, centre_bottom])
    f = [parts.grid_faces(3, n), parts.grid_faces(2, n, offset=2 * n),
         parts.fan(4 * n, np.arange(n)), parts.fan(4 * n + 1, 3 * n + np.arange(n), reverse=True)]
    return v, parts.orient_closed(v, np.concatenate(f))


def build() -> Character:
    b = parts.new_builder("olga", "Olga, the cartoon robot lady: face with the full "
                                  "articulation and face parameter set, neck, torso, two arms "
                                  "with hands")
    info = parts.build_face(b, SPEC)
    face = info["face"]
    head_extras(b, face)
    # the neck: a metal cylinder from a ball joint into the head
    neck_pivot = np.array([0.0, -122.0, -14.0])
    b.add_part("neck", *parts.cylinder(neck_pivot, neck_pivot + (0, 50.0, 6.0), 21.0, cols=24),
               color=METAL, roughness=0.35)
    b.add_part("neck_ball", *parts.ellipsoid((25.0, 25.0, 25.0), neck_pivot, rows=10, cols=18),
               color=METAL, roughness=0.35)
    head_stop = b.n_vertices
    # torso: a rounded chest, a waist and a flared skirt
    ys = np.array([-128, -134, -142, -156, -180, -215, -255, -290, -320, -360, -400, -425, -432])
    rx = np.array([0, 34, 62, 80, 82, 74, 58, 54, 64, 86, 100, 102, 0])
    rz = np.array([0, 28, 44, 54, 58, 52, 42, 40, 48, 66, 80, 82, 0])
    # a smooth profile through those key heights: fine rows, then a few smoothing passes
    fy = np.linspace(ys[0], ys[-1], 30)
    frx, frz = np.interp(-fy, -ys, rx), np.interp(-fy, -ys, rz)
    for _ in range(3):
        frx[1:-1] = 0.25 * frx[:-2] + 0.5 * frx[1:-1] + 0.25 * frx[2:]
        frz[1:-1] = 0.25 * frz[:-2] + 0.5 * frz[1:-1] + 0.25 * frz[2:]
    frx[0] = frz[0] = frx[-1] = frz[-1] = 0.0
    tv, tf = parts.revolve(fy, frx, frz, cols=36, center=(0, 0, -14.0), close=False)
    # close the ends (the profile starts and ends on the axis)
    b.add_part("torso", tv, tf, color=SHELL, roughness=0.45)
    b.add_part("collar", *parts.tube(
        np.stack([34 * np.sin(np.linspace(np.pi, 3 * np.pi, 33)), np.full(33, -134.0),
                  -14 + 28 * np.cos(np.linspace(np.pi, 3 * np.pi, 33))], -1)[:-1][
                      np.r_[np.arange(32), 0]], 5.0, cols=6, caps=False), color=ACCENT,
        roughness=0.3)
    b.add_part("belt", *parts.tube(
        np.stack([56 * np.sin(np.linspace(np.pi, 3 * np.pi, 33)), np.full(33, -292.0),
                  -14 + 41 * np.cos(np.linspace(np.pi, 3 * np.pi, 33))], -1)[
                      np.r_[np.arange(32), 0]], 4.5, cols=6, caps=False), color=ACCENT,
        roughness=0.3)
    b.add_part("chest_light", *heart_on_torso(fy, frx, frz, center_y=-200.0, size=1.25,
                                              torso_z=-14.0), color=ACCENT, roughness=0.2)
    arms = {side: parts.build_arm(b, side, ARMS) for side in ("left", "right")}
    parts.arm_parameters(b, arms)  # fingers, wrists, elbows, shoulders: leaves first
    parts.neck_parameters(b, head_stop, neck_pivot)
    return b.build()


def main(argv=None) -> int:
    return parts.build_main(build, HERE / "olga.glb", __doc__, argv)


if __name__ == "__main__":
    raise SystemExit(main())
