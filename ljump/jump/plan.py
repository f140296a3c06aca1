"""The JumpPlan: one continuous CoM reference from steady running through the jump and back.

A plan is a densely sampled time series (world frame, SI units) plus the contact schedule. It
is what the whole-body controller tracks (via :meth:`JumpPlan.at`) and what Figs 5-7 plot. It
is built from re-simulated steps (adaptive integrator), not from the NLP's discretization, so
the reference is as accurate as the template itself.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ljump.io import atomic_path

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class Contact:
    """One foot contact of the plan.

    foot: 'left' | 'right'; position: foot (anchor) position [m, world]; touchdown_time,
    liftoff_time [s, plan clock]; step: 'run' | 'thrust' | 'landing'.
    """

    foot: str
    position: tuple[float, float, float]
    touchdown_time: float
    liftoff_time: float
    step: str


@dataclass(frozen=True)
class Segment:
    """A flight or stance interval of the plan: kind 'flight' | 'stance', step label, times [s].

    ``contact`` is the index into :attr:`JumpPlan.contacts` during stance, -1 in flight.
    """

    kind: str
    step: str
    t_start: float
    t_end: float
    contact: int = -1


@dataclass(frozen=True)
class JumpPlan:
    """Continuous CoM reference and contact schedule.

    Arrays are sampled on ``t`` [s]: com_position, com_velocity [m, m/s] (n x 3, world),
    com_acceleration [m/s^2] (n x 3), grf [N] (n x 3, total ground reaction force; zero in
    flight), spring_grf_z [N] (vertical component of the leg-spring force), leg_length [m]
    (|p_c - p_f|, NaN in flight), segment (n,) index into ``segments``.
    """

    t: FloatArray
    com_position: FloatArray
    com_velocity: FloatArray
    com_acceleration: FloatArray
    grf: FloatArray
    spring_grf_z: FloatArray
    leg_length: FloatArray
    segment: NDArray[np.int64]
    segments: tuple[Segment, ...]
    contacts: tuple[Contact, ...]
    speed: float
    meta: dict[str, Any] = field(default_factory=dict)

    @property
    def duration(self) -> float:
        """Plan length [s]."""
        return float(self.t[-1] - self.t[0])

    def in_stance(self) -> NDArray[np.bool_]:
        """Boolean mask of samples in stance."""
        kinds = np.array([s.kind == "stance" for s in self.segments])
        return kinds[self.segment]

    def segment_at(self, time: float) -> Segment:
        """The segment containing ``time`` [s] (clamped to the plan)."""
        for seg in self.segments:
            if seg.t_start <= time <= seg.t_end:
                return seg
        return self.segments[0] if time < self.t[0] else self.segments[-1]

    def at(self, time: float) -> dict[str, Any]:
        """Reference at ``time`` [s]: CoM position/velocity/acceleration (linear interpolation
        of the dense samples), the active segment and, in stance, the stance foot position."""
        tc = float(np.clip(time, self.t[0], self.t[-1]))
        out: dict[str, Any] = {
            name: np.array([np.interp(tc, self.t, getattr(self, name)[:, k]) for k in range(3)])
            for name in ("com_position", "com_velocity", "com_acceleration", "grf")
        }
        seg = self.segment_at(tc)
        out["segment"] = seg
        out["foot_position"] = (np.array(self.contacts[seg.contact].position)
                                if seg.contact >= 0 else None)
        return out

    def to_npz(self, path: str | Path) -> None:
        """Save as ``.npz`` (arrays plus the schedule as structured arrays), atomically."""
        seg_arr = np.array([(s.kind, s.step, s.t_start, s.t_end, s.contact) for s in self.segments],
                           dtype=[("kind", "U8"), ("step", "U10"), ("t_start", "f8"),
                                  ("t_end", "f8"), ("contact", "i8")])
        con_arr = np.array([(c.foot, *c.position, c.touchdown_time, c.liftoff_time, c.step)
                            for c in self.contacts],
                           dtype=[("foot", "U6"), ("x", "f8"), ("y", "f8"), ("z", "f8"),
                                  ("touchdown_time", "f8"), ("liftoff_time", "f8"),
                                  ("step", "U10")])
        with atomic_path(path) as tmp:
            with open(tmp, "wb") as fh:
                np.savez(fh, t=self.t, com_position=self.com_position,
                         com_velocity=self.com_velocity, com_acceleration=self.com_acceleration,
                         grf=self.grf, spring_grf_z=self.spring_grf_z,
                         leg_length=self.leg_length, segment=self.segment, segments=seg_arr,
                         contacts=con_arr, speed=np.array(self.speed))

    @classmethod
    def from_npz(cls, path: str | Path) -> "JumpPlan":
        """Load a plan written by :meth:`to_npz`."""
        with np.load(path, allow_pickle=False) as data:
            segments = tuple(Segment(str(s["kind"]), str(s["step"]), float(s["t_start"]),
                                     float(s["t_end"]), int(s["contact"]))
                             for s in data["segments"])
            contacts = tuple(Contact(str(c["foot"]), (float(c["x"]), float(c["y"]), float(c["z"])),
                                     float(c["touchdown_time"]), float(c["liftoff_time"]),
                                     str(c["step"]))
                             for c in data["contacts"])
            return cls(t=data["t"], com_position=data["com_position"],
                       com_velocity=data["com_velocity"],
                       com_acceleration=data["com_acceleration"], grf=data["grf"],
                       spring_grf_z=data["spring_grf_z"], leg_length=data["leg_length"],
                       segment=data["segment"], segments=segments, contacts=contacts,
                       speed=float(data["speed"]))


# -- assembly ---------------------------------------------------------------------------------
FLIGHT_SAMPLE_DT = 1e-3  # [s] spacing of the ballistic samples of the plan


def _flight_samples(p0: FloatArray, v0: FloatArray, duration: float, g: float,
                    include_end: bool = False) -> tuple[FloatArray, FloatArray, FloatArray]:
    n = max(2, int(math.ceil(duration / FLIGHT_SAMPLE_DT)) + 1)
    t = np.linspace(0.0, duration, n)
    if not include_end:
        t = t[:-1]
    grav = np.array([0.0, 0.0, -g])
    pos = p0[None, :] + v0[None, :] * t[:, None] + 0.5 * grav[None, :] * t[:, None] ** 2
    vel = v0[None, :] + grav[None, :] * t[:, None]
    return t, pos, vel


class _PlanBuilder:
    """Accumulates flight and stance samples on one clock."""

    def __init__(self, g: float, mass: float) -> None:
        self.g = g
        self.mass = mass
        self.clock = 0.0
        self.chunks: list[dict[str, FloatArray]] = []
        self.segments: list[Segment] = []
        self.contacts: list[Contact] = []

    def flight(self, p0: FloatArray, v0: FloatArray, duration: float, step: str) -> None:
        if duration <= 0:
            return
        t, pos, vel = _flight_samples(p0, v0, duration, self.g)
        n = t.size
        self._add(t, pos, vel, np.tile([0.0, 0.0, -self.g], (n, 1)), np.zeros((n, 3)),
                  np.zeros(n), np.full(n, np.nan), len(self.segments))
        self.segments.append(Segment("flight", step, self.clock, self.clock + duration))
        self.clock += duration

    def stance(self, sim: Any, foot: str, step: str) -> None:
        t = np.asarray(sim.t)[:-1]
        n = t.size
        acc = np.asarray(sim.grf)[:n] / self.mass + np.array([0.0, 0.0, -self.g])
        index = len(self.contacts)
        self.contacts.append(Contact(foot, tuple(float(v) for v in sim.foot_position),
                                     self.clock, self.clock + sim.stance_time, step))
        self._add(t, np.asarray(sim.com_position)[:n], np.asarray(sim.com_velocity)[:n], acc,
                  np.asarray(sim.grf)[:n], np.asarray(sim.spring_grf_z)[:n],
                  np.asarray(sim.leg_length)[:n], len(self.segments))
        self.segments.append(Segment("stance", step, self.clock, self.clock + sim.stance_time,
                                     index))
        self.clock += sim.stance_time

    def _add(self, t: FloatArray, pos: FloatArray, vel: FloatArray, acc: FloatArray,
             grf: FloatArray, sgz: FloatArray, leg: FloatArray, seg: int) -> None:
        self.chunks.append({"t": self.clock + t, "pos": pos, "vel": vel, "acc": acc, "grf": grf,
                            "sgz": sgz, "leg": leg, "seg": np.full(t.size, seg)})

    def finish(self, p: FloatArray, v: FloatArray, speed: float, meta: dict[str, Any]) -> JumpPlan:
        cat = {k: np.concatenate([c[k] for c in self.chunks]) for k in self.chunks[0]}
        # close the plan with its final state
        cat["t"] = np.append(cat["t"], self.clock)
        cat["pos"] = np.vstack([cat["pos"], p])
        cat["vel"] = np.vstack([cat["vel"], v])
        cat["acc"] = np.vstack([cat["acc"], [0.0, 0.0, -self.g]])
        cat["grf"] = np.vstack([cat["grf"], np.zeros(3)])
        cat["sgz"] = np.append(cat["sgz"], 0.0)
        cat["leg"] = np.append(cat["leg"], np.nan)
        cat["seg"] = np.append(cat["seg"], len(self.segments) - 1)
        return JumpPlan(t=cat["t"], com_position=cat["pos"], com_velocity=cat["vel"],
                        com_acceleration=cat["acc"], grf=cat["grf"], spring_grf_z=cat["sgz"],
                        leg_length=cat["leg"], segment=cat["seg"].astype(np.int64),
                        segments=tuple(self.segments), contacts=tuple(self.contacts),
                        speed=speed, meta=meta)


def build_plan(result: Any, *, steps_before: int = 2, steps_after: int = 2) -> JumpPlan:
    """One continuous CoM reference: ``steps_before`` gait steps, thrust, flight, landing,
    ``steps_after`` gait steps. Every stance is the adaptive re-simulation of its template.

    ``result`` is a :class:`ljump.jump.pipeline.JumpResult`. Clock: t = 0 at the first TOF.
    After the landing, each gait step corrects its touchdown angles with the dead-beat gain of
    the apex return map (:func:`ljump.gait.feedback.foot_placement_gain`), so a landing that
    does not return exactly to the gait (``landing.return_mode: least_squares``) still runs on.
    """
    from ljump.errors import InfeasibleError
    from ljump.jump.simulate import StepParameters, simulate_step
    from ljump.templates.flight import apex

    cfg = result.config
    params = cfg.model
    g = params.g
    gait = result.gait
    legs = (cfg.gait.stance_leg, "left" if cfg.gait.stance_leg == "right" else "right")
    base = StepParameters(gait.theta, gait.phi, gait.l_td, gait.k_s, 0.0)

    gain: list[FloatArray] = []  # computed on first need: it builds the return map

    def gait_step(p: FloatArray, v: FloatArray, k: int) -> tuple[Any, FloatArray, FloatArray]:
        """Gait step k (even: the stance leg of the gait's TOF, odd: the other, mirrored),
        with dead-beat foot placement from the TOF error."""
        leg = legs[k % 2]
        mirror = 1.0 if k % 2 == 0 else -1.0
        error = np.array([p[2] - gait.tof_position[2], v[0] - gait.tof_velocity[0],
                          mirror * v[1] - gait.tof_velocity[1]])
        d_theta = d_phi = 0.0
        if np.max(np.abs(error)) > 1e-6:
            if not gain:
                from ljump.gait.feedback import foot_placement_gain

                gain.append(foot_placement_gain(gait, cfg.gait, params))
            d_theta, d_phi = gain[0] @ error
        step = StepParameters(base.theta + d_theta, mirror * (base.phi + d_phi), base.l_td,
                              base.k_s, 0.0)
        try:
            sim = simulate_step("slip3d", p, v, step, cfg.gait.p_hip(leg), params)
        except InfeasibleError as exc:
            raise InfeasibleError(f"plan: gait step {k + 1} from TOF height {p[2]:.4f} m, "
                                  f"speed {v[0]:.3f} m/s cannot continue: {exc}") from None
        _, p_next, v_next = apex(sim.liftoff_position, sim.liftoff_velocity, g)
        return sim, np.asarray(p_next, dtype=float), np.asarray(v_next, dtype=float)

    if steps_before % 2:
        raise ValueError("steps_before must be even: the thrust uses the gait's stance leg")
    p_tof = np.asarray(gait.tof_position, dtype=float)
    v_tof = np.asarray(gait.tof_velocity, dtype=float)
    p = p_tof.copy()
    if steps_before:
        # One gait period (two steps) from the thrust TOF gives the distance run per period.
        # Without steps before the thrust (every humanoid re-solve) it is not needed: two
        # adaptive stance simulations, 0.2-0.3 s, saved.
        p_end, v_end = p_tof.copy(), v_tof.copy()
        for k in range(2):
            _, p_end, v_end = gait_step(p_end, v_end, k)
        period_dx = float(p_end[0] - p_tof[0])
        p = p_tof - np.array([period_dx * steps_before / 2, 0.0, 0.0])
    v = v_tof.copy()
    builder = _PlanBuilder(g, params.m)

    def run_steps(p: FloatArray, v: FloatArray, count: int) -> tuple[FloatArray, FloatArray]:
        """``count`` gait steps from the TOF (p, v), each TOF -> stance -> next TOF."""
        for k in range(count):
            sim, p_next, v_next = gait_step(p, v, k)
            _append_step(builder, sim, legs[k % 2], "run", p, v)
            p, v = p_next, v_next
        return p, v

    p, v = run_steps(p, v, steps_before)
    t_thrust_tof = builder.clock
    thrust_offset = p - p_tof  # the thrust was optimized from the gait TOF: shift the world
    for name, sim, leg in (("thrust", result.thrust_sim, legs[0]),
                           ("landing", result.landing_sim, legs[1])):
        shifted = _shift(sim, thrust_offset)
        _append_step(builder, shifted, leg, name, shifted.start_position, shifted.start_velocity)
    p, v = run_steps(np.asarray(result.final_tof_position, dtype=float) + thrust_offset,
                     np.asarray(result.final_tof_velocity, dtype=float), steps_after)
    meta = {"t_thrust_tof": t_thrust_tof, "span": float(result.span["total"]),
            "world_offset": thrust_offset.tolist()}
    return builder.finish(p, v, float(result.speed), meta)


def _append_step(builder: _PlanBuilder, sim: Any, leg: str, step: str, p_start: FloatArray,
                 v_start: FloatArray) -> None:
    """TOF -> touchdown flight, the stance, then liftoff -> next TOF flight."""
    builder.flight(np.asarray(p_start, dtype=float), np.asarray(v_start, dtype=float),
                   float(sim.flight_time), step)
    builder.stance(sim, leg, step)
    builder.flight(sim.liftoff_position, sim.liftoff_velocity,
                   float(sim.liftoff_velocity[2] / builder.g), step)


def _shift(sim: Any, offset: FloatArray) -> Any:
    """A simulated step translated by ``offset`` (world positions only)."""
    from dataclasses import replace

    return replace(sim, start_position=sim.start_position + offset,
                   foot_position=sim.foot_position + offset,
                   touchdown_position=sim.touchdown_position + offset,
                   com_position=sim.com_position + offset[None, :],
                   liftoff_position=sim.liftoff_position + offset)
