"""wlcli.paths: output folders checked before work, names made safe, records refused with NaN."""

import json
import math

import pytest

from wlcli.errors import WlError
from wlcli.paths import check_out_dir, check_out_file, json_text, safe_name, write_json_atomic


@pytest.mark.parametrize(
    ("name", "safe"),
    [("../../x", "x"), ("ant", "ant"), ("my problem/v2", "my-problem-v2"), ("..", "unnamed"), ("", "unnamed"),
     (".hidden", "hidden"), ("a\x00b", "a-b"), ("w-learning-full", "w-learning-full")],
)  # fmt: skip
def test_safe_name_is_one_plain_component(name, safe):
    assert safe_name(name) == safe
    assert "/" not in safe_name(name) and not safe_name(name).startswith(".")


def test_out_dir_refuses_empty_file_and_unwritable(tmp_path):
    a_file = tmp_path / "f"
    a_file.write_text("x")
    with pytest.raises(WlError, match="empty"):
        check_out_dir("", "--out")
    with pytest.raises(WlError, match="is a file"):
        check_out_dir(a_file, "--out")
    with pytest.raises(WlError, match="is a file, so no folder"):
        check_out_dir(a_file / "sub" / "deeper", "--out")
    with pytest.raises(WlError, match="cannot write|not writable"):
        check_out_dir("/proc/wl-out", "--out")
    deep = tmp_path / "new" / "deeper"
    assert check_out_dir(deep, "--out") == deep
    assert not (tmp_path / "new").exists()  # checked, nothing created


def test_out_file_refuses_a_folder(tmp_path):
    with pytest.raises(WlError, match="is a folder"):
        check_out_file(tmp_path, "--figure")
    assert check_out_file(tmp_path / "x.png", "--figure") == tmp_path / "x.png"


def test_json_refuses_nan_and_writes_nothing(tmp_path):
    with pytest.raises(WlError, match=r"calibration\.target is nan"):
        json_text({"calibration": {"target": math.nan}})
    with pytest.raises(WlError, match=r"scores\[1\] is inf"):
        json_text({"scores": [1.0, math.inf]})
    path = tmp_path / "r.json"
    path.write_text('{"old": 1}')
    with pytest.raises(WlError):
        write_json_atomic(path, {"x": math.nan})
    assert json.loads(path.read_text()) == {"old": 1}  # the old file is untouched
    write_json_atomic(path, {"x": 1.5})
    assert json.loads(path.read_text()) == {"x": 1.5}
    assert [p.name for p in tmp_path.iterdir()] == ["r.json"]  # no temporary file left
