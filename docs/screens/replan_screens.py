"""Two screens of the humanoid's re-solves, run as examples/05 batches (thirty-seventh session,
docs/humanoid-jump.md). Neither is kept in ljump; this script repeats their batches.

``hip-reach``: the thrust re-solve kept within the leg's reach from the hip. After the usual
re-solve, the robot's hip at the thrust's touchdown is predicted from the two hip sites
measured at the apex (their mean, relative to the robot CoM, plus the template offset; x moved
by ``--hip-shift`` for the swing's forward sweep of the CoM over the flight). A plan whose
touchdown foot lies further than ``--reach`` from that hip is re-solved with
|foot - CoM - hip| <= reach at the touchdown in every thrust solve (``thrust_replanner``'s
``thrust_hooks``); if that fails, the first plan is kept. The board's calibration run is left
as it is.

``landing-speed``: the landing re-solve aimed at the gait at the flight's speed,
``gait.speed + clip(v_x - gait.speed, -clip, clip)`` (rounded to 1 cm/s, each gait solved once),
instead of the plan's gait, so the landing does not brake the jump's extra speed in one stance;
the run-on's recovery ramp takes it from there.

Each re-solve appends one JSON line to ``--log``. Run from the repository root:

    python docs/screens/replan_screens.py hip-reach --reach 0.985 --log H.log -- --runs 0 --jumps 32 --approach-speed-error -0.3 --json H.json
    python docs/screens/replan_screens.py landing-speed --clip 0.3 --log L.log -- --runs 0 --jumps 32 --approach-speed-error 0.3 --json L.json
    python examples/05_simulation_batches.py --compare MAIN.json H.json
"""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any, Callable

import casadi as ca
import mujoco
import numpy as np

import ljump.sim.jump as sim_jump
from batches05 import load_batches
from ljump.errors import LjumpError
from ljump.sim.plans import JUMP_COM_OFFSET


def append_line(path: str, record: dict[str, Any]) -> None:
    with open(path, "a") as f:
        f.write(json.dumps(record) + "\n")


def hip_reach_variant(reach: float, hip_shift: float, log: str) -> None:
    """Patch the thrust re-solve (see the module docstring) into ``ljump.sim.jump``."""
    models: dict[str, Any] = {}
    load_models, thrust_replanner = sim_jump.load_models, sim_jump.thrust_replanner

    def loading(*args: Any, **kwargs: Any) -> Any:  # the run's MuJoCo data, read at the re-solve
        mj_model, mj_data, pin_model = load_models(*args, **kwargs)
        models.update(model=mj_model, data=mj_data)
        return mj_model, mj_data, pin_model

    def predicted_hip(p_hip_y: float) -> np.ndarray:
        """The hip at the thrust touchdown relative to the template point [m]."""
        m, d = models["model"], models["data"]
        hips = [d.site_xpos[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, f"{leg}_hip")] - d.subtree_com[0]
                for leg in ("right", "left")]
        return np.array([np.mean([h[0] for h in hips]) + hip_shift, p_hip_y,
                         np.mean([h[2] for h in hips]) + JUMP_COM_OFFSET])

    def replanner(setup: Any, *args: Any, **kwargs: Any) -> Callable[..., Any]:
        first = thrust_replanner(setup, *args, **kwargs)
        if kwargs.get("board_x") is None:  # the board's calibration run stays main's
            return first
        cfg = setup.result.config
        p_hip_y = cfg.gait.p_hip(cfg.gait.stance_leg)[1]
        state: dict[str, Any] = {}

        def replan(apex: np.ndarray, velocity: np.ndarray) -> Any:
            hip = predicted_hip(p_hip_y)
            out = first(apex, velocity)
            state.clear()
            state.update(first.state)
            record: dict[str, Any] = {"apex_x": float(apex[0]), "hip": hip.round(4).tolist()}
            if out is not None:
                record["reach"] = float(np.linalg.norm(out[0].foot_rel - hip))
            if out is not None and record["reach"] > reach:
                def within_reach(problem: Any) -> None:
                    problem.add_constraint("hip_reach", lambda q: ca.sumsqr(q.foot_position - q.com_position - ca.DM(hip)),
                                           at="touchdown", upper=reach ** 2)

                again = thrust_replanner(setup, *args, **kwargs, thrust_hooks=(within_reach,))
                second = again(apex, velocity)
                record["again_ok"] = second is not None
                if second is not None:
                    record.update(reach_again=float(np.linalg.norm(second[0].foot_rel - hip)),
                                  span=first.state.get("span"), span_again=again.state.get("span"),
                                  floor_again=again.state.get("reach_floor"), on_board_again=again.state.get("on_board"))
                    out = second
                    state.clear()
                    state.update(again.state, hip_reach=reach)
            append_line(log, record)
            return out

        replan.state = state  # type: ignore[attr-defined]
        return replan

    sim_jump.load_models = loading
    sim_jump.thrust_replanner = replanner


def landing_speed_variant(clip: float, log: str) -> None:
    """Patch the landing re-solve (see the module docstring) into ``ljump.sim.jump``."""
    from ljump.gait.running import solve_gait
    from ljump.sim.plans import landing_replanner

    def replanner(setup: Any, config: Any = None) -> Callable[..., Any]:
        cfg = setup.result.config
        base = setup.result.gait
        gaits: dict[float, Any] = {}

        def at_flight_speed(velocity: np.ndarray) -> Any:
            target = round(base.speed + float(np.clip(velocity[0] - base.speed, -clip, clip)), 2)
            if target not in gaits:
                try:
                    gaits[target] = solve_gait(target, cfg.gait, cfg.model, warm_start=base)
                except LjumpError:
                    gaits[target] = base
            append_line(log, {"v_apex": float(velocity[0]), "target_speed": gaits[target].speed})
            return gaits[target]

        return landing_replanner(setup, config, target_gait=at_flight_speed)

    sim_jump.landing_replanner = replanner


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    ours, batch = (args[:args.index("--")], args[args.index("--") + 1:]) if "--" in args else (args, [])
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("variant", choices=("hip-reach", "landing-speed"))
    ap.add_argument("--reach", type=float, default=0.985, help="hip-reach: largest hip-to-foot distance [m]")
    ap.add_argument("--hip-shift", type=float, default=-0.09, help="hip-reach: hip x shift, apex to touchdown [m]")
    ap.add_argument("--clip", type=float, default=0.3, help="landing-speed: largest aim off the gait's speed [m/s]")
    ap.add_argument("--log", required=True, help="one JSON line per re-solve is appended here")
    opts = ap.parse_args(ours)
    if opts.variant == "hip-reach":
        hip_reach_variant(opts.reach, opts.hip_shift, opts.log)
    else:
        landing_speed_variant(opts.clip, opts.log)
    return int(load_batches().main(batch))


if __name__ == "__main__":
    sys.exit(main())
