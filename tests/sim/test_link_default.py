"""The campaign's default arm is the link's arm side in process (`EpisodeSettings(arm="link")`):
a campaign streamed over loopback to an arm server the test starts and stops gives the same
episodes as the default campaign for the same seed (issue 16); `--direct` is the old arm."""

from __future__ import annotations

import pytest

from tests.link.helpers import KEY
from wambat.errors import InputError
from wambat.link.client import ArmClient
from wambat.link.server import ArmServer
from wambat.sim.campaign import CampaignSettings, run_campaign
from wambat.sim.closed_loop import EpisodeSettings
from wambat.sim.link_backend import SimulatedWam
from wambat.sim.linked import run_linked_campaign

THROWS = 2      # the first throws of seed 0


def test_streamed_campaign_equals_the_default_campaign(arm):
    settings = CampaignSettings(EpisodeSettings(arm="link", record_series=False),
                                throws=THROWS, seed=0, workers=1)
    default = run_campaign(settings, progress=False)
    with ArmServer(arm, SimulatedWam(arm), KEY, clock="simulated") as server:
        with ArmClient(server.address, KEY) as client:
            streamed = run_linked_campaign(settings, client, progress=False)
        accepted = server.stats.accepted_segments
    assert [e.record() for e in streamed.episodes] == [e.record() for e in default.episodes]
    assert accepted == sum(e.plans for e in default.episodes) > 0   # each plan through the link
    assert default.summary()["arm"] == "link"


def test_the_arm_setting_is_checked_and_the_cli_defaults_to_the_link(capsys):
    from wambat.cli import build_parser, main

    with pytest.raises(InputError, match="arm = 'wam'"):
        EpisodeSettings(arm="wam")
    assert EpisodeSettings().arm == "direct"              # the library's own default
    args = build_parser("campaign").parse_args(["campaign"])
    assert args.direct is False and args.arm is None      # the CLI: the link's arm side
    assert main(["campaign", "--quiet", "--rest", "ready"]) == 2
    assert "--rest ready needs --direct" in capsys.readouterr().err
    assert main(["campaign", "--quiet", "--direct", "--arm", "local"]) == 2
    assert "--direct" in capsys.readouterr().err
