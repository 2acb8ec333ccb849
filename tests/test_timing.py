"""The stage profile: nested stages count exclusively; the profile file is summed, bad lines refused."""

from __future__ import annotations

import json
import time

import pytest

from wlcli import timing
from wlcli.errors import WlError
from wlcli.experiment.bench import read_profile


def test_nested_stages_count_their_time_once(monkeypatch):
    monkeypatch.setattr(timing, "ENABLED", True)
    monkeypatch.setattr(timing, "_TOTALS", {})
    with timing.stage("outer"):
        time.sleep(0.02)
        with timing.stage("inner"):
            time.sleep(0.05)
    t = timing.totals()
    assert 0.045 <= t["inner"] < 0.2
    assert 0.015 <= t["outer"] < t["inner"]  # the inner 0.05 s are not counted twice


def test_off_by_default_counts_nothing(monkeypatch):
    monkeypatch.setattr(timing, "ENABLED", False)
    monkeypatch.setattr(timing, "_TOTALS", {})
    with timing.stage("x"):
        pass
    assert timing.totals() == {}


def test_the_profile_file_is_summed_with_other_for_untimed_wall_time(tmp_path):
    path = tmp_path / "p.jsonl"
    lines = [
        {"argv": ["evaluate"], "wall_s": 10.0, "stages": {"compile": 4.0, "scoring": 1.0}},
        {"argv": ["evolve"], "wall_s": 30.0, "stages": {"compile": 6.0, "replay": 20.0}},
    ]
    path.write_text("\n".join(json.dumps(x) for x in lines) + "\n")
    out = read_profile(path)
    by = {r["stage"]: r for r in out["stages"]}
    assert out["commands"] == 2 and out["wall_s"] == 40.0
    assert by["replay"]["seconds"] == 20.0 and by["compile"]["seconds"] == 10.0
    assert by["other"]["seconds"] == 9.0 and by["replay"]["share"] == 0.5
    assert [r["stage"] for r in out["stages"]][0] == "replay"
    path.write_text("not json\n")
    with pytest.raises(WlError, match="line 1"):
        read_profile(path)
