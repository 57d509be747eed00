"""Segment tables and body scaling against the published figures."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import gaitlab
from gaitlab.body.segments import TABLES, SegmentRow, combine_rows
from gaitlab.errors import AnthropometryError
from tests.conftest import make_body


@pytest.mark.parametrize("name", sorted(TABLES))
def test_mass_fractions_sum_to_one(name: str) -> None:
    assert TABLES[name].total_mass_fraction == pytest.approx(1.0, abs=2e-4)


@pytest.mark.parametrize("name", sorted(TABLES))
def test_scaled_total_mass_is_body_mass(name: str) -> None:
    body = gaitlab.build_body(68.3, 1.71, name)
    assert body.total_mass_kg == pytest.approx(68.3, rel=1e-12)


def test_winter_figures() -> None:
    body = gaitlab.build_body(80.0, 1.80)
    thigh = body.segments["thigh_r"]
    assert thigh.mass_kg == pytest.approx(0.100 * 80.0)
    assert thigh.length_m == pytest.approx((0.530 - 0.285) * 1.80)
    assert thigh.com_m[1] == pytest.approx(-0.433 * thigh.length_m)
    assert thigh.inertia_kgm2 == pytest.approx(8.0 * (0.323 * thigh.length_m) ** 2)
    assert body.leg_length_m == pytest.approx(0.530 * 1.80)
    assert body.shoulder_height_m + body.leg_length_m == pytest.approx(0.818 * 1.80)


def test_deleva_merged_trunk_keeps_mass_and_moves_com_up() -> None:
    rows = TABLES["deleva-male"].rows
    assert rows["trunk"].mass == pytest.approx(0.4346 + 0.0694)
    # the head lifts the trunk's CoM above the trunk-alone value (1 - 0.4486) * 603.3 mm
    assert rows["trunk"].com_z > (1 - 0.4486) * 603.3 / 1741
    assert rows["forearm_hand"].mass == pytest.approx(0.0162 + 0.0061)


def test_combine_rows_parallel_axis() -> None:
    a = SegmentRow(1.0, 1.0, 0.0, 0.0, 0.0)
    combined = combine_rows([(a, 0.0, 0.0), (a, 0.0, 2.0)])
    assert combined.mass == 2.0
    assert combined.com_z == pytest.approx(1.0)
    assert combined.gyration == pytest.approx(1.0)  # two unit masses 1 m from the centre


def test_paper_table_puts_com_mid_length() -> None:
    body = make_body("paper")
    for link in ("thigh_l", "shank_r", "upper_arm_l", "forearm_hand_r"):
        seg = body.segments[link]
        assert seg.com_m[1] == pytest.approx(-0.5 * seg.length_m)
    assert body.segments["trunk"].com_m[1] == pytest.approx(0.5 * body.segments["trunk"].length_m)


def test_body_is_frozen() -> None:
    body = make_body()
    with pytest.raises(dataclasses.FrozenInstanceError):
        body.mass_kg = 1.0  # type: ignore[misc]
    with pytest.raises(TypeError):
        body.segments["trunk"] = body.segments["thigh_r"]  # type: ignore[index]


@pytest.mark.parametrize(
    ("mass", "height", "message"),
    [
        (0.0, 1.75, "body mass must be in (0, 500] kg, got 0.0"),
        (-5.0, 1.75, "body mass must be in (0, 500] kg, got -5.0"),
        (float("nan"), 1.75, "body mass must be in (0, 500] kg, got nan"),
        (75.0, 0.4, "body height must be in [0.5, 2.5] m, got 0.4"),
        (75.0, 2.6, "body height must be in [0.5, 2.5] m, got 2.6"),
    ],
)
def test_bad_anthropometry(mass: float, height: float, message: str) -> None:
    with pytest.raises(AnthropometryError) as err:
        gaitlab.build_body(mass, height)
    assert str(err.value) == message
    assert isinstance(err.value, gaitlab.GaitlabError)


def test_unknown_table_lists_valid_ones() -> None:
    with pytest.raises(
        AnthropometryError, match="unknown segment table 'dempster'; valid tables are: winter, deleva-male"
    ):
        gaitlab.build_body(75.0, 1.75, "dempster")


def test_ground_pivot_fraction() -> None:
    heel = make_body(ground_pivot=0.0)
    toe = make_body(ground_pivot=1.0)
    assert heel.ground_pivot_m == pytest.approx(-heel.heel_m)
    assert toe.ground_pivot_m == pytest.approx(toe.toe_m)
    assert make_body().ground_pivot_m == 0.0
    with pytest.raises(AnthropometryError, match="ground_pivot is a fraction"):
        make_body(ground_pivot=1.5)
    assert np.isfinite(heel.ground_pivot_m)
