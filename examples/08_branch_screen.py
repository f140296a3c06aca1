"""Example 8: screen changes to the jump's later phases on one shared run-up per seed, by forking.

A jittered run-jump-run of examples/05 spends most of its wall time before the jump's flight:
the take-off board's calibration approach, six running stances and the thrust's re-solve. A
change to the landing or to the run-on cannot alter any of that. So this script runs each seed
once up to a branch point and there forks the process (``os.fork``; Linux and macOS) into one
copy per variant; each copy changes the controller from that tick on and finishes the run. The
branch point is a jump re-solve, met through ``run_simulation``'s ``before_replan`` hook
(:class:`ljump.sim.jump.ReplanPoint`: the state machine, MuJoCo's data, the jump weights). The
parent goes on unchanged as the variant ``base``, which repeats examples/05's run of the seed
to the bit: ``--baseline B.json`` checks that against an examples/05 ``--json`` batch on the
same seeds (the runs are repeatable, docs/humanoid-jump.md).

Branch points (``--at``):

- ``landing`` (default): in the jump's flight, the first time the landing's touchdown is
  planned, before the landing's re-solve: the variants act on the landing and the run-on;
- ``thrust``: at the apex before the thrust, before the thrust's re-solve: the variants act on
  the thrust, the landing and the run-on.

A variant is ``NAME:CHANGE[;CHANGE...]``; each change is one of (VALUE a Python literal):

- ``settings.FIELD=VALUE``: a field of the state machine's ``RunnerSettings``;
- ``placement.FIELD=VALUE``: a field of the running ``FootPlacement`` (its gains);
- ``planner.FIELD=VALUE``: a field of the ``JumpPlanner`` (e.g. ``aim_landing_apex``);
- ``angular_jump=S``: the angular-momentum weights of the thrust and landing stances times S;
- ``qvel.I=D``: MuJoCo's ``qvel[I] += D`` at the branch. Not a change of the controller but of
  the state: with D of 1e-4 m/s it measures how much a seed's outcome hangs on the state's last
  digits (docs/humanoid-jump.md, twenty-second session).

With ``--nudges K`` every variant, and the base run, also runs as K copies nudged by k × 1e-4 m/s
forward at the branch (k = 1..K). A nudged copy is a fresh draw for the seeds whose outcome is
chance, at the cost of one run-on, not of one run-up; the summary then also gives each variant's
completed draws and a sign test, seed by seed, of its share of completed draws against the
base run's.

Each seed prints its variants' outcomes; the summary gives each variant's completed count (95%
Wilson interval), paired with ``base`` seed by seed (exact McNemar test,
:mod:`ljump.sim.batch_stats`), its falls by kind and its completed runs' median span over
plan. ``--json FILE`` keeps every variant's rows (examples/05's ``jump_run`` rows); it is rewritten
after every seed, with ``complete`` false until the last, so a screen cut off keeps what it ran;
``--summarize FILE`` prints a saved screen's summary again and runs nothing.

The summary also pairs each variant with ``base`` on a margin: the forward pitch momentum with
which the body leaves the landing (examples/05's ``landing_spin``; lower is safer). A nudge of
1e-4 m/s flips a fifth of the outcomes but moves this margin by about 0.5 kg m²/s where seeds
differ by 4-6, so its paired shift shows how far a change moves the runs, which outcome counts
on 32 seeds cannot. It predicts outcomes across seeds, but a change that lowers it need not
complete more jumps: a landing foot aimed 1 cm above the ground lowered it by 3 kg m²/s and
completed 44 of 64 against 42 (docs/humanoid-jump.md, twenty-third session).

It takes examples/05's robot flags (``python examples/08_branch_screen.py --help``): e.g.
``--approach-speed-error V`` releases every run V m/s off the gait's speed and holds its aim there
until the landing (issue 8's held ±0.3 m/s approaches), and ``--toe-off ...`` runs the toe-off
approach; the base run then repeats examples/05's batch with the same flags.

Wall time: 32 seeds with the base run and five variants, branched in the jump's flight, took
23 min on 2 cores (sharing them with another screen for the first 10), where six examples/05
batches of 32 jumps take about 48 min.

Run:  python examples/08_branch_screen.py [--fast] [--seeds 0-31] [--at landing|thrust] [--variant NAME:CHANGE[;CHANGE]] ...
      [--nudges K] [--baseline BATCH.json] [--json FILE] [examples/05's robot flags]
      python examples/08_branch_screen.py --summarize FILE [--baseline BATCH.json]
e.g.  python examples/08_branch_screen.py --seeds 0-31 --variant "slow_ramp:settings.recovery_rate=0.05" --baseline base.json
"""

