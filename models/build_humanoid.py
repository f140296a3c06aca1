"""Generate ``models/humanoid.xml``, the ljump humanoid, from anthropometric tables.

Run ``python models/build_humanoid.py`` to rewrite the MJCF next to this script. The XML is
committed too, so nothing needs this script at run time; it exists so the inertial numbers can
be traced back to their source and re-derived (the XML keeps the derivation in its comments).

Conventions of the generated model (SI units, radians):

* world frame: x forward (running direction), y left, z up; the zero configuration is the
  upright stance with straight legs, feet flat and soles on z = 0.
* every hinge axis is a positive unit axis (+x roll, +y pitch, +z yaw): positive hip/ankle
  pitch swings the distal segment backward (hip extension, ankle plantarflexion), positive
  knee is flexion, negative elbow is flexion.
* names are unique across bodies, joints and sites (Pinocchio puts them all in one frame list):
  the sole-centre sites are ``right_foot``/``left_foot`` and the foot bodies ``*_foot_link``;
  ``pelvis`` and ``torso`` are bodies.
* every body that carries a joint has its inertia given explicitly (``inertiafromgeom=false``):
  visual geoms carry no mass, so MuJoCo and Pinocchio read exactly the same inertias.

Only numpy and the standard library are used.
"""

from __future__ import annotations

import argparse
import contextlib
import re
import sys
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np

TOTAL_MASS = 72.6  # [kg], the humanoid of Wensing & Orin (ICRA 2014)

# de Leva (1996), "Adjustments to Zatsiorsky-Seluyanov's segment inertia parameters",
# J. Biomech. 29(9), male values: mass fraction of body mass, CoM position as a fraction of the
# segment length from the proximal end, radii of gyration as a fraction of segment length about
# the sagittal (x, antero-posterior), transverse (y, medio-lateral) and longitudinal (z) axes.
DE_LEVA_MALE: dict[str, tuple[float, float, float, float, float]] = {
    #            mass    com     r_xx   r_yy   r_zz
    "head": (0.0694, 0.5002, 0.303, 0.315, 0.261),  # vertex -> cervicale
    "trunk": (0.4346, 0.5138, 0.328, 0.306, 0.169),  # cervicale -> mid-hip
    "upper_arm": (0.0271, 0.5772, 0.285, 0.269, 0.158),
    "forearm": (0.0162, 0.4574, 0.276, 0.265, 0.121),
    "hand": (0.0061, 0.7900, 0.628, 0.513, 0.401),
    "thigh": (0.1416, 0.4095, 0.329, 0.329, 0.149),
    "shank": (0.0433, 0.4395, 0.251, 0.246, 0.102),
    "foot": (0.0137, 0.4415, 0.257, 0.245, 0.124),  # heel -> toe tip
}
# Lower-trunk sub-segment (omphalion -> mid-hip) of the same paper, used to split the trunk
# into pelvis and torso: mass fraction of body mass, CoM from omphalion, radii (x, y, z),
# reference length [m].
LOWER_TRUNK = (0.1117, 0.6115, 0.615, 0.551, 0.587, 0.1457)

# Segment lengths of this robot [m] (not de Leva's: the legs are set by the template).
THIGH = 0.44  # hip centre -> knee centre
SHANK = 0.44  # knee centre -> ankle centre
ANKLE_HEIGHT = 0.095  # ankle centre -> sole; hip-to-sole = 0.44 + 0.44 + 0.095 = 0.975
FOOT_BACK = 0.07  # heel behind the ankle axis
FOOT_FRONT = 0.17  # toe tip ahead of the ankle axis
FOOT_WIDTH = 0.10
HIP_Y = 0.09  # lateral hip offset p_hip = [0, +-0.09, 0]
WAIST_Z = 0.145  # waist joints above the hip line (~ omphalion)
TRUNK_LEN = 0.60  # mid-hip -> cervicale
SHOULDER_Z = 0.41  # shoulder joint centre above the waist
SHOULDER_Y = 0.19
UPPER_ARM = 0.28
FOREARM = 0.27
HAND = 0.086
HEAD_LEN = 0.243  # cervicale -> vertex

STAND_KNEE = 0.3  # [rad] knee flexion of the "stand" keyframe
STAND_ELBOW = -0.3  # [rad] elbow angle of the "stand" keyframe (negative = flexion)

LINK_MASS = {"hip": 0.2, "ankle": 0.1, "shoulder": 0.1, "waist": 0.3}  # [kg] joint links
LINK_RADIUS = 0.04  # [m] small solid sphere used for the inertia of a joint link
ARMATURE = 0.01  # [kg m^2] reflected rotor inertia, identical in MuJoCo and Pinocchio

