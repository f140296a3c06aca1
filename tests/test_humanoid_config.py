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


def test_a_key_set_to_its_default_value_keeps_it() -> None:
    """`--set landing.max_vertical_grf=4000` is the default config's value: it used to be taken
    as untouched and the humanoid ran at 3.5 kN. Keys given through ``--set`` (``load_config``'s
    overrides) or ``update_config`` are the user's at any value; a YAML file's are judged by value."""
    import dataclasses

    from ljump.api import update_config
    from ljump.config import config_from_dict, explicit_keys, to_dict

    user = load_config(None, ["landing.max_vertical_grf=4000"])
    assert explicit_keys(user) == {"landing.max_vertical_grf"}
    cfg = humanoid_config(user)
    assert cfg.landing.max_vertical_grf == 4000.0 and cfg.thrust.max_vertical_grf == 3500.0
    via_api = humanoid_config(update_config(load_config(), {"thrust.max_vertical_grf": 4000.0}))
    assert via_api.thrust.max_vertical_grf == 4000.0 and via_api.landing.max_vertical_grf == 3500.0
    # the record is not a field: the dict (result.json's config) and equality ignore it
    assert to_dict(user) == to_dict(load_config()) and user == load_config()
    assert explicit_keys(config_from_dict(to_dict(user))) == frozenset()
    assert explicit_keys(dataclasses.replace(user)) == frozenset()
    # applying the humanoid's settings twice changes nothing
    assert to_dict(humanoid_config(cfg)) == to_dict(cfg)