from __future__ import annotations

import argparse
import ast
import dataclasses
import importlib.util
import json
import os
import re
import statistics
import sys
import tempfile
from collections import Counter
from pathlib import Path
from types import ModuleType
from typing import TYPE_CHECKING, Any

# One BLAS thread per process: the forked copies share the cores (ljump.sim.threads).
os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from ljump.errors import ConfigError  # noqa: E402

if TYPE_CHECKING:  # ljump.sim.jump loads MuJoCo: the runs import it (examples/05's jump_run)
    from ljump.sim.jump import ReplanPoint

BRANCH_POINTS = ("landing", "thrust")
#: [m/s] the k-th nudged copy of each variant (``--nudges``) starts k times this faster forward
NUDGE = 1e-4
#: change targets -> the object (in the run's loop) whose field they set
FIELD_TARGETS = ("settings", "placement", "planner")


@dataclasses.dataclass(frozen=True)
class Change:
    """One change of a variant: ``target`` (settings, placement, planner, angular_jump, qvel),
    ``field`` (a field name, a qvel index, or empty for angular_jump) and ``value``."""

    target: str
    field: str
    value: Any


def _load_batches() -> ModuleType:
    """examples/05, whose ``jump_run`` runs a seed and classifies its outcome."""
    path = Path(__file__).with_name("05_simulation_batches.py")
    spec = importlib.util.spec_from_file_location("simulation_batches", path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module


def _field_names(target: str) -> set[str]:
    from ljump.control.running import FootPlacement, JumpPlanner, RunnerSettings

    cls = {"settings": RunnerSettings, "placement": FootPlacement, "planner": JumpPlanner}[target]
    return {f.name for f in dataclasses.fields(cls)}


def _check_value(target: str, field: str, value: Any) -> None:
    """Raise (ConfigError or TypeError) if ``value`` is not one a ``settings.`` or ``planner.``
    ``field`` takes, as RunnerSettings' and JumpPlanner's constructors check them."""
    if target == "settings":
        from ljump.control.running import RunnerSettings

        dataclasses.replace(RunnerSettings(), **{field: value})
    elif target == "planner":
        from ljump.control.step_planners import check_planner_field

        check_planner_field(field, value)


def parse_variant(text: str) -> tuple[str, tuple[Change, ...]]:
    """``NAME:CHANGE[;CHANGE...]`` -> (name, changes); a bad one is a ConfigError naming it."""
    name, sep, body = text.partition(":")
    name = name.strip()
    if not sep or not re.fullmatch(r"[A-Za-z0-9_.+-]+", name) or name == "base":
        raise ConfigError(f"--variant={text!r} is not allowed: expected NAME:CHANGE[;CHANGE...] with a NAME of "
                          "letters, digits, '_', '.', '+' or '-', other than 'base'")
    changes = []
    for part in filter(None, (p.strip() for p in body.split(";"))):
        key, eq, raw = part.partition("=")
        target, _, field = key.strip().partition(".")
        try:
            value = ast.literal_eval(raw.strip())
        except (ValueError, SyntaxError):
            value = None
            eq = ""
        ok = bool(eq) and (
            (target in FIELD_TARGETS and field in _field_names(target))
            or (target == "angular_jump" and not field and isinstance(value, (int, float)))
            or (target == "qvel" and field.isdigit() and isinstance(value, (int, float)))
        )
        if not ok:
            raise ConfigError(
                f"--variant={text!r} is not allowed: {part!r} is not a change; expected settings.FIELD=VALUE, "
                "placement.FIELD=VALUE or planner.FIELD=VALUE (fields of RunnerSettings, FootPlacement, "
                "JumpPlanner), angular_jump=SCALE or qvel.INDEX=DELTA")
        try:  # a bad value stops here, not in a copy
            _check_value(target, field, value)
        except (ConfigError, TypeError) as exc:
            raise ConfigError(f"--variant={text!r}: {exc}") from None
        changes.append(Change(target, field, value))
    return name, tuple(changes)


def with_nudges(variants: list[tuple[str, tuple[Change, ...]]], nudges: int) -> list[tuple[str, tuple[Change, ...]]]:
    """The copies to fork: each variant and, with ``nudges`` K > 0, K copies of it and of the
    base run named ``NAME~k`` whose forward base velocity is k * :data:`NUDGE` higher at the
    branch (the unnudged base is the parent)."""
    copies = list(variants)
    for name, changes in [("base", ()), *variants]:
        copies += [(f"{name}~{k}", (*changes, Change("qvel", "0", k * NUDGE))) for k in range(1, nudges + 1)]
    return copies


def variant_of(copy: str) -> str:
    """The variant a copy belongs to (``NAME~k`` -> ``NAME``)."""
    return copy.split("~")[0]


def parse_seeds(text: str) -> range:
    """``A-B`` (inclusive) or ``A`` -> the seeds."""
    lo, _, hi = text.partition("-")
    try:
        first, last = int(lo), int(hi or lo)
    except ValueError:
        first, last = 0, -1
    if last < first or first < 0:
        raise ConfigError(f"--seeds={text!r} is not allowed: expected A-B with 0 <= A <= B (or one seed A)")
    return range(first, last + 1)


def apply(changes: tuple[Change, ...], point: ReplanPoint) -> None:
    """Make a variant's changes in the running simulation (in the forked copy), at the branch
    ``point`` that ``run_simulation`` gives its ``before_replan`` hook."""
    machine = point.machine
    for c in changes:
        if c.target == "settings":
            machine.settings = dataclasses.replace(machine.settings, **{c.field: c.value})
        elif c.target == "placement":
            setattr(machine.placement, c.field, c.value)
        elif c.target == "planner":
            setattr(machine.planner, c.field, c.value)
        elif c.target == "angular_jump":
            point.jump_angular_weight[:] *= float(c.value)  # the loop assigns this array each jump tick
        elif c.target == "qvel":
            point.data.qvel[int(c.field)] += float(c.value)


class Brancher:
    """Forks the run at its branch point into one copy per variant (see the module docstring)."""

    def __init__(self, at: str, variants: list[tuple[str, tuple[Change, ...]]], out_dir: str) -> None:
        self.at = at
        self.variants = variants
        self.out_dir = out_dir
        self.name = "base"  # the variant this process runs
        self.children: list[int] = []
        self.branched = False  # this seed's run reached the branch point

    def reset(self) -> None:
        self.name, self.children, self.branched = "base", [], False

    def before_replan(self, point: ReplanPoint) -> None:
        """``jump_run``'s hook at the jump's re-solves: branch at this screen's one. It reaches
        the jump's run only (not the board's calibration approach, which also re-solves the
        thrust), and the thrust's comes at the apex, as the CoM starts to fall."""
        if point.step == self.at:
            self.branch(point)

    def branch(self, point: ReplanPoint) -> None:
        """Fork one copy per variant (once per seed); each copy returns into the run as that
        variant, the parent as ``base``."""
        if self.branched:
            return
        self.branched = True
        for name, changes in self.variants:
            sys.stdout.flush()
            sys.stderr.flush()
            pid = os.fork()
            if pid == 0:  # the copy: this variant from here on
                self.name, self.children = name, []
                apply(changes, point)
                return
            self.children.append(pid)

    def row_path(self, seed: int, name: str) -> str:
        return os.path.join(self.out_dir, f"{seed}.{name}.json")


def run_seed(batches: ModuleType, brancher: Brancher, seed: int, jitter: float,
             robot: Any) -> dict[str, dict[str, Any]]:
    """One seed: the shared run and its copies, of examples/05's ``Robot`` ``robot``; returns
    variant name -> row."""
    brancher.reset()
    try:
        row = batches.jump_run(seed, jitter, robot=robot, before_replan=brancher.before_replan)
    except Exception as exc:  # a copy that crashes records it and still exits below
        row = {"seed": seed, "outcome": f"stopped by {type(exc).__name__}: {exc}", "span": None, "plan": None}
    with open(brancher.row_path(seed, brancher.name), "w", encoding="utf-8") as fh:
        json.dump(row, fh)
    if brancher.name != "base":
        os._exit(0)  # a copy ends here: no cleanup, no second summary
    for pid in brancher.children:
        os.waitpid(pid, 0)
    rows = {"base": {**row, "branched": brancher.branched}}
    for name, _ in brancher.variants:
        if not brancher.branched:  # the run fell before the branch point: every variant is the base run
            rows[name] = rows["base"]
            continue
        path = brancher.row_path(seed, name)
        if os.path.exists(path):
            with open(path, encoding="utf-8") as fh:
                rows[name] = {**json.load(fh), "branched": True}
        else:  # a copy that died without writing its row
            rows[name] = {"seed": seed, "outcome": "no row (the copy died)", "span": None, "plan": None, "branched": True}
    return rows


def load_baseline(path: str) -> dict[int, dict[str, Any]]:
    """An examples/05 ``--json`` batch as {seed: row}; read before any run, so a wrong file stops
    the screen at once (a ConfigError naming it) rather than after the last seed."""
    try:
        with open(path, encoding="utf-8") as fh:
            return {int(r["seed"]): r for r in json.load(fh)["jumps"]}
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise ConfigError(f"--baseline={path!r} is not allowed: expected an examples/05 --json file "
                          f"(a JSON object with a 'jumps' list of rows; {type(exc).__name__})") from None


def load_screen(path: str) -> tuple[int, dict[str, list[dict[str, Any]]]]:
    """A screen's ``--json`` file as (its ``--nudges``, variant -> rows); a file that is not one
    is a ConfigError naming it."""
    try:
        with open(path, encoding="utf-8") as fh:
            doc = json.load(fh)
        rows, nudges = doc["variants"], int(doc["args"]["nudges"])
        if not isinstance(rows, dict) or "base" not in rows or not all(isinstance(g, list) for g in rows.values()):
            raise TypeError("variants")
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise ConfigError(f"--summarize={path!r} is not allowed: expected an examples/08 --json file (a JSON object "
                          f"with 'args' and a 'variants' object of row lists, 'base' among them; {type(exc).__name__})") from None
    return nudges, rows


def summarize(batches: ModuleType, rows: dict[str, list[dict[str, Any]]],
              baseline: tuple[str, dict[int, dict[str, Any]]] | None) -> None:
    """Print each variant's count, its pairing with ``base`` (outcomes, and the margin of
    examples/05's ``landing_spin``) and, given ``baseline`` (its file name and its rows), whether
    the base runs repeat that examples/05 batch."""
    from ljump.sim.batch_stats import paired_comparison, wilson_interval

    def completed(r: dict[str, Any]) -> bool:
        return r["outcome"] == "completed"

    base = {r["seed"]: r for r in rows["base"]}
    base_spin = {seed: batches.landing_spin(r) for seed, r in base.items()}
    if baseline is not None:
        name, ref = baseline
        common = sorted(set(ref) & set(base))
        same = sum(ref[s]["outcome"] == base[s]["outcome"] and ref[s]["span"] == base[s]["span"] for s in common)
        print(f"base against {name}: {same} of {len(common)} common seeds with the same outcome and span")
    reached = sum(bool(r.get("branched")) for r in rows["base"])
    print(f"{reached} of {len(rows['base'])} runs reached the branch point; the others count as the base run in "
          "every variant")
    for name, group in rows.items():
        ok = {r["seed"]: completed(r) for r in group}
        n, k = len(ok), sum(ok.values())
        lo, hi = wilson_interval(k, n)
        line = f"{name:>16}: completed {k} of {n} (95% interval {100 * lo:.0f}-{100 * hi:.0f}%)"
        if name != "base":
            c = paired_comparison({s: completed(base[s]) for s in ok if s in base}, ok)
            line += f"; against base +{c.only_b} / -{c.only_a}, p = {c.p_value:.3g}"
        ratios = [r["span"] / r["plan"] for r in group if completed(r) and r.get("span") and r.get("plan")]
        if ratios:
            line += f"; span / plan {statistics.median(ratios):.3f} (median)"
        falls = Counter(r["outcome"].removeprefix("fell ") for r in group if not completed(r))
        if falls:
            line += "; fell " + ", ".join(f"{key}: {v}" for key, v in sorted(falls.items()))
        print(line)
        if name != "base":
            print(" " * 18 + batches.margin_line(base_spin, {r["seed"]: batches.landing_spin(r) for r in group},
                                                  ("base", name)))
    print(" " * 18 + "base " + batches.spin_bins_line(rows["base"]))


def summarize_draws(batches: ModuleType, rows: dict[str, list[dict[str, Any]]], nudges: int) -> None:
    """With nudged copies: each variant's completed draws (seeds x (nudges + 1)) and, seed by
    seed, whether its share of completed draws is above or below the base run's (an exact
    two-sided sign test over the seeds where they differ); and how much the nudges move the
    margin (examples/05's ``landing_spin``) within a seed against how much it differs between
    seeds."""
    from ljump.sim.batch_stats import mcnemar_exact

    draws: dict[str, list[dict[str, Any]]] = {}  # variant -> the rows of all its copies
    for copy, group in rows.items():
        draws.setdefault(variant_of(copy), []).extend(group)
    # every variant has nudges + 1 draws of every seed, so counts compare as shares do
    done_per_seed: dict[str, Counter[int]] = {name: Counter() for name in draws}
    spins: dict[str, dict[int, list[float]]] = {name: {} for name in draws}  # variant -> seed -> each draw's margin
    for name, group in draws.items():
        for r in group:
            done_per_seed[name][r["seed"]] += r["outcome"] == "completed"
            spin = batches.landing_spin(r)
            if spin is not None:
                spins[name].setdefault(r["seed"], []).append(spin)
    print(f"each variant in {nudges + 1} draws per seed (nudged by k x {NUDGE:g} m/s forward at the branch, "
          f"k = 0..{nudges}):")
    base = done_per_seed["base"]
    for name, per_seed in done_per_seed.items():
        n_draws = len(per_seed) * (nudges + 1)
        done = sum(per_seed.values())
        line = f"{name:>16}: completed {done} of {n_draws} draws ({100 * done / n_draws:.0f}%)"
        if name != "base":
            up = sum(per_seed[s] > base[s] for s in per_seed)
            down = sum(per_seed[s] < base[s] for s in per_seed)
            line += f"; seeds with more completed draws than base {up}, fewer {down}, sign test p = {mcnemar_exact(up, down):.3g}"
        print(line)
    for name, group in draws.items():
        print(f"{name:>16}: all draws {batches.spin_bins_line(group)}")
    for name, per_seed in spins.items():
        spread = [statistics.stdev(v) for v in per_seed.values() if len(v) > 1]
        means = [statistics.fmean(v) for v in per_seed.values()]
        if spread and len(means) > 1:
            print(f"{name:>16}: landing liftoff k_y over a seed's draws, sd {statistics.median(spread):.2f} kg m²/s "
                  f"(median of {len(spread)} seeds); between seeds (sd of their means) {statistics.stdev(means):.2f}")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", default="0-31", help="run-jump-run seeds, A-B inclusive (examples/05's --first-seed)")
    ap.add_argument("--at", default="landing", help=f"branch point: one of {', '.join(BRANCH_POINTS)}")
    ap.add_argument("--variant", action="append", default=[], metavar="NAME:CHANGE[;CHANGE]",
                    help="a variant (repeatable); see the module docstring")
    ap.add_argument("--nudges", type=int, default=0, metavar="K",
                    help=f"also run K copies of each variant and of the base run nudged by k x {NUDGE:g} m/s "
                         "forward at the branch (k = 1..K): more draws per run-up of seeds whose outcome is chance")
    ap.add_argument("--jitter", type=float, default=0.05, help="release velocity noise, std [m/s] (examples/05's)")
    ap.add_argument("--baseline", metavar="BATCH.json", help="an examples/05 --json batch the base runs should repeat")
    ap.add_argument("--json", metavar="FILE", help="write every variant's rows to FILE")
    ap.add_argument("--summarize", metavar="FILE", help="print the summary of a screen's --json FILE again; runs nothing")
    ap.add_argument("--fast", action="store_true",
                    help="seed 0 only, with an unchanged copy and a slow speed ramp after the landing (for the tests)")
    batches = _load_batches()
    batches.add_robot_flags(ap)
    args = ap.parse_args(argv)
    try:
        if args.at not in BRANCH_POINTS:
            raise ConfigError(f"--at={args.at!r} is not allowed: expected one of {', '.join(BRANCH_POINTS)}")
        seeds = parse_seeds(args.seeds)
        specs = args.variant
        if args.fast:
            seeds = range(0, 1)
            specs = ["unchanged:", "slow_ramp:settings.recovery_rate=0.05", *specs]
        variants = [parse_variant(v) for v in specs]
        names = [n for n, _ in variants]
        if len(set(names)) != len(names):
            raise ConfigError(f"--variant names {','.join(names)!r} are not allowed: expected each name once")
        if not 0 <= args.nudges <= 16:
            raise ConfigError(f"--nudges={args.nudges!r} is not allowed: expected a whole number in 0..16")
        robot = batches.robot_from_args(args, jump_only=True)
        baseline = None if args.baseline is None else (args.baseline, load_baseline(args.baseline))
        saved = None if args.summarize is None else load_screen(args.summarize)
    except ConfigError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    if saved is not None:
        nudges, rows = saved
        summarize(batches, {n: g for n, g in rows.items() if "~" not in n}, baseline)
        if nudges:
            summarize_draws(batches, rows, nudges)
        return 0
    copies = with_nudges(variants, args.nudges)
    rows: dict[str, list[dict[str, Any]]] = {"base": [], **{n: [] for n, _ in copies}}
    unnudged = ["base", *names]  # the variants themselves; their nudged copies are NAME~k
    with tempfile.TemporaryDirectory(prefix="ljump-branch-") as out_dir:
        brancher = Brancher(args.at, copies, out_dir)
        for seed in seeds:
            got = run_seed(batches, brancher, seed, args.jitter, robot)
            for name in rows:
                rows[name].append(got[name])
            line = "; ".join(f"{name} {rows[name][-1]['outcome']}" for name in unnudged)
            if args.nudges:
                done = Counter(variant_of(n) for n in rows if rows[n][-1]["outcome"] == "completed")
                line += "; completed draws " + ", ".join(f"{name} {done[name]}/{args.nudges + 1}" for name in unnudged)
            print(f"seed {seed:3d}: {line}", flush=True)
            if args.json:  # after every seed: a screen cut off keeps the seeds it ran
                write_rows(args.json, vars(args), rows, complete=seed == seeds[-1])
    summarize(batches, {n: rows[n] for n in unnudged}, baseline)
    if args.nudges:
        summarize_draws(batches, rows, args.nudges)
    if args.json:
        print(f"wrote {args.json}")
    return 0


def write_rows(path: str, args: dict[str, Any], rows: dict[str, list[dict[str, Any]]], complete: bool) -> None:
    """Write the rows so far to ``path`` through a temporary file (a reader never sees half a
    file); ``complete`` is false until the last seed's rows are in."""
    tmp = f"{path}.tmp"
    with open(tmp, "w", encoding="utf-8") as fh:
        json.dump({"args": args, "at": args["at"], "complete": complete,
                   "seeds_done": len(rows["base"]), "variants": rows}, fh, indent=1)
    os.replace(tmp, path)


if __name__ == "__main__":
    sys.exit(main())
