"""The body of a built character: the neck joint (the head turned rigidly) and the arms (rigid
parts from shoulder to finger tips, each joint moving one contiguous block of vertices) with
their joint parameters.  Millimetres, degrees; +Y up, the character looks towards +Z, +X is
its left (the right arm is the left one mirrored).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from olga.build import CharacterBuilder

from .geometry import capsule, cylinder, ellipsoid, rot

FORWARD = np.array([0.0, 0.0, 1.0])


def neck_parameters(b: CharacterBuilder, head_stop: int, pivot) -> None:
    """``neck_roll``, ``neck_pitch``, ``neck_yaw``: the head block (vertices ``0..head_stop``,
    everything above the neck joint) turned rigidly about ``pivot``.  Added last so the head
    turns with its deformed face; yaw is the outermost rotation."""
    b.joint("neck", pivot)
    idx = np.arange(0, head_stop)
    for name, axis, lo, hi, what in (
        ("neck_roll", (0.0, 0.0, -1.0), -30.0, 30.0,
         "head tilted sideways; positive = towards the character's left shoulder"),
        ("neck_pitch", (-1.0, 0.0, 0.0), -35.0, 35.0, "head nodded; positive = chin up"),
        ("neck_yaw", (0.0, 1.0, 0.0), -70.0, 70.0,
         "head turned; positive = towards the character's left"),
    ):
        p = b.parameter(name, unit="deg", min=lo, max=hi, group="body", description=what,
                        joint="neck")
        b.deformator(p, "rotation", idx, None, pivot=tuple(pivot), axis=axis, amount=1.0,
                     drive=(0.0, 1.0), name="head")


@dataclass
class ArmSpec:
    shoulder: tuple            # pivot of the left shoulder (the right one is mirrored)
    abduction: float = 10.0    # rest angle of the arm away from the body, degrees
    upper_length: float = 105.0
    fore_length: float = 95.0
    upper_radius: float = 11.0
    fore_radius: float = 9.0
    joint_radius: float = 13.0
    palm: tuple = (9.0, 20.0, 19.0)   # half thickness, half length, half width
    finger_radius: float = 4.6
    finger_lengths: tuple = (16.0, 13.0)
    thumb_lengths: tuple = (13.0, 11.0)
    color: tuple = (0.86, 0.84, 0.90, 1.0)
    joint_color: tuple = (0.55, 0.50, 0.72, 1.0)
    hand_color: tuple = (0.94, 0.93, 0.96, 1.0)


def build_arm(b: CharacterBuilder, side: str, spec: ArmSpec) -> dict:
    """Add one arm (upper arm, forearm, hand with a thumb, an index finger and a group of two
    further fingers) as rigid parts in the order the joints need: every joint moves one
    contiguous block.  Returns the joint frames for :func:`arm_parameters`."""
    sx = 1.0 if side == "left" else -1.0
    S = np.array([sx * spec.shoulder[0], spec.shoulder[1], spec.shoulder[2]])
    u = rot((0, 0, 1), sx * spec.abduction) @ np.array([0.0, -1.0, 0.0])
    E = S + u * spec.upper_length
    Wr = E + u * spec.fore_length
    palm_half = spec.palm[1]
    palm_c = Wr + u * (palm_half + 4.0)
    R = rot((0, 0, 1), sx * spec.abduction)
    bend = R @ np.array([-sx, 0.0, 0.0])            # towards the palm (the body)
    fwd = np.array([0.0, 0.0, 1.0])
    out = {"side": side, "S": S, "E": E, "W": Wr, "u": u, "bend": bend}
    first = b.n_vertices
    add = b.add_part
    add(f"shoulder_{side}", *ellipsoid([spec.joint_radius * 1.15] * 3, S, rows=10, cols=14),
        color=spec.joint_color, roughness=0.35)
    add(f"upper_arm_{side}", *capsule(S + u * 6, E - u * 4, spec.upper_radius, radius1=spec.fore_radius + 1,
                                      rows=8, cols=16), color=spec.color, roughness=0.45)
    out["upper_stop"] = b.n_vertices
    out["fore_start"] = b.n_vertices
    add(f"elbow_{side}", *ellipsoid([spec.joint_radius] * 3, E, rows=8, cols=14),
        color=spec.joint_color, roughness=0.35)
    add(f"forearm_{side}", *capsule(E + u * 5, Wr - u * 2, spec.fore_radius + 0.5,
                                    radius1=spec.fore_radius - 1.5, rows=8, cols=16),
        color=spec.color, roughness=0.45)
    # a cuff at the wrist
    add(f"cuff_{side}", *cylinder(Wr - u * 9, Wr - u * 1, spec.fore_radius + 1.8, cols=18,
                                  bevel=1.2), color=spec.joint_color, roughness=0.35)
    out["hand_start"] = b.n_vertices
    pv, pf = ellipsoid(spec.palm, (0, 0, 0), rows=10, cols=16)
    pv = pv @ R.T + palm_c
    add(f"palm_{side}", pv, pf, color=spec.hand_color, roughness=0.5)
    knuckle = Wr + u * (2 * palm_half + 2.0)
    fr = spec.finger_radius
    l1, l2 = spec.finger_lengths

    def finger(name, base, d, lens, radius):
        j1 = base
        j2 = base + d * lens[0]
        tip = j2 + d * lens[1]
        add(f"{name}_1", *capsule(j1, j2, radius, rows=4, cols=10), color=spec.hand_color,
            roughness=0.5)
        s1 = b.n_vertices
        add(f"{name}_2", *capsule(j2, tip - d * radius * 0.9, radius * 0.92, rows=4, cols=10),
            color=spec.hand_color, roughness=0.5)
        return j1, j2, tip, s1

    # thumb: at the front of the palm, pointing forwards and down
    td = R @ np.array([0.0, -0.55, 0.83])
    td /= np.linalg.norm(td)
    tb = Wr + u * 10.0 + R @ np.array([-sx * 3.0, 0, spec.palm[2] * 0.75])
    t_start = b.n_vertices
    tj1, tj2, ttip, ts2 = finger(f"thumb_{side}", tb, td, spec.thumb_lengths, fr * 1.08)
    tbend = bend * 1.0 - fwd * 0.7
    k = np.cross(td, tbend)
    out["thumb"] = dict(range=(t_start, b.n_vertices), distal=(ts2, b.n_vertices),
                        j1=tj1, j2=tj2, axis=k / np.linalg.norm(k), tip=ttip)
    i_start = b.n_vertices
    ib = knuckle + R @ np.array([0, 0, spec.palm[2] * 0.62])
    ij1, ij2, itip, is2 = finger(f"index_{side}", ib, u, (l1, l2), fr)
    kf = np.cross(u, bend)
    kf /= np.linalg.norm(kf)
    out["index"] = dict(range=(i_start, b.n_vertices), distal=(is2, b.n_vertices),
                        j1=ij1, j2=ij2, axis=kf, tip=itip)
    # the finger group: proximal segments of both fingers, then both distal segments, so the
    # two joints of the group each move one contiguous block (the knuckles lie on the axis)
    g_start = b.n_vertices
    bases = [knuckle + R @ np.array([0, 0, 0.0]), knuckle + R @ np.array([0, 0, -spec.palm[2] * 0.62])]
    lens = [(l1 + 1.0, l2 + 0.5), (l1 - 1.0, l2 - 0.5)]
    tips = []
    for n, base in enumerate(bases):
        add(f"finger{n + 1}_{side}_1", *capsule(base, base + u * l1, fr, rows=4, cols=10),
            color=spec.hand_color, roughness=0.5)
    g2 = b.n_vertices
    for n, (base, ln) in enumerate(zip(bases, lens, strict=True)):
        j2 = base + u * l1
        tip = j2 + u * ln[1]
        tips.append(tip)
        add(f"finger{n + 1}_{side}_2", *capsule(j2, tip - u * fr * 0.9, fr * 0.92, rows=4, cols=10),
            color=spec.hand_color, roughness=0.5)
    out["fingers"] = dict(range=(g_start, b.n_vertices), distal=(g2, b.n_vertices),
                          j1=bases[0], j2=bases[0] + u * l1, axis=kf, tip=tips[0])
    out["stop"] = b.n_vertices
    out["start"] = first
    out["tip"] = itip
    b.landmark(f"hand_tip_{side}", b.nearest(itip, f"index_{side}_2"))
    b.landmark(f"wrist_{side}", b.nearest(Wr, f"cuff_{side}"))
    b.landmark(f"elbow_{side}", b.nearest(E + fwd * spec.joint_radius, f"elbow_{side}"))
    return out


def arm_parameters(b: CharacterBuilder, arms: dict) -> None:
    """The body parameters of both arms, in :data:`ARM_STAGES` order (leaves first: fingers,
    wrists, elbows, shoulders).  Joint axes are rest-pose axes through rest-pose pivots, so with
    this order the rotations compose as forward kinematics.  ``arms``: ``{side: build_arm(...)}``."""
    for stage in ARM_STAGES:
        for side, a in arms.items():
            stage(b, side, a)


def finger_parameters(b: CharacterBuilder, side: str, a: dict) -> None:
    """``{thumb,index,fingers}_SIDE_curl``: each finger group curled at both of its joints."""
    for group, label, prox, dist in (("thumb", "thumb", 55.0, 70.0),
                                     ("index", "index finger", 85.0, 95.0),
                                     ("fingers", "middle and ring fingers", 85.0, 95.0)):
        f = a[group]
        j1 = f"{group}_{side}_1"
        b.joint(j1, f["j1"], parent=f"wrist_{side}")
        b.joint(f"{group}_{side}_2", f["j2"], parent=j1)
        p = b.parameter(f"{group}_{side}_curl", min=0.0, max=100.0, group="body", joint=j1,
                        description=f"{side} {label} curled towards the palm; 0 = straight, "
                                    f"100 % = fully curled ({prox:g} deg at the knuckle, "
                                    f"{dist:g} deg at the middle joint)")
        b.deformator(p, "rotation", np.arange(*f["distal"]), None, pivot=tuple(f["j2"]),
                     axis=tuple(f["axis"]), amount=dist, drive=(0.0, 100.0), name="middle joint")
        b.deformator(p, "rotation", np.arange(*f["range"]), None, pivot=tuple(f["j1"]),
                     axis=tuple(f["axis"]), amount=prox, drive=(0.0, 100.0), name="knuckle")


def wrist_parameters(b: CharacterBuilder, side: str, a: dict) -> None:
    """``wrist_SIDE_pitch`` (flexion) and ``wrist_SIDE_yaw`` (towards the thumb): the hand."""
    u, bend = a["u"], a["bend"]
    b.joint(f"wrist_{side}", a["W"], parent=f"elbow_{side}")
    hand = np.arange(a["hand_start"], a["stop"])
    k = np.cross(u, bend)
    p = b.parameter(f"wrist_{side}_pitch", unit="deg", min=-70.0, max=80.0, group="body",
                    joint=f"wrist_{side}",
                    description=f"{side} hand bent; positive = towards the palm (flexion)")
    b.deformator(p, "rotation", hand, None, pivot=tuple(a["W"]), axis=tuple(k / np.linalg.norm(k)),
                 amount=1.0, drive=(0.0, 1.0), name="wrist")
    k = np.cross(u, FORWARD)
    p = b.parameter(f"wrist_{side}_yaw", unit="deg", min=-30.0, max=30.0, group="body",
                    joint=f"wrist_{side}",
                    description=f"{side} hand bent sideways; positive = towards the thumb")
    b.deformator(p, "rotation", hand, None, pivot=tuple(a["W"]), axis=tuple(k / np.linalg.norm(k)),
                 amount=1.0, drive=(0.0, 1.0), name="wrist")


def elbow_parameters(b: CharacterBuilder, side: str, a: dict) -> None:
    """``elbow_SIDE``: the forearm and hand turned about the elbow."""
    b.joint(f"elbow_{side}", a["E"], parent=f"shoulder_{side}")
    k = np.cross(a["u"], FORWARD)
    p = b.parameter(f"elbow_{side}", unit="deg", min=0.0, max=145.0, group="body",
                    joint=f"elbow_{side}",
                    description=f"{side} elbow bent; 0 = straight, positive = forearm forwards/up")
    b.deformator(p, "rotation", np.arange(a["fore_start"], a["stop"]), None, pivot=tuple(a["E"]),
                 axis=tuple(k / np.linalg.norm(k)), amount=1.0, drive=(0.0, 1.0), name="elbow")


def shoulder_parameters(b: CharacterBuilder, side: str, a: dict) -> None:
    """``shoulder_SIDE_{yaw,roll,pitch}``: the whole arm about the shoulder (pitch outermost)."""
    sx = 1.0 if side == "left" else -1.0
    u = a["u"]
    b.joint(f"shoulder_{side}", a["S"], parent=None)
    arm = np.arange(a["start"], a["stop"])
    kp = np.cross(u, FORWARD)
    kr = np.cross(u, np.array([sx, 0.0, 0.0]))
    for name, axis, lo, hi, what in (
        ("yaw", sx * u, -60.0, 70.0,
         "upper arm twisted about its length; positive = inwards (a bent forearm "
         "swings across the body)"),
        ("roll", kr / np.linalg.norm(kr), -10.0, 170.0,
         "arm raised sideways; positive = away from the body"),
        ("pitch", kp / np.linalg.norm(kp), -50.0, 170.0,
         "arm raised; positive = forwards (90 = pointing straight ahead)"),
    ):
        p = b.parameter(f"shoulder_{side}_{name}", unit="deg", min=lo, max=hi, group="body",
                        joint=f"shoulder_{side}", description=f"{side} {what}")
        b.deformator(p, "rotation", arm, None, pivot=tuple(a["S"]), axis=tuple(axis), amount=1.0,
                     drive=(0.0, 1.0), name="shoulder")


#: the stages of :func:`arm_parameters`, leaves first (each joint carries what hangs from it)
ARM_STAGES = (finger_parameters, wrist_parameters, elbow_parameters, shoulder_parameters)
