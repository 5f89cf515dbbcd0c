"""`sg.compare` equals `safegait compare --json` (apart from wall-clock times)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest
import safegait as sg
from conftest import assert_same, cli_json


def untimed(v: Any) -> Any:
    """``v`` without its wall-clock measurements: keys naming a time, and the evidence and
    verdict of the claim about speed."""
    if isinstance(v, dict):
        out = {}
        for k, x in v.items():
            if "time" in k or k.endswith("_ms"):
                continue
            out[k] = untimed(x)
        if out.get("id") == "lc_kmp_cheapest_with_safety":
            out.pop("evidence", None)
            out.pop("verdict", None)
        return out
    if isinstance(v, list):
        return [untimed(x) for x in v]
    return v


def test_compare_equals_cli(cli: Path) -> None:
    want = cli_json(cli, "compare", "--task", "task1", "--json")
    got = sg.compare("task1")
    assert list(got) == list(want)
    assert_same(untimed(want), untimed(got), skip=set())
    for method in ("lc_kmp", "vanilla_lmpc", "lmpc_safe", "nmpc_sqp", "lqr_dcm"):
        assert got[method]["time_ms"]["runs"] == 20
    assert got["lc_kmp"]["safe"] is True
    with pytest.raises(sg.InputError) as info:
        sg.compare("task1", runs=3)
    assert info.value.field == "runs"