# Torque limits [N m]; the reasoning is written into the XML comment ``TORQUE_NOTE``.
TORQUE = {
    "hip_yaw": 300.0,
    "hip_roll": 600.0,
    "hip_pitch": 600.0,
    "knee": 700.0,
    "ankle_pitch": 450.0,
    "ankle_roll": 200.0,
    "waist_yaw": 150.0,
    "waist_roll": 300.0,
    "waist_pitch": 300.0,
    "shoulder_pitch": 120.0,
    "shoulder_roll": 120.0,
    "elbow": 80.0,
}

TORQUE_NOTE = """
  Torque limits (motor ctrlrange = joint actuatorfrcrange, gear 1, N m). Design load: a 4 kN
  vertical ground reaction force (about 5.6 body weights, the peak of the template's thrust
  step) with the knee bent 25-30 deg.
  * knee: thigh = shank = 0.44 m, knee flexion 30 deg puts the knee 0.44 sin(15 deg) = 0.114 m
    off the hip-ankle line; with the force along that line tau = 4000 * 0.114 = 455 N m
    (25 deg: 0.44 sin(12.5 deg) = 0.095 m -> 381 N m). The force points at the CoM, not the hip,
    and lies ahead of or behind the ankle, adding ~0.03-0.05 m of lever: 4000 * 0.16 = 640 N m.
    Limit 700 N m.
  * hip pitch: force line passing up to 0.12-0.15 m from the hip (CoM above and ahead of the
    hip, leg angled at touchdown): 4000 * 0.14 = 560 N m. Limit 600 N m.
  * ankle pitch: centre of pressure up to 0.10 m ahead of the ankle (forefoot) or 0.07 m behind
    it: 4000 * 0.10 = 400 N m. Limit 450 N m.
  * hip roll: the CoM is 0.09 m medial of the stance hip, and the lateral force moves the force
    line further: in a jump's landing it reaches 0.2 of the vertical (measured: -730 N at
    3.4 kN), ~0.15 m at the hip: 4000 * 0.15 = 600 N m. Limit 600 N m. (At 400 N m, from the CoM
    offset alone, the landing hip sat at its limit for 60-80% of the landing stance in each of
    four traced jittered run-jump-runs that fell there; the foot rolled onto its outer edge.)
  * ankle roll: CoP up to 0.05 m lateral of the ankle: 4000 * 0.05 = 200 N m. Limit 200 N m.
  * hip yaw: about the hip's vertical axis the ground force acts through x_f F_y - y_f F_x
    (foot minus hip): late in a stance the foot is 0.3 m behind the hip with ~500 N of lateral
    force (150 N m), and 0.09 m medial of it with ~1 kN of push (90 N m), plus the free moment
    and the swing leg: limit 300 N m. (At 150 N m the hip yaws sat at their limit for 20-60% of
    those four landing stances, and in the one traced tick by tick the landing foot spun 80 deg
    about the vertical before liftoff.)
  * waist: torso+head {m_torso:.1f} kg with its CoM {z_torso:.2f} m above the waist, 3 g of
    tangential acceleration: {m_torso:.1f} * 30 * {z_torso:.2f} = {tau_waist:.0f} N m -> pitch/roll
    300 N m, yaw 150 N m.
  * arms (1.9 + 1.6 kg, swung at ~15 rad/s^2 peak): 120 N m shoulder, 80 N m elbow, generous.
"""


@dataclass(frozen=True)
class Inertial:
    """Mass [kg], CoM in the body frame [m] and principal inertia about the CoM [kg m^2]."""

    mass: float
    com: tuple[float, float, float]
    diag: tuple[float, float, float]


