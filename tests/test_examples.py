"""Each script in examples/ runs with --fast, exits 0 and prints (and writes) its results."""

from __future__ import annotations

import importlib.util
import json
import re
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

from ljump.errors import ConfigError

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"


def run(script: str, *args: str) -> str:
    res = subprocess.run([sys.executable, str(EXAMPLES / script), "--fast", *args], cwd=ROOT,
                         capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, f"{script} failed:\n{res.stdout[-2000:]}\n{res.stderr[-2000:]}"
    return res.stdout


def test_every_example_has_a_docstring_and_fast_flag() -> None:
    scripts = sorted(EXAMPLES.glob("[0-9][0-9]_*.py"))
    assert len(scripts) == 10
    for path in scripts:
        text = path.read_text()
        assert text.startswith('"""Example '), path.name
        assert "--fast" in text and "Run:" in text, path.name


def test_example1_span_vs_mu(tmp_path: Path) -> None:
    out = run("01_friction_cone.py", "--out", str(tmp_path))
    rows = re.findall(r"^\s*([01]\.\d+)\s+(\d\.\d+)\s+(-?\d+\.\d+)\s+(active|-)", out, re.M)
    table = {float(mu): (float(span), state) for mu, span, _, state in rows}
    assert set(table) == {1.2, 0.6, 0.5, 0.45, 0.4}
    spans = [table[mu][0] for mu in sorted(table, reverse=True)]
    assert all(b <= a + 1e-6 for a, b in zip(spans, spans[1:]))  # less friction, less span
    assert table[0.4][1] == "active" and table[1.2][1] == "-"
    assert table[1.2][0] - table[0.4][0] > 0.1
    assert "built-in thrust.terms.friction_cone.mu=0.4" in out
    png = tmp_path / "span_vs_mu.png"
    assert png.exists() and png.read_bytes()[:4] == b"\x89PNG"


def test_example2_board_and_bar() -> None:
    out = run("02_takeoff_board.py")
    assert re.search(r"foot 0\.\d\d mm from the board: OK", out)
    assert "*board" in out and "*obstacle_clearance" in out
    free, constrained = map(float, re.search(r"total span \[m\]\s+(\S+)\s+(\S+)", out).groups())
    assert constrained < free


def test_example3_least_force() -> None:
    out = run("03_least_peak_force.py", "--span", "3.7")
    force = float(re.search(r"least peak vertical force for a 3.7 m span: (\S+) N", out)[1])
    assert 2000.0 < force < 4000.0
    assert "OK" in out.splitlines()[-1]


def test_example4_full_pipeline(tmp_path: Path) -> None:
    out = run("04_full_pipeline.py", "--out", str(tmp_path))
    assert "*liftoff_leg_lean" in out
    assert re.search(r"ljump\.optimize: total span \d\.\d+ m", out)
    for name in ("trajectory.npz", "fig5_sagittal.png", "fig6_velocity.png",
                 "fig7_constraints.png"):
        assert (tmp_path / name).stat().st_size > 1000, name


def test_example5_simulation_batches(tmp_path: Path) -> None:
    """Two short runs, their outcomes kept with --json; --compare pairs the file with itself
    (every seed the same); a missing file, an unknown --set key or a missing --model is a
    one-line error with exit status 2."""
    batch = tmp_path / "batch.json"
    out = run("05_simulation_batches.py", "--workers", "1", "--json", str(batch))
    assert re.search(r"seed +0: completed after \d+ steps", out), out
    assert re.search(r"completed (\d) of 2 \(95% interval \d+-\d+%\); median step speed \d\.\d\d m/s", out), out
    completed = int(re.search(r"completed (\d) of 2", out).group(1))  # type: ignore[union-attr]
    cmp = subprocess.run([sys.executable, str(EXAMPLES / "05_simulation_batches.py"), "--compare", str(batch), str(batch)],
                         cwd=ROOT, capture_output=True, text=True, timeout=60)
    assert cmp.returncode == 0, cmp.stderr
    assert f"steady runs on 2 common seeds: A {completed} " in cmp.stdout, cmp.stdout
    assert "A only 0, B only 0" in cmp.stdout and "p = 1" in cmp.stdout, cmp.stdout
    bad = subprocess.run([sys.executable, str(EXAMPLES / "05_simulation_batches.py"), "--compare", str(tmp_path / "none.json"), str(batch)],
                         cwd=ROOT, capture_output=True, text=True, timeout=60)
    assert bad.returncode == 2 and bad.stderr.count("\n") == 1 and "none.json" in bad.stderr, bad.stderr
    assert "Traceback" not in bad.stderr
    unknown = subprocess.run([sys.executable, str(EXAMPLES / "05_simulation_batches.py"), "--fast", "--set", "landing.bounds.thetaa=[0,1]"],
                             cwd=ROOT, capture_output=True, text=True, timeout=60)
    assert unknown.returncode == 2 and unknown.stderr.count("\n") == 1 and "thetaa" in unknown.stderr, unknown.stderr
    assert unknown.stdout == ""  # refused before any simulation
    missing = subprocess.run([sys.executable, str(EXAMPLES / "05_simulation_batches.py"), "--fast", "--model", str(tmp_path / "none.xml")],
                             cwd=ROOT, capture_output=True, text=True, timeout=60)
    assert missing.returncode == 2 and missing.stderr.count("\n") == 1 and "none.xml" in missing.stderr, missing.stderr
    assert missing.stdout == ""
    for flag, value, key in (("--board-shift", "-0.2", "board_shift"), ("--approach-lean-from", "-1", "approach_lean_from"),
                             ("--approach-lean-until", "5", "approach_lean_until"),
                             ("--run-com-offset", "0.5", "com_offset"), ("--jump-com-offset", "nan", "com_offset"),
                             ("--approach-speed-error", "2", "approach_speed_error"),
                             ("--landing-clearance", "-0.01", "landing_touchdown_clearance"),
                             ("--landing-retraction", "2", "landing_retraction"),
                             ("--tuck-height", "-0.1", "jump_tuck_height"),
                             ("--runup-early", "-1", "runup_early"), ("--steps-before", "0", "steps_before")):
        refused = subprocess.run([sys.executable, str(EXAMPLES / "05_simulation_batches.py"), "--fast", flag, value],
                                 cwd=ROOT, capture_output=True, text=True, timeout=60)
        assert refused.returncode == 2 and refused.stderr.count("\n") == 1 and key in refused.stderr, refused.stderr
        assert refused.stdout == ""
    alone = subprocess.run([sys.executable, str(EXAMPLES / "05_simulation_batches.py"), "--fast", "--board-with-speed-error"],
                           cwd=ROOT, capture_output=True, text=True, timeout=60)
    assert alone.returncode == 2 and alone.stderr.count("\n") == 1 and "approach-speed-error" in alone.stderr, alone.stderr
    assert alone.stdout == ""


def test_example6_span_falls_with_the_approach_apex() -> None:
    """The humanoid's re-solved thrust jumps shorter from a higher apex (its stance may neither
    sink below 0.85 m nor push above 3.5 kN), and the table says how the robot's running apex
    maps onto the template's; a deeper thrust (a lower CoM floor) puts the foot further ahead
    and jumps further, which is how a late run-up's board is reached."""
    out = run("06_approach_apex.py", "--floors", "0.85,0.79")
    floors = re.findall(r"^\s+(\d\.\d{3})\s+(0\.\d{3})\s+(\d\.\d{3})\s+(\d\.\d{3})\s+\d+\.\d\s+(\d\.\d\d)$", out, re.M)
    deep = {(float(z), float(f)): (float(span), float(foot)) for z, f, span, foot, _ in floors}
    assert set(deep) == {(z, f) for z in (0.98, 1.07) for f in (0.85, 0.79)}, out
    for z in (0.98, 1.07):
        assert deep[z, 0.79][1] > deep[z, 0.85][1] + 0.15 and deep[z, 0.79][0] > deep[z, 0.85][0] + 0.2
    rows = re.findall(r"^\s+(\d\.\d{3})\s+(\d\.\d{3})\s+(\d\.\d{3})\s+(\d\.\d{3})\s+(\d+\.\d)\s+(-\d\.\d\d)", out, re.M)
    table = {float(z): (float(com), float(span), float(vz)) for z, com, span, _, _, vz in rows}
    assert set(table) == {0.98, 1.07}, out
    assert abs(table[0.98][0] - 0.92) < 1e-9  # the robot's CoM 6 cm below the template point
    assert table[1.07][1] < table[0.98][1] - 0.1  # > 10 cm of span lost over 9 cm of height
    assert table[1.07][2] < table[0.98][2]  # more downward speed at the touchdown
    slope = float(re.search(r"span against apex height: (\S+) m/m", out)[1])  # type: ignore[index]
    assert -4.0 < slope < -1.0
    assert "enters the thrust from a template apex of 1.070 m (+0.090 m" in out
    bad = subprocess.run([sys.executable, str(EXAMPLES / "06_approach_apex.py"), "--heights", "1.0,x"],
                         cwd=ROOT, capture_output=True, text=True, timeout=60)
    assert bad.returncode == 2 and bad.stderr.strip().count("\n") == 0 and "--heights" in bad.stderr, bad.stderr
    slow = subprocess.run([sys.executable, str(EXAMPLES / "06_approach_apex.py"), "--apex-speed", "-1"],
                          cwd=ROOT, capture_output=True, text=True, timeout=60)
    assert slow.returncode == 2 and slow.stderr.strip().count("\n") == 0 and "--apex-speed" in slow.stderr, slow.stderr
    floor = subprocess.run([sys.executable, str(EXAMPLES / "06_approach_apex.py"), "--floors", "0.8,-1"],
                           cwd=ROOT, capture_output=True, text=True, timeout=60)
    assert floor.returncode == 2 and floor.stderr.strip().count("\n") == 0 and "--floors" in floor.stderr, floor.stderr


def test_example7_stance_trace() -> None:
    """The thrust of a short run-jump-run, window by window: the header, the impulse line and a
    row per 10 ms; a bad --stance is a one-line error with exit status 2."""
    out = run("07_stance_trace.py", "--stance", "thrust", "--flight")
    assert "no pit (a flat runway)" in out and re.search(r"the flight ends at \d\.\d{3} s: the landing's touchdown", out), out
    flight = re.findall(r"^\s+\d\.\d{3}\s+[+-]\d\.\d{3}\s+\d\.\d{3}\s+\d\.\d{3}\s+[+-]\d+\.\d / +\d+\.\d\s+[+-]\d+\.\d$", out, re.M)
    assert len(flight) >= 10, out  # a 0.3-0.4 s flight, a row per 20 ms
    assert re.search(r"thrust stance \((right|left) foot\), touchdown at \d\.\d{3} s, \d+ ms; pitch impulse planned "
                     r"[+-]\d+\.\d, delivered [+-]\d+\.\d kg m²/s", out), out
    rows = re.findall(r"^\s+\d+\s+[+-]\d\.\d{3} \d\.\d{3}\s", out, re.M)
    assert len(rows) >= 8, out  # a thrust stance lasts ~130 ms
    plant = re.search(r"foot plant \(first 12 ms\) then the rest: reference ([+-]\d\.\d\d) / [+-]\d\.\d\d then "
                      r"[+-]\d\.\d\d / [+-]\d\.\d\d; robot [+-]\d\.\d\d / [+-]\d\.\d\d then", out)
    assert plant and float(plant.group(1)) < -0.4, out  # the template's stance-leg mass stopping
    bad = subprocess.run([sys.executable, str(EXAMPLES / "07_stance_trace.py"), "--stance", "flight"], cwd=ROOT,
                         capture_output=True, text=True, timeout=60)
    assert bad.returncode == 2
    assert bad.stderr.strip().count("\n") == 0 and "--stance='flight' is not allowed" in bad.stderr
    unseeded = subprocess.run([sys.executable, str(EXAMPLES / "07_stance_trace.py"), "--approach-speed-error", "0.3"],
                              cwd=ROOT, capture_output=True, text=True, timeout=60)
    assert unseeded.returncode == 2 and unseeded.stderr.strip().count("\n") == 0, unseeded.stderr
    assert "--approach-speed-error=0.3 is not allowed without --seed" in unseeded.stderr
    for flags, message in ((["--toe-off-ramp", "4"], "--toe-off-ramp=4 is not allowed without --toe-off"),
                           (["--board-shift", "-0.1"], "board_shift=-0.1 is not allowed"),
                           (["--stride-trim-raise-cap", "-1"], "stride_trim_raise_cap=-1.0 is not allowed"),
                           (["--run-com-offset", "0"], "--run-com-offset=0.0 is not allowed"),
                           (["--jump-com-offset", "0.5"], "com_offset=0.5 is not allowed"),
                           (["--model", "none.xml"], "none.xml"),
                           (["--set", "model.m2=-4"], "m2")):
        refused = subprocess.run([sys.executable, str(EXAMPLES / "07_stance_trace.py"), *flags], cwd=ROOT,
                                 capture_output=True, text=True, timeout=60)
        assert refused.returncode == 2 and refused.stderr.strip().count("\n") == 0, refused.stderr
        assert message in refused.stderr and refused.stdout == "", refused.stderr


def test_example8_branch_screen(tmp_path: Path) -> None:
    """Seed 0's run-jump-run branched in the jump's flight: the unchanged copy repeats the base
    run to the bit, the slow-ramp copy is the same up to the landing's liftoff and then runs on
    otherwise; ``--summarize`` prints the saved screen's summary again; a bad variant, baseline
    or screen file is a one-line error with exit status 2. (The nudged copies are the unit
    test's below.)"""
    rows = tmp_path / "branch.json"
    batch = tmp_path / "batch.json"  # an examples/05 batch whose seed 0 no run repeats (no span)
    batch.write_text(json.dumps({"jumps": [{"seed": 0, "outcome": "completed", "span": None}]}))
    out = run("08_branch_screen.py", "--json", str(rows), "--baseline", str(batch))
    assert "1 of 1 runs reached the branch point" in out, out
    assert f"base against {batch}: 0 of 1 common seeds with the same outcome and span" in out, out
    doc = json.loads(rows.read_text())
    assert doc["complete"] and doc["seeds_done"] == 1 and not (tmp_path / "branch.json.tmp").exists()
    variants = doc["variants"]
    assert set(variants) == {"base", "unchanged", "slow_ramp"}
    base, same, ramp = (variants[name][0] for name in ("base", "unchanged", "slow_ramp"))
    assert base["branched"] and same == base
    assert ramp["touchdown"] == base["touchdown"] and ramp["rotation"] == base["rotation"]
    assert ramp["run_on_late_ms"][0] == base["run_on_late_ms"][0]  # the first run-on touchdown: placed before the ramp acts
    assert ramp["run_on_late_ms"][1:] != base["run_on_late_ms"][1:]
    # the landing's liftoff comes before the branch's change acts, so the margin does not move
    assert "unchanged - base on 1 seeds that left the landing in both: median +0.00 kg m²/s" in out, out
    summary = out[out.index("1 of 1 runs reached"):out.index("wrote ")]
    again = subprocess.run([sys.executable, str(EXAMPLES / "08_branch_screen.py"), "--summarize", str(rows)],
                           cwd=ROOT, capture_output=True, text=True, timeout=60)
    assert again.returncode == 0 and again.stdout == summary, (again.stdout, summary, again.stderr)
    not_a_batch = tmp_path / "not_a_batch.json"
    not_a_batch.write_text("[1, 2]")
    for flag, value, expect in (("--variant", "x:settings.nope=1", "--variant='x:settings.nope=1' is not allowed"),
                                ("--baseline", str(not_a_batch), f"--baseline={str(not_a_batch)!r} is not allowed"),
                                ("--summarize", str(batch), f"--summarize={str(batch)!r} is not allowed"),
                                ("--approach-speed-error", "1.5", "--approach-speed-error=1.5 is not allowed"),
                                ("--toe-off-ramp", "3", "--toe-off-ramp=3 is not allowed without --toe-off"),
                                ("--run-com-offset", "0", "--run-com-offset=0.0 is not allowed"),
                                ("--variant", "x:planner.landing_stance='slpi'", "landing_stance='slpi' is not allowed")):
        bad = subprocess.run([sys.executable, str(EXAMPLES / "08_branch_screen.py"), flag, value],
                             cwd=ROOT, capture_output=True, text=True, timeout=60)
        assert bad.returncode == 2 and bad.stderr.strip().count("\n") == 0 and expect in bad.stderr, bad.stderr


def _example(name: str) -> Any:
    """An example script as a module (its functions, without running main)."""
    spec = importlib.util.spec_from_file_location(name.removesuffix(".py").replace("-", "_"), EXAMPLES / name)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses look their module up there
    spec.loader.exec_module(module)
    return module


def _row(seed: int, outcome: str, spin: float | None) -> dict[str, Any]:
    return {"seed": seed, "outcome": outcome, "span": None, "plan": None, "branched": True,
            "rotation": {} if spin is None else {"thrust": [20.0, 5.0], "landing": [8.0, spin]}}


def test_example8_nudged_copies_and_their_summary(capsys: Any) -> None:
    """``with_nudges`` names K nudged copies of the base and of each variant, each a forward
    nudge k x 1e-4 m/s on top of the variant's own changes; the draws' summary counts completed
    draws per seed, sign-tests them against the base's and gives the margin's spread within and
    between seeds."""
    screen = _example("08_branch_screen.py")
    name, changes = screen.parse_variant("slow:settings.recovery_rate=0.05")
    copies = dict(screen.with_nudges([(name, changes)], 2))
    assert list(copies) == ["slow", "base~1", "base~2", "slow~1", "slow~2"]
    assert copies["base~2"] == (screen.Change("qvel", "0", 2 * screen.NUDGE),)
    assert copies["slow~1"] == (*changes, screen.Change("qvel", "0", screen.NUDGE))
    assert screen.variant_of("slow~2") == "slow" and screen.variant_of("base") == "base"
    rows = {  # two seeds, three draws each; slow completes more draws of seed 0 and fewer of seed 1
        "base": [_row(0, "completed", 9.0), _row(1, "completed", 12.0)],
        "base~1": [_row(0, "fell 4 steps after the landing", 9.4), _row(1, "completed", 12.0)],
        "base~2": [_row(0, "fell 4 steps after the landing", 9.8), _row(1, "fell in the jump's flight", None)],
        "slow": [_row(0, "completed", 8.0), _row(1, "fell 2 steps after the landing", 13.0)],
        "slow~1": [_row(0, "completed", 8.0), _row(1, "fell 2 steps after the landing", 13.0)],
        "slow~2": [_row(0, "completed", 8.0), _row(1, "completed", 13.0)],
    }
    screen.summarize_draws(screen._load_batches(), rows, 2)
    out = capsys.readouterr().out
    assert "base: completed 3 of 6 draws (50%)" in out, out
    assert "slow: completed 4 of 6 draws (67%); seeds with more completed draws than base 1, fewer 1, sign test p = 1" in out
    # base: seed 0's draws 9.0, 9.4, 9.8 (sd 0.4), seed 1's 12.0, 12.0 (sd 0): median 0.2; means 9.4 and 12.0
    assert "base: all draws completed by landing liftoff k_y [kg m²/s]: < 10: 1 of 3; 10-17: 2 of 2; >= 17: 0 of 0" in out, out
    assert "base: landing liftoff k_y over a seed's draws, sd 0.20 kg m²/s (median of 2 seeds); between seeds " \
           "(sd of their means) 1.84" in out, out


def test_example5_landing_spin_margin_and_its_bins() -> None:
    """examples/05's margin is the landing's liftoff k_y (None before it); the bins count
    completions; the paired line names the batches and the shift."""
    batches = _example("05_simulation_batches.py")
    rows = [_row(0, "completed", 4.0), _row(1, "fell 3 steps after the landing", 12.0), _row(2, "completed", 11.0),
            _row(3, "fell in the jump's flight", None), _row(4, "fell 0 steps after the landing", 25.0)]
    assert [batches.landing_spin(r) for r in rows] == [4.0, 12.0, 11.0, None, 25.0]
    assert batches.spin_bins_line(rows).endswith("< 10: 1 of 1; 10-17: 1 of 2; >= 17: 0 of 1")
    line = batches.margin_line({0: 4.0, 1: 12.0, 2: None}, {0: 3.0, 1: 10.0, 2: 9.0}, ("main", "change"))
    assert "change - main on 2 seeds that left the landing in both: median -1.50 kg m²/s, change higher in 0, " \
           "lower in 2, sign test p = 0.5" in line, line
    assert batches.margin_line({0: None}, {0: 1.0}) == "landing liftoff k_y: no seed left the landing in both"


def test_example5_robustness_cases_are_chosen_by_name(capsys: Any) -> None:
    """``--cases`` picks robustness cases by name (all without it); an unknown name, or the flag
    without ``--robustness``, is a one-line error with exit status 2 before any simulation."""
    batches = _example("05_simulation_batches.py")
    from ljump.sim.robustness import ROBUSTNESS_CASES

    assert batches._robustness_cases(None) == list(ROBUSTNESS_CASES)
    assert batches._robustness_cases(" approach_minus_0.3,nominal ") == ["approach_minus_0.3", "nominal"]
    with pytest.raises(ConfigError, match="cases='nominal,slow' is not allowed"):
        batches._robustness_cases("nominal,slow")
    capsys.readouterr()
    for argv, expect in ((["--robustness", "--cases", "nominal,slow"], "cases='nominal,slow' is not allowed"),
                         (["--robustness", "--cases", ","], "cases=',' is not allowed"),
                         (["--cases", "nominal"], "cases='nominal' is not allowed without --robustness")):
        assert batches.main(["--runs", "0", "--jumps", "0", *argv]) == 2
        out = capsys.readouterr()
        assert out.out == "" and out.err.count("\n") == 1 and expect in out.err, out


def test_example9_stride_response() -> None:
    """Seed 0 on flat feet, the flights after stances 1 and 2 aimed 3 cm lower, then higher:
    every later touchdown's shift against the unaimed run; aimed lower the touchdown after the
    last aimed flight comes down behind the unaimed one's, aimed higher ahead of it (in this
    run), and the per-flight gain lines follow; a bad flag is a one-line error, exit 2."""
    out = run("09_stride_response.py", "--workers", "1")
    rows = dict(re.findall(r"flat seed  0 aim ([+-]3) cm: feet ((?:[+-]\d\.\d\d ?){5})", out))
    assert set(rows) == {"-3", "+3"}, out
    lower, higher = ([float(x) for x in rows[k].split()] for k in ("-3", "+3"))
    assert lower[:2] == [0.0, 0.0] and higher[:2] == [0.0, 0.0]  # before the first aimed flight lands
    assert lower[3] < -0.05 and higher[3] > 0.05, out
    gains = dict(re.findall(r"flat aimed (lower|higher):\s+(\d+\.\d) \(", out))
    assert set(gains) == {"lower", "higher"} and all(float(g) > 0 for g in gains.values()), out
    for flag, value in (("--feet", "heel"), ("--stances", "0,1"), ("--seeds", "a-b"), ("--delta", "0")):
        bad = subprocess.run([sys.executable, str(EXAMPLES / "09_stride_response.py"), flag, value], cwd=ROOT,
                             capture_output=True, text=True, timeout=60)
        assert bad.returncode == 2 and bad.stderr.strip().count("\n") == 0, (flag, bad.stderr)
        assert f"{flag[2:]}=" in bad.stderr, bad.stderr


def test_example10_stance_integrators() -> None:
    """Both integrators re-simulate the thrust and the landing to the same liftoff (within
    1e-9 of the rtol-1e-13 run), DOP853 in fewer steps; the Jacobian's largest eigenvalue is
    printed; --threads times the solve both ways; a bad flag is a one-line error, exit 2."""
    out = run("10_stance_integrators.py", "--threads", "--repeats", "1")
    rows = re.findall(r"^(thrust|landing)\s+(Radau|DOP853)\s+1e-10\s+([\d.]+)\s+(\d+)\s+([\d.e+-]+)$", out, re.M)
    assert {(r[0], r[1]) for r in rows} == {(s, m) for s in ("thrust", "landing") for m in ("Radau", "DOP853")}, out
    for stance in ("thrust", "landing"):
        steps = {r[1]: int(r[3]) for r in rows if r[0] == stance}
        assert steps["DOP853"] < steps["Radau"], out
    assert all(float(r[4]) < 1e-9 for r in rows), out
    assert len(re.findall(r"largest \|eigenvalue\| of the Jacobian: \d+ 1/s", out)) == 2, out
    assert "one thread (ljump)" in out and "unlimited" in out, out
    for args in (("--repeats", "0"), ("--busy",)):
        bad = subprocess.run([sys.executable, str(EXAMPLES / "10_stance_integrators.py"), *args], cwd=ROOT,
                             capture_output=True, text=True, timeout=60)
        assert bad.returncode == 2 and bad.stderr.strip().count("\n") == 0, (args, bad.stderr)
