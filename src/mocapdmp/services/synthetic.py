"""The embedded default: a walk and a run the project synthesises itself.

A skeleton with the CMU bone names, hierarchy and dof but its own bone
lengths and axes, and periodic joint curves made of a few harmonics: the
left and right limbs in anti-phase, the arms swinging against the legs, a
run faster and with larger amplitudes than the walk, and a little noise.
The root follows from the legs (:func:`plant`): in every frame the lowest
foot point stands on the floor and does not slide, so the body travels as
its feet push it, at the speed its stride and cadence give. Nothing here
comes from the CMU database.
"""

from __future__ import annotations

import numpy as np

from ..core.kinematics import forward_kinematics
from ..core.motion import Motion
from ..core.skeleton import Bone, Root, Skeleton, Units
from ..io.asf import make_skeleton

# (name, parent, direction, length, dof) with Y up, Z forward, X to the subject's left
_BONES: list[tuple[str, str, tuple[float, float, float], float, tuple[str, ...]]] = [
    ("lhipjoint", "root", (0.7, -0.7, 0.1), 2.4, ()),
    ("lfemur", "lhipjoint", (0.3, -0.95, 0.0), 7.2, ("rx", "ry", "rz")),
    ("ltibia", "lfemur", (0.3, -0.95, 0.0), 7.6, ("rx",)),
    ("lfoot", "ltibia", (0.05, -0.25, 0.97), 2.2, ("rx", "rz")),
    ("ltoes", "lfoot", (0.0, 0.0, 1.0), 1.1, ("rx",)),
    ("rhipjoint", "root", (-0.7, -0.7, 0.1), 2.4, ()),
    ("rfemur", "rhipjoint", (-0.3, -0.95, 0.0), 7.2, ("rx", "ry", "rz")),
    ("rtibia", "rfemur", (-0.3, -0.95, 0.0), 7.6, ("rx",)),
    ("rfoot", "rtibia", (-0.05, -0.25, 0.97), 2.2, ("rx", "rz")),
    ("rtoes", "rfoot", (0.0, 0.0, 1.0), 1.1, ("rx",)),
    ("lowerback", "root", (0.0, 1.0, -0.05), 2.1, ("rx", "ry", "rz")),
    ("upperback", "lowerback", (0.0, 1.0, 0.0), 2.1, ("rx", "ry", "rz")),
    ("thorax", "upperback", (0.0, 1.0, 0.05), 2.1, ("rx", "ry", "rz")),
    ("lowerneck", "thorax", (0.0, 1.0, 0.1), 1.6, ("rx", "ry", "rz")),
    ("upperneck", "lowerneck", (0.0, 1.0, 0.0), 1.6, ("rx", "ry", "rz")),
    ("head", "upperneck", (0.0, 1.0, 0.0), 1.6, ("rx", "ry", "rz")),
    ("lclavicle", "thorax", (0.95, 0.3, 0.0), 3.4, ("ry", "rz")),
    ("lhumerus", "lclavicle", (0.05, -1.0, 0.0), 5.0, ("rx", "ry", "rz")),
    ("lradius", "lhumerus", (0.0, -1.0, 0.0), 3.4, ("rx",)),
    ("lwrist", "lradius", (0.0, -1.0, 0.0), 1.7, ("ry",)),
    ("lhand", "lwrist", (0.0, -1.0, 0.1), 0.7, ("rx", "rz")),
    ("lfingers", "lhand", (0.0, -1.0, 0.1), 0.5, ("rx",)),
    ("lthumb", "lwrist", (0.0, -0.7, 0.7), 0.7, ("rx", "rz")),
    ("rclavicle", "thorax", (-0.95, 0.3, 0.0), 3.4, ("ry", "rz")),
    ("rhumerus", "rclavicle", (-0.05, -1.0, 0.0), 5.0, ("rx", "ry", "rz")),
    ("rradius", "rhumerus", (0.0, -1.0, 0.0), 3.4, ("rx",)),
    ("rwrist", "rradius", (0.0, -1.0, 0.0), 1.7, ("ry",)),
    ("rhand", "rwrist", (0.0, -1.0, 0.1), 0.7, ("rx", "rz")),
    ("rfingers", "rhand", (0.0, -1.0, 0.1), 0.5, ("rx",)),
    ("rthumb", "rwrist", (0.0, -0.7, 0.7), 0.7, ("rx", "rz")),
]
# channels held constant, as the clavicles and fingers nearly are in CMU captures
_CONSTANT = {"lclavicle.ry", "lclavicle.rz", "rclavicle.ry", "rclavicle.rz", "lfingers.rx", "rfingers.rx"}


