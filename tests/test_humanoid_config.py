"""The humanoid's plan config: HUMANOID_JUMP_SETTINGS on top of the default, a user's changes kept."""

from ljump.config import load_config
from ljump.sim.plans import HUMANOID_JUMP_SETTINGS, humanoid_config


def test_the_default_config_gets_every_humanoid_setting() -> None:
    for cfg in (humanoid_config(None), humanoid_config(load_config())):
        assert cfg.landing.min_com_height == HUMANOID_JUMP_SETTINGS["landing.min_com_height"] == 0.85
        assert cfg.thrust.max_vertical_grf == HUMANOID_JUMP_SETTINGS["thrust.max_vertical_grf"]
        assert cfg.landing.return_mode == "least_squares"


def test_a_key_the_user_changed_keeps_the_users_value() -> None:
    """`--set landing.min_com_height=0.9` (pinned by the humanoid settings) used to be replaced by
    0.85 without a word; a key the settings do not pin passes through either way."""
    user = load_config(None, ["landing.min_com_height=0.9", "landing.bounds.theta=[0.15,0.785]"])
    cfg = humanoid_config(user)
    assert cfg.landing.min_com_height == 0.9
    assert tuple(cfg.landing.bounds.theta) == (0.15, 0.785)
    # the other humanoid settings still apply
    assert cfg.thrust.min_com_height == 0.85 and cfg.landing.max_vertical_grf == 3500.0
