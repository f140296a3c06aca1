"""Physical properties of models/humanoid.xml and the MuJoCo loader."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import mujoco
import numpy as np
import pytest

from ljump.control import robot
from ljump.errors import ConfigError
from ljump.sim import model as simmodel

REPO = Path(__file__).resolve().parents[1]

Mj = tuple[mujoco.MjModel, mujoco.MjData]


@pytest.fixture(scope="module")
def mj() -> Mj:
    return simmodel.load_mujoco()


def test_generated_xml_is_up_to_date(humanoid_builder: Any) -> None:
    """models/humanoid.xml is exactly what models/build_humanoid.py writes."""
    text, _ = humanoid_builder.build()
    assert text == (REPO / "models" / "humanoid.xml").read_text()


def test_a_variant_changes_only_what_it_names(humanoid_builder: Any, mj: Mj, tmp_path: Path) -> None:
    """``--torque ankle_pitch=700 --range ankle_pitch=-0.9,0.9 --out FILE``: both ankles' motor,
    force range and joint range change, in MuJoCo and in Pinocchio; nothing else does."""
    out = tmp_path / "ankles.xml"
    assert humanoid_builder.main(["--torque", "ankle_pitch=700", "--range", "ankle_pitch=-0.9,0.9", "--out", str(out)]) == 0
    base, _ = mj
    variant, _ = simmodel.load_mujoco(out)
    assert variant.njnt == base.njnt and variant.nu == base.nu
    np.testing.assert_array_equal(variant.body_mass, base.body_mass)
    for j in range(base.njnt):
        name = base.joint(j).name
        ankle = name.endswith("_ankle_pitch")
        assert np.array_equal(variant.jnt_range[j], [-0.9, 0.9] if ankle else base.jnt_range[j]), name
    for a in range(base.nu):
        name = base.actuator(a).name
        want = [-700.0, 700.0] if name.endswith("_ankle_pitch") else base.actuator_ctrlrange[a]
        assert np.array_equal(variant.actuator_ctrlrange[a], want) and np.array_equal(variant.actuator_forcerange[a], want)
    pin_model, _ = robot.load_pinocchio(out)
    i = pin_model.joints[pin_model.getJointId("left_ankle_pitch")].idx_v
    assert pin_model.effortLimit[i] == 700.0 and pin_model.lowerPositionLimit[i + 1] == -0.9
    assert "VARIANT of models/humanoid.xml: ankle_pitch torque 700 N m" in out.read_text()


@pytest.mark.parametrize(
    "argv, needle",
    [
        (["--torque", "toe=3"], "torque key 'toe'"),
        (["--torque", "knee=-1"], "torque knee='-1'"),
        (["--range", "ankle_pitch=0.5,0.1"], "range ankle_pitch='0.5,0.1'"),
        (["--range", "heel=0,1"], "range key 'heel'"),
        (["--torque", "knee=800"], "out=models/humanoid.xml"),  # a variant never replaces the model
    ],
)
def test_bad_variants_are_one_line_exit_2(humanoid_builder: Any, argv: list[str], needle: str, tmp_path: Path, capsys) -> None:
    before = (REPO / "models" / "humanoid.xml").read_text()
    out = [] if needle.startswith("out=") else ["--out", str(tmp_path / "x.xml")]
    assert humanoid_builder.main(argv + out) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and err.count("\n") == 1 and needle in err
    assert not list(tmp_path.iterdir()) and (REPO / "models" / "humanoid.xml").read_text() == before


def test_total_mass(mj: Mj) -> None:
    m, _ = mj
    assert float(np.sum(m.body_mass)) == pytest.approx(72.6, abs=0.01)


def test_mass_distribution_is_human_like(mj: Mj) -> None:
    """Legs carry ~2 x 19.8 %, the trunk+head ~50 % (de Leva male fractions)."""
    m, _ = mj
    total = float(np.sum(m.body_mass))
    leg = sum(m.body_mass[m.body(f"left_{b}").id] for b in
              ("hip_yaw_link", "hip_roll_link", "thigh", "shank", "ankle_link", "foot_link"))
    assert leg / total == pytest.approx(0.1416 + 0.0433 + 0.0137, abs=1e-3)
    upper = m.body_mass[m.body("torso").id] + m.body_mass[m.body("pelvis").id] + 2 * 0.3
    assert upper / total == pytest.approx(0.4346 + 0.0694, abs=1e-3)


def test_extended_leg_length(mj: Mj) -> None:
    """Zero pose: hip centre to sole 0.975 m, sole on the floor, hips at y = +-0.09."""
    m, d = mj
    mujoco.mj_resetData(m, d)
    mujoco.mj_forward(m, d)
    for side, y in (("right", -0.09), ("left", 0.09)):
        hip = d.site_xpos[m.site(f"{side}_hip").id]
        sole = d.site_xpos[m.site(f"{side}_foot").id]
        assert hip[2] - sole[2] == pytest.approx(0.975, abs=0.005)
        assert sole[2] == pytest.approx(0.0, abs=1e-9)
        assert hip[1] - d.xpos[m.body("pelvis").id][1] == pytest.approx(y, abs=1e-9)
        # the contact spheres' bottoms lie on the sole plane
        for g in simmodel.FOOT_CONTACT_GEOMS[side]:
            gid = m.geom(g).id
            assert d.geom_xpos[gid][2] - m.geom_size[gid][0] == pytest.approx(0.0, abs=1e-9)


def test_standing_com_near_hip_height(mj: Mj) -> None:
    m, d = mj
    mujoco.mj_resetData(m, d)
    mujoco.mj_forward(m, d)
    com = d.subtree_com[m.body("pelvis").id]
    hip = d.site_xpos[m.site("left_hip").id]
    assert 0.0 < com[2] - hip[2] < 0.15
    assert abs(com[1]) < 1e-9


def test_simulation_options(mj: Mj) -> None:
    m, _ = mj
    assert m.opt.timestep <= 1e-3
    assert m.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    for gid in simmodel.foot_contact_geom_ids(m):
        assert m.geom_friction[gid][0] >= 1.0
        assert m.geom_solref[gid][0] >= 2 * m.opt.timestep  # MuJoCo's stability rule
    assert m.geom_friction[m.geom("floor").id][0] >= 1.0


def test_only_feet_can_touch_the_floor(mj: Mj) -> None:
    """contype/conaffinity: feet collide with ground geoms; nothing else collides at all."""
    m, _ = mj
    floor = m.geom("floor").id
    feet = simmodel.foot_contact_geom_ids(m)
    assert len(feet) == 8

    def collides(a: int, b: int) -> bool:
        return bool((m.geom_contype[a] & m.geom_conaffinity[b]) or (m.geom_contype[b] & m.geom_conaffinity[a]))

    robot_geoms = [g for g in range(m.ngeom) if m.geom_bodyid[g] != 0]
    for g in robot_geoms:
        assert collides(g, floor) == (g in feet), m.geom(g).name
        for h in robot_geoms:
            assert not collides(g, h)


def test_every_actuated_joint_has_a_torque_limit(mj: Mj) -> None:
    m, _ = mj
    assert m.nu == len(simmodel.JOINT_NAMES)
    for a in range(m.nu):
        assert m.actuator_ctrllimited[a] and m.actuator_forcelimited[a]
        lo, hi = m.actuator_ctrlrange[a]
        assert lo == -hi and hi > 0
        assert m.actuator_gear[a][0] == 1.0
    idx = simmodel.MjIndex.of(m)
    assert idx.torque_limit[idx.actuator["left_knee"]] >= 600.0
    assert idx.torque_limit[idx.actuator["left_hip_pitch"]] >= 500.0
    assert idx.torque_limit[idx.actuator["left_ankle_pitch"]] >= 400.0


def test_index_tables(mj: Mj) -> None:
    m, _ = mj
    idx = simmodel.MjIndex.of(m)
    assert idx.root_qpos == 0 and idx.root_qvel == 0
    assert [idx.joint_qpos[n] for n in simmodel.JOINT_NAMES] == list(range(7, m.nq))
    assert [idx.joint_qvel[n] for n in simmodel.JOINT_NAMES] == list(range(6, m.nv))
    assert idx.foot_sites == (m.site("right_foot").id, m.site("left_foot").id)


def test_standing_qpos_keeps_soles_flat_on_the_floor(mj: Mj) -> None:
    m, d = mj
    d.qpos[:] = simmodel.standing_qpos(m, knee=0.5)
    mujoco.mj_forward(m, d)
    for sid in simmodel.MjIndex.of(m).foot_sites:
        assert d.site_xpos[sid][2] == pytest.approx(0.0, abs=1e-9)
        np.testing.assert_allclose(d.site_xmat[sid].reshape(3, 3), np.eye(3), atol=1e-9)
    assert d.qpos[2] == pytest.approx(m.qpos0[2] - 0.88 * (1.0 - np.cos(0.25)), abs=1e-12)


def test_missing_files_raise_config_error(tmp_path: Path) -> None:
    with pytest.raises(ConfigError):
        simmodel.load_mujoco(tmp_path / "nope.xml")
    with pytest.raises(ConfigError):
        robot.load_pinocchio(tmp_path / "nope.xml")


def test_index_rejects_a_different_robot() -> None:
    xml = """<mujoco><worldbody><body name="b"><freejoint name="root"/><geom size="0.1"/>
    <body name="c"><joint name="j" type="hinge"/><geom size="0.1"/></body></body></worldbody></mujoco>"""
    with pytest.raises(ConfigError):
        simmodel.MjIndex.of(mujoco.MjModel.from_xml_string(xml))


def test_a_variant_that_cannot_be_written_is_one_line_exit_2(humanoid_builder: Any, tmp_path: Path, capsys) -> None:
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    assert humanoid_builder.main(["--torque", "knee=800", "--out", str(blocker / "x.xml")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: out=") and err.count("\n") == 1
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a_file"]


def test_a_variant_in_a_new_directory(humanoid_builder: Any, tmp_path: Path) -> None:
    out = tmp_path / "new" / "knees.xml"
    assert humanoid_builder.main(["--torque", "knee=800", "--out", str(out)]) == 0
    model, _ = simmodel.load_mujoco(out)
    assert model.actuator("left_knee").ctrlrange[1] == 800.0 and not out.with_name("knees.xml.tmp").exists()