def demo_skeleton() -> Skeleton:
    """The demo's skeleton: CMU bone names, hierarchy and dof, its own lengths and axes."""
    bones = []
    for i, (name, _parent, direction, length, dof) in enumerate(_BONES, start=1):
        d = np.asarray(direction, dtype=np.float64)
        d = d / np.linalg.norm(d)
        axis = (0.0, 0.0, 15.0 if name.startswith("l") else -15.0) if "femur" in name or "tibia" in name else (0.0, 0.0, 0.0)
        limits = tuple((-180.0, 180.0) for _ in dof)
        bones.append(Bone(id=i, name=name, direction=tuple(float(x) for x in np.round(d, 6)), length=length,
                          axis=axis, axis_order="XYZ", dof=dof, limits=limits))  # fmt: skip
    children: dict[str, list[str]] = {}
    for name, parent, *_ in _BONES:
        children.setdefault(parent, []).append(name)
    hierarchy = tuple((p, tuple(c)) for p, c in children.items())
    return make_skeleton(
        name="mocapdmp-demo", units=Units(mass=1.0, length=0.45, angle="deg"), root=Root(), bones=tuple(bones),
        hierarchy=hierarchy, documentation="A skeleton synthesised by mocapdmp for its demo (no CMU data).",
    )  # fmt: skip


# per channel: (mean, amplitude, harmonic weights, phase in cycles); the right side adds half a cycle
_CURVES: dict[str, tuple[float, float, tuple[float, ...], float]] = {
    "femur.rx": (-5.0, 22.0, (1.0, 0.25, 0.1), 0.0),
    "femur.ry": (0.0, 4.0, (1.0, 0.3), 0.1),
    "femur.rz": (2.0, 3.0, (0.6, 1.0), 0.2),
    "tibia.rx": (25.0, 25.0, (0.9, 0.6, 0.2), 0.25),
    "foot.rx": (-5.0, 12.0, (1.0, 0.5), 0.4),
    "foot.rz": (0.0, 4.0, (1.0,), 0.3),
    "toes.rx": (5.0, 8.0, (1.0, 0.4), 0.55),
    "humerus.rx": (0.0, 18.0, (1.0, 0.15), 0.5),
    "humerus.ry": (0.0, 4.0, (1.0,), 0.55),
    "humerus.rz": (10.0, 3.0, (1.0, 0.3), 0.5),
    "radius.rx": (-25.0, 10.0, (1.0, 0.3), 0.6),
    "wrist.ry": (0.0, 5.0, (1.0,), 0.6),
    "hand.rx": (-10.0, 4.0, (1.0,), 0.65),
    "hand.rz": (20.0, 3.0, (1.0,), 0.65),
    "thumb.rx": (10.0, 3.0, (1.0,), 0.7),
    "thumb.rz": (-30.0, 3.0, (1.0,), 0.7),
}
_AXIAL: dict[str, tuple[float, float, tuple[float, ...], float]] = {
    "lowerback.rx": (8.0, 2.0, (0.0, 1.0), 0.1),
    "lowerback.ry": (0.0, 4.0, (1.0,), 0.0),
    "lowerback.rz": (0.0, 2.0, (1.0,), 0.25),
    "upperback.rx": (2.0, 1.5, (0.0, 1.0), 0.15),
    "upperback.ry": (0.0, 3.0, (1.0,), 0.05),
    "upperback.rz": (0.0, 1.5, (1.0,), 0.3),
    "thorax.rx": (-3.0, 1.0, (0.0, 1.0), 0.2),
    "thorax.ry": (0.0, 3.0, (1.0,), 0.5),
    "thorax.rz": (0.0, 1.0, (1.0,), 0.35),
    "lowerneck.rx": (-12.0, 1.5, (0.0, 1.0), 0.3),
    "lowerneck.ry": (0.0, 2.0, (1.0,), 0.55),
    "lowerneck.rz": (0.0, 1.0, (1.0,), 0.4),
    "upperneck.rx": (15.0, 1.5, (0.0, 1.0), 0.35),
    "upperneck.ry": (0.0, 2.0, (1.0,), 0.6),
    "upperneck.rz": (0.0, 1.0, (1.0,), 0.45),
    "head.rx": (5.0, 1.0, (0.0, 1.0), 0.4),
    "head.ry": (0.0, 1.5, (1.0,), 0.65),
    "head.rz": (0.0, 0.8, (1.0,), 0.5),
}


def _curve(t: np.ndarray, period: float, spec: tuple[float, float, tuple[float, ...], float], scale: float, shift: float) -> np.ndarray:
    mean, amp, weights, phase = spec
    w = 2 * np.pi / period
    out = np.full_like(t, mean)
    for k, a in enumerate(weights, start=1):
        out += scale * amp * a * np.sin(k * w * t + 2 * np.pi * (phase + shift) * k)
    return out


