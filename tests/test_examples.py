"""Each script in examples/ runs with --fast, exits 0 and prints (and writes) its results."""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path


ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"


def run(script: str, *args: str) -> str:
    res = subprocess.run([sys.executable, str(EXAMPLES / script), "--fast", *args], cwd=ROOT,
                         capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, f"{script} failed:\n{res.stdout[-2000:]}\n{res.stderr[-2000:]}"
    return res.stdout


def test_every_example_has_a_docstring_and_fast_flag() -> None:
    scripts = sorted(EXAMPLES.glob("[0-9][0-9]_*.py"))
    assert len(scripts) == 8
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
                             ("--run-com-offset", "0.5", "com_offset"), ("--jump-com-offset", "nan", "com_offset"),
                             ("--approach-speed-error", "2", "approach_speed_error")):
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
    maps onto the template's."""
    out = run("06_approach_apex.py")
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


def test_example7_stance_trace() -> None:
    """The thrust of a short run-jump-run, window by window: the header, the impulse line and a
    row per 10 ms; a bad --stance is a one-line error with exit status 2."""
    out = run("07_stance_trace.py", "--stance", "thrust")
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


def test_example8_branch_screen(tmp_path: Path) -> None:
    """Seed 0's run-jump-run branched in the jump's flight: the unchanged copy repeats the base
    run to the bit (nudged or not), the slow-ramp copy is the same up to the landing's liftoff
    and then runs on otherwise; a bad variant or baseline file is a one-line error with exit status 2."""
    rows = tmp_path / "branch.json"
    batch = tmp_path / "batch.json"  # an examples/05 batch whose seed 0 no run repeats (no span)
    batch.write_text(json.dumps({"jumps": [{"seed": 0, "outcome": "completed", "span": None}]}))
    out = run("08_branch_screen.py", "--nudges", "1", "--json", str(rows), "--baseline", str(batch))
    assert "1 of 1 runs reached the branch point" in out, out
    assert f"base against {batch}: 0 of 1 common seeds with the same outcome and span" in out, out
    assert re.search(r"base: completed [0-2] of 2 draws", out), out  # the base run and its nudged copy
    doc = json.loads(rows.read_text())
    assert doc["complete"] and doc["seeds_done"] == 1 and not (tmp_path / "branch.json.tmp").exists()
    variants = doc["variants"]
    assert set(variants) == {"base", "unchanged", "slow_ramp", "base~1", "unchanged~1", "slow_ramp~1"}
    assert variants["unchanged~1"][0] == variants["base~1"][0]  # the same nudge, the same run
    base, same, ramp = (variants[name][0] for name in ("base", "unchanged", "slow_ramp"))
    assert base["branched"] and same == base
    assert ramp["touchdown"] == base["touchdown"] and ramp["rotation"] == base["rotation"]
    assert ramp["run_on_late_ms"][0] == base["run_on_late_ms"][0]  # the first run-on touchdown: placed before the ramp acts
    assert ramp["run_on_late_ms"][1:] != base["run_on_late_ms"][1:]
    bad = subprocess.run([sys.executable, str(EXAMPLES / "08_branch_screen.py"), "--variant", "x:settings.nope=1"],
                         cwd=ROOT, capture_output=True, text=True, timeout=60)
    assert bad.returncode == 2 and bad.stderr.strip().count("\n") == 0, bad.stderr
    assert "--variant='x:settings.nope=1' is not allowed" in bad.stderr
    not_a_batch = tmp_path / "not_a_batch.json"
    not_a_batch.write_text("[1, 2]")
    bad = subprocess.run([sys.executable, str(EXAMPLES / "08_branch_screen.py"), "--baseline", str(not_a_batch)],
                         cwd=ROOT, capture_output=True, text=True, timeout=60)
    assert bad.returncode == 2 and bad.stderr.strip().count("\n") == 0, bad.stderr
    assert f"--baseline={str(not_a_batch)!r} is not allowed" in bad.stderr
