"""`sg.walk` equals `safegait walk`: the summary of `--json`, and `trajectory.csv` to its
printed digits."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import safegait as sg
from conftest import REPO, assert_same, cli_json

# Wall-clock keys of the walk summary: plan_ms {median, max}, learn_ms, plan_details[].plan_ms.
WALK_TIMING = {"plan_ms", "learn_ms"}


@pytest.mark.parametrize("scenario,open_loop", [("stairs", False), ("stone", True)])
def test_walk_equals_cli(cli: Path, tmp_path: Path, scenario: str, open_loop: bool) -> None:
    args = ["walk", scenario, "--json", "--out", str(tmp_path), "--no-plots"]
    if open_loop:
        args.append("--open-loop")
    summary = cli_json(cli, *args, ok=(0, 3))
    result = sg.walk(scenario, open_loop=open_loop)
    assert_same(summary, result.summary, skip=WALK_TIMING)
    assert result.summary["mode"] == ("open_loop" if open_loop else "closed_loop")
    table = sg.read_csv(tmp_path / "trajectory.csv")
    tr = result.trajectory
    n = len(table["t"])
    assert tr["t"].shape == (n,) and tr["com"].shape == (n, 3)
    pairs = {
        "t": tr["t"],
        "cycle": tr["cycle"],
        "cx": tr["com"][:, 0],
        "cy": tr["com"][:, 1],
        "cz": tr["com"][:, 2],
        "dcx": tr["com_vel"][:, 0],
        "ddcz": tr["com_acc"][:, 2],
        "ref_cx": tr["com_ref"][:, 0],
        "ref_cz": tr["com_ref"][:, 2],
        "dcm_x": tr["dcm"][:, 0],
        "dcm_ref_y": tr["dcm_ref"][:, 1],
        "dcm_x_lo": tr["dcm_lo"][:, 0],
        "dcm_x_hi": tr["dcm_hi"][:, 0],
        "dcm_y_lo": tr["dcm_lo"][:, 1],
        "dcm_y_hi": tr["dcm_hi"][:, 1],
        "cop_x": tr["cop"][:, 0],
        "cop_ref_y": tr["cop_ref"][:, 1],
        "support_z": tr["support_z"],
        "omega": tr["omega"],
        "left_x": tr["left_foot"][:, 0],
        "right_z": tr["right_foot"][:, 2],
        "left_contact": tr["left_contact"].astype(float),
        "right_contact": tr["right_contact"].astype(float),
    }
    for name, values in pairs.items():
        digits = 3 if name == "t" else 6
        assert np.max(np.abs(values - table[name])) <= 0.5 * 10.0**-digits + 1e-12, name
    assert list(tr["phase"]) == list(table["phase"])
    assert tr["cycle"].dtype == np.int64 and tr["left_contact"].dtype == np.bool_
    # Attributes are the trajectory's arrays.
    np.testing.assert_array_equal(result.com, tr["com"])
    with pytest.raises(AttributeError):
        getattr(result, "no_such_array")  # noqa: B009


def test_walk_from_toml_text_and_path(tmp_path: Path) -> None:
    text = (REPO / "scenarios" / "stairs.toml").read_text()
    by_name = sg.walk("stairs")
    by_text = sg.walk(text)
    path = tmp_path / "stairs.toml"
    path.write_text(text)
    by_path = sg.walk(path)
    assert by_text.summary["scenario_file"] == "<string>"
    assert by_path.summary["scenario_file"] == str(path)
    for other in (by_text, by_path):
        assert_same(by_name.summary, other.summary, skip=WALK_TIMING | {"scenario_file"})
        np.testing.assert_array_equal(by_name.com, other.com)
    s = by_name.summary
    assert s["stopped"] is True and s["fell"] is False and s["steps"] > 0
    # A scenario TOML with an error names its line and key.
    bad = text.replace("rise_m = 0.1", 'rise_m = "high"')
    with pytest.raises(sg.InputError) as info:
        sg.walk(bad)
    assert info.value.file == "<string>" and info.value.line is not None


def test_walk_with_a_baseline_generator(cli: Path) -> None:
    summary = cli_json(cli, "walk", "stone", "--generator", "lqr_dcm", "--json", ok=(0, 3))
    result = sg.walk("stone", generator="lqr_dcm")
    assert_same(summary, result.summary, skip=WALK_TIMING)
    with pytest.raises(sg.InputError) as info:
        sg.walk("stone", generator="nope")
    assert info.value.field == "generator"