def demo_motion(skeleton: Skeleton, label: str, take: int, *, fps: float = 30.0, seconds: float | None = None) -> Motion:
    """One synthetic take of ``walk`` or ``run`` (takes differ a little in cadence, amplitude and start phase)."""
    rng = np.random.default_rng(1000 * (label == "run") + take)
    run = label == "run"
    period = (0.72 if run else 1.1) * (1 + 0.04 * rng.standard_normal())
    scale = (1.7 if run else 1.0) * (1 + 0.05 * rng.standard_normal())
    seconds = seconds or (2.0 if run else 3.5)
    t = np.arange(int(round(seconds * fps)) + 1) / fps
    start = rng.uniform(0, 0.1)
    values = np.zeros((t.size, len(skeleton.channels)))
    col = skeleton.channel_index
    for side, shift in (("l", 0.0), ("r", 0.5)):
        for suffix, spec in _CURVES.items():
            name = f"{side}{suffix}"
            arm = "humerus" in suffix or "radius" in suffix or "wrist" in suffix or "hand" in suffix or "thumb" in suffix
            mean, amp, weights, phase = spec
            if side == "r" and suffix in ("humerus.rz", "hand.rz", "thumb.rz"):
                mean = -mean
            if run and suffix == "radius.rx":
                mean -= 55.0  # runners bend their elbows
            if run and suffix == "tibia.rx":
                mean += 15.0
            values[:, col[name]] = _curve(t, period, (mean, amp, weights, phase), scale, shift + start + (0.5 if arm else 0.0))
    for name, spec in _AXIAL.items():
        mean, amp, weights, phase = spec
        if run and name == "lowerback.rx":
            mean += 8.0  # and lean forward
        values[:, col[name]] = _curve(t, period, (mean, amp, weights, phase), scale, start)
    for name in _CONSTANT:
        values[:, col[name]] = 0.0
    values[:, col["root.RX"]] = 2.0 * np.sin(2 * np.pi * (t / period + start))
    values[:, col["root.RZ"]] = 1.5 * np.sin(2 * np.pi * (t / period + start) + 1.0)
    # a little noise, slow enough not to shake the feet: a smoothed random walk per channel
    noisy = [col[c] for c in skeleton.channels if not c.startswith("root.") and c not in _CONSTANT]
    kernel = np.hanning(9) / np.hanning(9).sum()
    jitter = rng.standard_normal((t.size + 8, len(noisy)))
    values[:, noisy] += 0.6 * np.stack([np.convolve(jitter[:, j], kernel, mode="valid") for j in range(len(noisy))], 1)
    motion = Motion(values=values, channels=skeleton.channels, fps=fps, skeleton=skeleton, name=f"{label}_{take:02d}",
                    label=label)  # fmt: skip
    planted = plant(motion)
    return planted.replace(values=np.round(planted.values, 4))


FEET = ("lfoot", "ltoes", "rfoot", "rtoes")
CLEARANCE = 0.1
"""Length units (6 mm) between the floor and the lowest foot point."""


def plant(motion: Motion) -> Motion:
    """The root's height and travel from the legs: the lowest foot point of each frame on the floor.

    With the root at the origin, the lowest of the foot points of frame
    ``t`` is the stance point. While it sweeps backwards the root moves
    forwards (along Z) by as much, so in the world the point stays where it
    is; while it does not (the synthetic legs are sums of sines, not a real
    gait) the root waits rather than stepping back. Walks and runs thus
    travel forwards only, with no sideways drift. The root's height puts the
    point :data:`CLEARANCE` above the floor (``y = 0``).
    """
    sk = motion.skeleton
    col = sk.channel_index
    values = np.array(motion.values)
    for c in ("root.TX", "root.TY", "root.TZ"):
        values[:, col[c]] = 0.0
    pose = forward_kinematics(motion.replace(values=values))
    pts = pose.positions[:, [pose.names.index(n) for n in FEET]]
    stance = np.argmin(pts[..., 1], axis=1)
    frames = np.arange(motion.n_frames)
    lowest = pts[frames, stance]
    step = pts[frames[1:], stance[:-1]] - pts[frames[:-1], stance[:-1]]
    forward = np.concatenate([[0.0], np.cumsum(np.maximum(-step[:, 2], 0.0))])
    values[:, col["root.TZ"]] = forward
    values[:, col["root.TY"]] = CLEARANCE - lowest[:, 1]
    return motion.replace(values=values)