def segment(name: str, length: float, direction: float = -1.0, mass: float | None = None,
            origin: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> Inertial:
    """de Leva segment of ``length`` [m] hanging from ``origin`` along ``direction`` * z."""
    frac, com, rx, ry, rz = DE_LEVA_MALE[name]
    m = TOTAL_MASS * frac if mass is None else mass
    c = (origin[0], origin[1], origin[2] + direction * com * length)
    return Inertial(m, c, (m * (rx * length) ** 2, m * (ry * length) ** 2, m * (rz * length) ** 2))


def combine(parts: list[Inertial]) -> Inertial:
    """Rigidly combine inertials (parallel-axis theorem); the result must stay diagonal."""
    m = sum(p.mass for p in parts)
    c = sum(p.mass * np.array(p.com) for p in parts) / m
    inertia = np.zeros((3, 3))
    for p in parts:
        d = np.array(p.com) - c
        inertia += np.diag(p.diag) + p.mass * (d @ d * np.eye(3) - np.outer(d, d))
    off = inertia - np.diag(np.diag(inertia))
    if np.abs(off).max() > 1e-12:
        raise ValueError("combined inertia is not diagonal in the body frame")
    return Inertial(m, tuple(c), tuple(np.diag(inertia)))


def link(mass: float) -> Inertial:
    """Joint link (actuator housing) as a solid sphere of radius LINK_RADIUS at the joint."""
    i = 0.4 * mass * LINK_RADIUS**2
    return Inertial(mass, (0.0, 0.0, 0.0), (i, i, i))


def fmt(v: tuple[float, ...] | list[float]) -> str:
    return " ".join(f"{x:.6g}" for x in v)


def inertial_xml(inert: Inertial) -> str:
    return f'<inertial pos="{fmt(inert.com)}" mass="{inert.mass:.6g}" diaginertia="{fmt(inert.diag)}"/>'


class Writer:
    """Tiny indented XML writer (string based, so comments stay where they are written)."""

    def __init__(self) -> None:
        self.lines: list[str] = []
        self.depth = 0

    def line(self, text: str) -> None:
        self.lines.append("  " * self.depth + text)

    def open(self, text: str) -> None:
        self.line(text)
        self.depth += 1

    def close(self, tag: str) -> None:
        self.depth -= 1
        self.line(f"</{tag}>")


#: Ground contact [s, -, -]: the feet's design values (4 ms time constant, critically damped;
#: impedance 0.95-0.99 over 1 mm) mixed 1000:1 with MuJoCo's defaults (20 ms; 0.9-0.95), as
#: MuJoCo 4.0 mixed them through the feet's solmix="1000" against the default floor. Every
#: controller gain and batch was tuned and measured on that mix. MuJoCo 4.2 dropped per-geom
#: solmix and averages a pair, so the feet and every ground geom now carry the mixed values
#: themselves and the contact is the same on both (the feet's bare 4 ms, 0.4% stiffer, took the
#: jittered run-jump-runs from 19 to 6 of 32).
_MIX = 1000.0 / 1001.0
CONTACT_SOLREF = (_MIX * 0.004 + (1 - _MIX) * 0.02, 1.0)
CONTACT_SOLIMP = (_MIX * 0.95 + (1 - _MIX) * 0.9, _MIX * 0.99 + (1 - _MIX) * 0.95, 0.001, 0.5, 2.0)
CONTACT = f'solref="{" ".join(repr(v) for v in CONTACT_SOLREF)}" solimp="{" ".join(repr(v) for v in CONTACT_SOLIMP)}"'

VIS = 'contype="0" conaffinity="0" group="1"'


def joint(w: Writer, name: str, axis: str, lo: float, hi: float, torque: float,
          joints: list[tuple[str, float]]) -> None:
    w.line(
        f'<joint name="{name}" type="hinge" axis="{axis}" range="{lo:.4g} {hi:.4g}" '
        f'armature="{ARMATURE}" damping="0" frictionloss="0" '
        f'actuatorfrcrange="{-torque:.6g} {torque:.6g}"/>'
    )
    joints.append((name, torque))


def build(
    torque: Mapping[str, float] | None = None, ranges: Mapping[str, tuple[float, float]] | None = None
) -> tuple[str, dict[str, float]]:
    """Return the MJCF text and a table of segment masses [kg].

    ``torque`` overrides entries of :data:`TORQUE` [N m] (both sides) and ``ranges`` the range of
    hinges [rad], by side-less name (``ankle_pitch``: both feet) or full name
    (``left_ankle_pitch``); see :func:`parse_overrides`. The defaults write models/humanoid.xml.
    """
    torque = {**TORQUE, **(torque or {})}
    m_thigh = TOTAL_MASS * DE_LEVA_MALE["thigh"][0]
    m_foot = TOTAL_MASS * DE_LEVA_MALE["foot"][0]
    m_uarm = TOTAL_MASS * DE_LEVA_MALE["upper_arm"][0]

    # Trunk split: the pelvis is the lower-trunk sub-segment; the torso (mid + upper trunk)
    # takes the rest of the trunk mass, with its CoM placed so that pelvis + torso reproduce the
    # whole-trunk CoM of the table, and its inertia is what remains of the whole-trunk inertia.
    lt_frac, lt_com, lrx, lry, lrz, lt_len = LOWER_TRUNK
    trunk_frac, trunk_com, trx, try_, trz = DE_LEVA_MALE["trunk"]
    m_trunk = TOTAL_MASS * trunk_frac
    m_pelvis = TOTAL_MASS * lt_frac
    z_pelvis = (1.0 - lt_com) * lt_len  # CoM above the hip line
    pelvis = Inertial(m_pelvis, (0.0, 0.0, z_pelvis),
                      (m_pelvis * (lrx * lt_len) ** 2, m_pelvis * (lry * lt_len) ** 2,
                       m_pelvis * (lrz * lt_len) ** 2))
    z_trunk = (1.0 - trunk_com) * TRUNK_LEN
    m_torso_total = m_trunk - m_pelvis
    z_torso = (m_trunk * z_trunk - m_pelvis * z_pelvis) / m_torso_total
    trunk_diag = np.array([m_trunk * (trx * TRUNK_LEN) ** 2, m_trunk * (try_ * TRUNK_LEN) ** 2,
                           m_trunk * (trz * TRUNK_LEN) ** 2])
    pelvis_at_trunk = np.array(pelvis.diag) + m_pelvis * (z_trunk - z_pelvis) ** 2 * np.array([1, 1, 0])
    torso_diag = trunk_diag - pelvis_at_trunk - m_torso_total * (z_torso - z_trunk) ** 2 * np.array([1, 1, 0])
    m_waist_links = 2 * LINK_MASS["waist"]
    m_torso = m_torso_total - m_waist_links  # the two waist links carry part of the torso
    torso_trunk = Inertial(m_torso, (0.0, 0.0, z_torso - WAIST_Z), tuple(torso_diag * m_torso / m_torso_total))
    head = segment("head", HEAD_LEN, direction=-1.0, origin=(0.0, 0.0, TRUNK_LEN - WAIST_Z + HEAD_LEN))
    torso = combine([torso_trunk, head])

    upper_arm = segment("upper_arm", UPPER_ARM, mass=m_uarm - LINK_MASS["shoulder"])
    forearm = segment("forearm", FOREARM)
    hand = segment("hand", HAND, origin=(0.0, 0.0, -FOREARM))
    lower_arm = combine([forearm, hand])
    thigh = segment("thigh", THIGH, mass=m_thigh - 2 * LINK_MASS["hip"])
    shank = segment("shank", SHANK)
    # foot: box from heel to toe; CoM from the heel along x, at mid height of the foot block
    frac, com, rx, ry, rz = DE_LEVA_MALE["foot"]
    flen = FOOT_BACK + FOOT_FRONT
    mf = m_foot - LINK_MASS["ankle"]
    # The foot's long axis is x: its longitudinal radius (rz) goes to Ixx, the transverse
    # (medio-lateral, pitch) radius ry to Iyy and the remaining (sagittal) radius rx to Izz.
    foot = Inertial(mf, (-FOOT_BACK + com * flen, 0.0, -ANKLE_HEIGHT + 0.03),
                    (mf * (rz * flen) ** 2, mf * (ry * flen) ** 2, mf * (rx * flen) ** 2))

    masses = {
        "pelvis": pelvis.mass,
        "waist links (2)": m_waist_links,
        "torso+head": torso.mass,
        "upper arm (+shoulder link), each": upper_arm.mass + LINK_MASS["shoulder"],
        "forearm+hand, each": lower_arm.mass,
        "thigh (+2 hip links), each": thigh.mass + 2 * LINK_MASS["hip"],
        "shank, each": shank.mass,
        "foot (+ankle link), each": foot.mass + LINK_MASS["ankle"],
    }

    w = Writer()
    joints: list[tuple[str, float]] = []
    w.line("<!-- GENERATED by models/build_humanoid.py: edit that script, not this file. -->")
    w.open('<mujoco model="ljump_humanoid">')
    w.line("<!--")
    w.line("  ljump humanoid: 72.6 kg, free-floating pelvis, 6-DoF legs (hip yaw, roll, pitch, knee,")
    w.line("  ankle pitch, roll), 3-DoF waist (yaw, roll, pitch), 3-DoF arms (shoulder pitch, roll, elbow).")
    w.line("  Frames: x forward, y left, z up; zero pose = upright, straight legs, soles on z = 0.")
    w.line(f"  Hip centres at y = +-{HIP_Y} m in the pelvis frame (pelvis origin = mid-hip point).")
    w.line(f"  Leg: thigh {THIGH} + shank {SHANK} + ankle-to-sole {ANKLE_HEIGHT} = "
           f"{THIGH + SHANK + ANKLE_HEIGHT:.3f} m hip-to-sole (template: r2 ~ 0.975/4, l_TD <= 0.97).")
    w.line("  Mass distribution: de Leva (1996) adjustments of Zatsiorsky-Seluyanov, male, scaled to")
    w.line("  72.6 kg. Fractions of body mass used: head 0.0694, trunk 0.4346 (of which lower trunk")
    w.line("  0.1117 -> pelvis, the rest -> torso), upper arm 0.0271, forearm 0.0162, hand 0.0061,")
    w.line("  thigh 0.1416, shank 0.0433, foot 0.0137. CoM positions (fraction of segment length from")
    w.line("  the proximal end): head 0.5002 (from vertex), trunk 0.5138 (from cervicale), upper arm")
    w.line("  0.5772, forearm 0.4574, hand 0.7900, thigh 0.4095, shank 0.4395, foot 0.4415 (from heel),")
    w.line("  lower trunk 0.6115 (from omphalion). Radii of gyration (x, y, z) as fractions of length:")
    w.line("  head .303 .315 .261, trunk .328 .306 .169, upper arm .285 .269 .158, forearm .276 .265")
    w.line("  .121, hand .628 .513 .401, thigh .329 .329 .149, shank .251 .246 .102, foot .257 .245 .124")
    w.line("  (foot: long axis = x), lower trunk .615 .551 .587 (of 0.1457 m). Segment lengths are this")
    w.line("  robot's, not the table's. Joint links (hip yaw/roll, ankle pitch, shoulder pitch, waist")
    w.line("  yaw/roll) are small spheres whose mass is taken out of the adjacent segment, so segment")
    w.line("  totals keep the table's fractions. Head is rigidly part of the torso body.")
    w.line("  Segment masses [kg]: " + ", ".join(f"{k} {v:.3f}" for k, v in masses.items()) + ".")
    w.line("  Armature: every hinge has armature = %g kg m^2 (reflected rotor inertia); Pinocchio's" % ARMATURE)
    w.line("  MJCF parser reads it into model.armature, so both mass matrices agree. No joint damping")
    w.line("  or friction: every torque on the robot comes from its motors.")
    w.line("-->")
    w.line('<compiler angle="radian" inertiafromgeom="false" autolimits="true"/>')
    w.line("<!--")
    w.line("  timestep 0.5 ms: foot impacts at 6 m/s with 4 kN peaks need a stiff contact; solref")
    w.line("  time constants must stay >= 2 timesteps. implicitfast: semi-implicit in velocity-dependent")
    w.line("  forces (Coriolis, damping), one evaluation per step, stable at this step with contact;")
    w.line("  RK4 costs 4x per step and gains nothing across contact discontinuities.")
    w.line("-->")
    w.line('<option timestep="0.0005" integrator="implicitfast" gravity="0 0 -9.81" cone="pyramidal"/>')
    w.line('<size memory="8M"/>')
    w.open("<visual>")
    w.line('<global offwidth="1920" offheight="1080" azimuth="90" elevation="-15"/>')
    w.line('<quality shadowsize="4096"/>')
    w.line('<map znear="0.05" shadowclip="5"/>')  # tighter shadow frustum: no shadow acne on the floor
    w.line('<headlight ambient="0.3 0.3 0.3" diffuse="0.5 0.5 0.5"/>')
    w.close("visual")
    w.open("<asset>")
    w.line('<texture name="sky" type="skybox" builtin="gradient" rgb1="0.55 0.7 0.9" rgb2="0.1 0.12 0.18" width="512" height="512"/>')
    w.line('<texture name="grid" type="2d" builtin="checker" rgb1="0.25 0.3 0.35" rgb2="0.35 0.4 0.45" width="512" height="512"/>')
    w.line('<material name="floor" texture="grid" texrepeat="1 1" texuniform="true" reflectance="0.1"/>')
    w.line('<material name="body" rgba="0.75 0.75 0.8 1"/>')
    w.line('<material name="limb_r" rgba="0.8 0.35 0.3 1"/>')
    w.line('<material name="limb_l" rgba="0.3 0.45 0.8 1"/>')
    w.close("asset")

    w.open("<worldbody>")
    w.line('<light name="sun" directional="true" pos="0 0 5" dir="0.3 0.4 -1" diffuse="0.7 0.7 0.7" castshadow="true"/>')
    w.line("<!--")
    w.line("  Collision filtering: ground geoms have contype=1 (MuJoCo's default), the eight foot corner")
    w.line("  spheres have contype=0 conaffinity=1, every other geom has contype=conaffinity=0. So only")
    w.line("  the feet touch the ground, and nothing on the robot collides with the robot. Scenes that")
    w.line("  add ground geoms just keep contype=1.")
    w.line("-->")
    # the floor carries the feet's contact parameters (CONTACT): a pair of equal ones is the
    # same under every mixing rule
    w.line('<geom name="floor" type="plane" size="0 0 0.05" material="floor" contype="1" conaffinity="1" '
           f'friction="1.0 0.005 0.0001" {CONTACT}/>')

    hip_height = THIGH + SHANK + ANKLE_HEIGHT
    w.open(f'<body name="pelvis" pos="0 0 {hip_height:.6g}">')
    w.line('<freejoint name="root"/>')
    w.line(inertial_xml(pelvis))
    w.line('<camera name="track" mode="trackcom" pos="0 -4.0 0.1" xyaxes="1 0 0 0 0 1" fovy="45"/>')
    w.line(f'<geom name="pelvis_vis" type="box" size="0.09 0.14 0.08" pos="0 0 0.06" material="body" {VIS}/>')

    # legs first, so v[6:18] are the leg joints (right then left), then waist and arms
    for side, sgn, mat in (("right", -1.0, "limb_r"), ("left", 1.0, "limb_l")):
        # roll ranges mirror: positive roll moves the foot to +y (left abduction, right adduction)
        roll = (-0.35, 0.8) if sgn > 0 else (-0.8, 0.35)
        ankle_roll = (-0.4, 0.4)
        w.open(f'<body name="{side}_hip_yaw_link" pos="0 {sgn * HIP_Y:.4g} 0">')
        w.line(f'<site name="{side}_hip" pos="0 0 0" size="0.01"/>')
        joint(w, f"{side}_hip_yaw", "0 0 1", -0.6, 0.6, torque["hip_yaw"], joints)
        w.line(inertial_xml(link(LINK_MASS["hip"])))
        w.open(f'<body name="{side}_hip_roll_link">')
        joint(w, f"{side}_hip_roll", "1 0 0", roll[0], roll[1], torque["hip_roll"], joints)
        w.line(inertial_xml(link(LINK_MASS["hip"])))
        w.open(f'<body name="{side}_thigh">')
        joint(w, f"{side}_hip_pitch", "0 1 0", -2.1, 0.5, torque["hip_pitch"], joints)
        w.line(inertial_xml(thigh))
        w.line(f'<geom name="{side}_thigh_vis" type="capsule" fromto="0 0 0 0 0 {-THIGH}" size="0.06" material="{mat}" {VIS}/>')
        w.open(f'<body name="{side}_shank" pos="0 0 {-THIGH}">')
        joint(w, f"{side}_knee", "0 1 0", 0.0, 2.45, torque["knee"], joints)
        w.line(inertial_xml(shank))
        w.line(f'<geom name="{side}_shank_vis" type="capsule" fromto="0 0 0 0 0 {-SHANK}" size="0.045" material="{mat}" {VIS}/>')
        w.open(f'<body name="{side}_ankle_link" pos="0 0 {-SHANK}">')
        joint(w, f"{side}_ankle_pitch", "0 1 0", -0.6, 0.9, torque["ankle_pitch"], joints)
        w.line(inertial_xml(link(LINK_MASS["ankle"])))
        w.open(f'<body name="{side}_foot_link">')
        joint(w, f"{side}_ankle_roll", "1 0 0", ankle_roll[0], ankle_roll[1], torque["ankle_roll"], joints)
        w.line(inertial_xml(foot))
        cx = 0.5 * (FOOT_FRONT - FOOT_BACK)
        w.line(f'<site name="{side}_foot" pos="{cx:.4g} 0 {-ANKLE_HEIGHT}" size="0.01"/>')
        w.line(f'<geom name="{side}_foot_vis" type="box" size="{0.5 * flen:.4g} {0.5 * FOOT_WIDTH:.4g} 0.03" '
               f'pos="{cx:.4g} 0 {-ANKLE_HEIGHT + 0.03:.4g}" material="{mat}" {VIS}/>')
        r = 0.01
        for tag, x in (("heel", -FOOT_BACK + r), ("toe", FOOT_FRONT - r)):
            for lr, y in (("in", -sgn * (0.5 * FOOT_WIDTH - r)), ("out", sgn * (0.5 * FOOT_WIDTH - r))):
                w.line(
                    f'<geom name="{side}_{tag}_{lr}" class="foot_contact" type="sphere" size="{r}" '
                    f'pos="{x:.4g} {y:.4g} {-ANKLE_HEIGHT + r:.4g}"/>'
                )
        for _ in range(6):
            w.close("body")
    # waist: yaw -> roll -> pitch (torso)
    w.open(f'<body name="waist_yaw_link" pos="0 0 {WAIST_Z}">')
    joint(w, "waist_yaw", "0 0 1", -0.8, 0.8, torque["waist_yaw"], joints)
    w.line(inertial_xml(link(LINK_MASS["waist"])))
    w.open('<body name="waist_roll_link">')
    joint(w, "waist_roll", "1 0 0", -0.5, 0.5, torque["waist_roll"], joints)
    w.line(inertial_xml(link(LINK_MASS["waist"])))
    w.open('<body name="torso">')
    joint(w, "waist_pitch", "0 1 0", -0.5, 1.2, torque["waist_pitch"], joints)
    w.line(inertial_xml(torso))
    w.line(f'<geom name="torso_vis" type="box" size="0.1 0.15 0.22" pos="0 0 0.22" material="body" {VIS}/>')
    neck = TRUNK_LEN - WAIST_Z
    w.line(f'<geom name="neck_vis" type="capsule" fromto="0 0 {neck - 0.02:.4g} 0 0 {neck + 0.05:.4g}" size="0.05" material="body" {VIS}/>')
    w.line(f'<geom name="head_vis" type="sphere" size="0.1" pos="0 0 {TRUNK_LEN - WAIST_Z + 0.13:.4g}" material="body" {VIS}/>')
    for side, sgn, mat in (("right", -1.0, "limb_r"), ("left", 1.0, "limb_l")):
        lo_r, hi_r = (-0.3, 2.5) if sgn > 0 else (-2.5, 0.3)
        w.open(f'<body name="{side}_shoulder_link" pos="0 {sgn * SHOULDER_Y:.4g} {SHOULDER_Z}">')
        joint(w, f"{side}_shoulder_pitch", "0 1 0", -3.0, 1.0, torque["shoulder_pitch"], joints)
        w.line(inertial_xml(link(LINK_MASS["shoulder"])))
        w.open(f'<body name="{side}_upper_arm">')
        joint(w, f"{side}_shoulder_roll", "1 0 0", lo_r, hi_r, torque["shoulder_roll"], joints)
        w.line(inertial_xml(upper_arm))
        w.line(f'<geom name="{side}_upper_arm_vis" type="capsule" fromto="0 0 0 0 0 {-UPPER_ARM}" size="0.04" material="{mat}" {VIS}/>')
        w.open(f'<body name="{side}_lower_arm" pos="0 0 {-UPPER_ARM}">')
        joint(w, f"{side}_elbow", "0 1 0", -2.5, 0.0, torque["elbow"], joints)
        w.line(inertial_xml(lower_arm))
        w.line(f'<geom name="{side}_lower_arm_vis" type="capsule" fromto="0 0 0 0 0 {-(FOREARM + HAND)}" size="0.035" material="{mat}" {VIS}/>')
        w.close("body")
        w.close("body")
        w.close("body")
    w.close("body")  # torso
    w.close("body")  # waist roll
    w.close("body")  # waist yaw

    w.close("body")  # pelvis
    w.close("worldbody")

    note = TORQUE_NOTE.format(m_torso=torso.mass, z_torso=torso.com[2],
                              tau_waist=torso.mass * 30.0 * torso.com[2])
    w.line("<!--" + note + "-->")
    w.open("<actuator>")
    for name, tau in joints:
        w.line(f'<motor name="{name}" joint="{name}" gear="1" ctrlrange="{-tau:.6g} {tau:.6g}" forcerange="{-tau:.6g} {tau:.6g}"/>')
    w.close("actuator")
    # "stand": knees bent STAND_KNEE, thigh and shank symmetric about the vertical, feet flat,
    # soles on z = 0, elbows slightly bent. Same as ljump.sim.model.standing_qpos(model, STAND_KNEE)
    # apart from the elbows.
    hinge = {name: 0.0 for name, _ in joints}
    for side in ("right", "left"):
        hinge[f"{side}_hip_pitch"] = -0.5 * STAND_KNEE
        hinge[f"{side}_knee"] = STAND_KNEE
        hinge[f"{side}_ankle_pitch"] = -0.5 * STAND_KNEE
        hinge[f"{side}_elbow"] = STAND_ELBOW
    z = hip_height - (THIGH + SHANK) * (1.0 - np.cos(0.5 * STAND_KNEE))
    qpos = [0.0, 0.0, z, 1.0, 0.0, 0.0, 0.0] + [hinge[name] for name, _ in joints]
    w.open("<keyframe>")
    w.line(f'<key name="stand" qpos="{fmt(qpos)}"/>')
    w.close("keyframe")
    w.close("mujoco")
    text = "\n".join(w.lines) + "\n"
    text = _apply_ranges(text, [name for name, _ in joints], ranges or {})
    # the foot-contact default class is inserted after <compiler>: it must precede its users
    default = (
        "  <!--\n"
        "    Foot contacts: 4 spheres per foot at the sole corners (radius 1 cm, bottoms on the sole).\n"
        "    friction 1.0 (>= the template's mu); condim 3 = point contact with Coulomb friction, the\n"
        "    same model as the controller's friction pyramids. solref (~0.004 s, damping ratio 1):\n"
        "    critically damped, time constant 8 timesteps (MuJoCo needs >= 2), stiff enough that the\n"
        "    4 kN peaks sink the foot by millimetres; solimp ~0.95-0.99 over 1 mm. The exact values\n"
        "    are the 1000:1 mix with MuJoCo's defaults that MuJoCo 4.0's solmix made of them, the\n"
        "    contact everything was tuned on; the floor carries the same ones, so no mixing rule\n"
        "    changes them (build_humanoid.py, CONTACT). Friction: MuJoCo takes the max of the pair.\n"
        "  -->\n"
        "  <default>\n"
        '    <default class="foot_contact">\n'
        f'      <geom contype="0" conaffinity="1" condim="3" friction="1.0 0.005 0.0001" {CONTACT} '
        'margin="0" group="2" rgba="0.1 0.1 0.1 1"/>\n'
        "    </default>\n"
        "  </default>\n"
    )
    marker = '<option timestep'
    i = text.index(marker)
    i = text.rfind("\n", 0, text.rfind("<!--", 0, i)) + 1
    text = text[:i] + default + text[i:]
    return text, masses



def _apply_ranges(text: str, hinges: list[str], ranges: Mapping[str, tuple[float, float]]) -> str:
    """``text`` with the ``range`` of the named hinges replaced (side-less names: both sides)."""
    for key, (lo, hi) in ranges.items():
        for name in (n for n in hinges if n == key or _sideless(n) == key):
            text, count = re.subn(rf'(<joint name="{name}" [^>]*?range=")[^"]*(")', rf"\g<1>{lo:.4g} {hi:.4g}\g<2>", text)
            assert count == 1, name
    return text


def _sideless(hinge: str) -> str:
    """``left_knee`` -> ``knee``; a joint of the trunk keeps its name."""
    return hinge.removeprefix("right_").removeprefix("left_")


def _hinge_names() -> list[str]:
    """The generated model's hinge names, in order (from a default build)."""
    return re.findall(r'<joint name="(\w+)" type="hinge"', build()[0])


def _number(text: str) -> float:
    """``text`` as a finite float, or NaN (which every range check rejects)."""
    try:
        value = float(text)
    except ValueError:
        return float("nan")
    return value if np.isfinite(value) else float("nan")


def parse_overrides(torques: list[str], ranges: list[str]) -> tuple[dict[str, float], dict[str, tuple[float, float]]]:
    """``JOINT=N_M`` and ``JOINT=LO,HI`` strings as :func:`build` arguments.

    Raises ``ValueError`` with a one-line message naming the key, the value and what is allowed.
    """
    hinges = _hinge_names()
    known = {_sideless(n) for n in hinges} | set(hinges)
    out_t: dict[str, float] = {}
    for item in torques:
        key, _, value = item.partition("=")
        if key not in TORQUE:
            raise ValueError(f"torque key {key!r} is not allowed: expected one of {', '.join(sorted(TORQUE))}")
        out_t[key] = _number(value)
        if not out_t[key] > 0.0:  # NaN too
            raise ValueError(f"torque {key}={value!r} is not allowed: expected a positive number of N m")
    out_r: dict[str, tuple[float, float]] = {}
    for item in ranges:
        key, _, value = item.partition("=")
        if key not in known:
            raise ValueError(f"range key {key!r} is not allowed: expected a hinge, e.g. ankle_pitch or left_knee")
        lo, hi = (_number(v) for v in value.split(",")) if value.count(",") == 1 else (float("nan"),) * 2
        if not -np.pi <= lo < hi <= np.pi:  # NaN too
            raise ValueError(f"range {key}={value!r} is not allowed: expected LO,HI in radians with -pi <= LO < HI <= pi")
        out_r[key] = (lo, hi)
    return out_t, out_r


def main(argv: list[str] | None = None) -> int:
    """Write models/humanoid.xml, or with ``--out`` a variant (torque limits, joint ranges)."""
    ap = argparse.ArgumentParser(description="Generate the ljump humanoid MJCF.")
    ap.add_argument("--out", metavar="FILE", help="write here instead of models/humanoid.xml (a variant)")
    ap.add_argument("--torque", action="append", default=[], metavar="JOINT=N_M",
                    help="torque limit of a joint pair, e.g. ankle_pitch=700 (repeatable)")
    ap.add_argument("--range", action="append", default=[], metavar="JOINT=LO,HI",
                    help="range [rad] of a hinge, both sides if side-less, e.g. ankle_pitch=-0.9,0.9 (repeatable)")
    args = ap.parse_args(argv)
    try:
        torque, ranges = parse_overrides(args.torque, args.range)
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    default = Path(__file__).resolve().parent / "humanoid.xml"
    out = Path(args.out) if args.out else default
    if (torque or ranges) and out.resolve() == default:
        print("error: out=models/humanoid.xml is not allowed with --torque/--range: expected --out FILE for a variant",
              file=sys.stderr)
        return 2
    text, masses = build(torque, ranges)
    if torque or ranges:
        changes = ", ".join([f"{k} torque {v:g} N m" for k, v in torque.items()]
                            + [f"{k} range {lo:g} to {hi:g} rad" for k, (lo, hi) in ranges.items()])
        text = text.replace("-->\n", f"-->\n<!-- VARIANT of models/humanoid.xml: {changes}. -->\n", 1)
    tmp = out.with_name(out.name + ".tmp")
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        tmp.write_text(text)
        tmp.replace(out)  # no half-written model
    except OSError as exc:
        with contextlib.suppress(OSError):
            tmp.unlink(missing_ok=True)
        print(f"error: out={str(out)!r} is not allowed: {exc.strerror}", file=sys.stderr)
        return 2
    for k, v in masses.items():
        print(f"{k:36s} {v:7.3f} kg")
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
