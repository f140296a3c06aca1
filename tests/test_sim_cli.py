"""``ljump simulate``: input errors, and a short --scenario run that writes sim.json + figures."""

from __future__ import annotations

import json

import pytest

from ljump.cli import main


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (["simulate"], "--scenario is required"),
        (["simulate", "--speed", "0"], "speed=0.0"),
        (["simulate", "--speed", "6", "--gap", "-1"], "gap=-1.0"),
        (["simulate", "--plan", "x/result.json"], "plan='x/result.json'"),
        (["simulate", "--scenario", "stand", "--viewer"], "--viewer"),
        (["simulate", "--scenario", "stand", "--duration", "-1"], "duration=-1.0"),
        (["simulate", "--scenario", "stand", "--speed", "6"], "cannot be combined"),
        (["simulate", "--scenario", "stand", "--video", "out.gif"], "video='out.gif'"),
        (["simulate", "--scenario", "stand", "--toe-off"], "toe_off=True"),
        (["simulate", "--scenario", "stand", "--model", "models/humanoid.xml"], "model='models/humanoid.xml'"),
        (["simulate", "--speed", "6", "--gap", "1.7", "--model", "no/such.xml"], "model='no/such.xml'"),
    ],
)
def test_bad_input_is_one_line_exit_2(argv, needle, capsys) -> None:
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and err.count("\n") == 1 and needle in err


def test_unknown_scenario_is_a_usage_error(capsys) -> None:
    with pytest.raises(SystemExit) as exc:
        main(["simulate", "--scenario", "moonwalk"])
    assert exc.value.code == 2
    assert "moonwalk" in capsys.readouterr().err


def test_short_stand_writes_sim_json_figures_and_video(tmp_path, capsys) -> None:
    pytest.importorskip("mujoco")
    pytest.importorskip("imageio_ffmpeg")
    out = tmp_path / "run"
    video = tmp_path / "stand.mp4"
    rc = main(["simulate", "--scenario", "stand", "--duration", "0.4", "--out", str(out), "--video", str(video)])
    assert rc == 0, capsys.readouterr()
    doc = json.loads((out / "sim.json").read_text())
    for key in ("fell", "completed", "scenario", "approach_speed", "final_speed", "max_torque_ratio",
                "realtime_factor", "controller_tick_ms", "tracking", "qp_failures", "steps",
                "measured_span", "template_span"):
        assert key in doc
    assert doc["scenario"] == "stand" and doc["completed"] is True and doc["fell"] is False
    assert doc["approach_speed"] is None and doc["final_speed"] is None
    assert doc["duration"] == pytest.approx(0.4)
    assert set(doc["controller_tick_ms"]) == {"median", "p95"} and doc["controller_tick_ms"]["median"] > 0
    assert 0.0 < doc["max_torque_ratio"] < 1.0
    for name in ("sim_com.png", "sim_grf.png", "sim_torques.png"):
        assert (out / name).stat().st_size > 1000
    assert not list(out.glob(".*"))  # no temporary files left behind
    assert video.stat().st_size > 1000
    import imageio_ffmpeg

    reader = imageio_ffmpeg.read_frames(str(video))
    meta = next(reader)
    frames = sum(1 for _ in reader)
    assert meta["size"] == (640, 480)
    assert 10 <= frames <= 14  # 0.4 s at 30 fps
