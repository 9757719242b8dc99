"""bench_multiskill: the turn-conditioned clip shares against hand-computed numbers, and each of its
three reports (multi-clip heading, skill selector, composite) run end to end on tiny untrained runs."""

import math

import pytest
import torch

from mimic.commands import bench_multiskill
from mimic.commands.replay import replay
from tests.test_composite import save_tiny_run


def test_turn_clip_shares_hand_values():
    names = ["walk_forward", "turn_left0", "turn_right0"]
    relative = torch.tensor([[30.0, -30.0, 0.0, 5.0], [25.0, -25.0, 40.0, 2.0]])  # [T=2, N=4] deg, + = left
    winner = torch.tensor([[1, 2, 0, 0], [0, 1, 1, 2]])
    counted = torch.tensor([[True, True, True, True], [True, True, True, False]])
    shares = bench_multiskill.turn_clip_shares(relative, winner, counted, names, turn_deg=20.0)
    # Turns (> 20 deg): left/turn_left0, right/turn_right0, left/walk_forward, right/turn_left0, left/turn_left0.
    assert shares["turn_steps"] == 5 and shares["turn_share"] == pytest.approx(4 / 5)
    assert shares["side_share"] == pytest.approx(3 / 5)
    # Straight (< 10 deg): both won by the forward clip; the last env's second step does not count.
    assert shares["straight_steps"] == 2 and shares["straight_share"] == 1.0
    none = bench_multiskill.turn_clip_shares(relative, winner, torch.zeros_like(counted), names, 20.0)
    assert math.isnan(none["turn_share"]) and none["turn_steps"] == 0


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    root = tmp_path_factory.mktemp("bench")
    save_tiny_run(root / "heading", "skill=walk_turns", "task=heading", "env.eval_horizon_s=1")
    save_tiny_run(root / "selector", "skill=walk_run_jump_kick", "task=skill_selector", "env.eval_horizon_s=0.5")
    save_tiny_run(root / "walk", "skill=walk")
    save_tiny_run(root / "getup_faceup", "skill=getup_faceup")
    (root / "c.yaml").write_text("experts: [walk, getup_faceup]\ntemperature: 1.0\nselection: argmax\n")
    return root


def test_heading_report(runs, capsys):
    out = runs / "bars.md"
    assert bench_multiskill.main(["heading", "--run", str(runs / "heading"), "--episodes", "2", "--seconds", "1",
                                 "--out", str(out), "--card", "a CPU"]) == 0
    text = out.read_text()
    assert "measured by `scripts/bench_multiskill.py` on a CPU" in text
    for row in ("| heading error |", "| NR |", "turning clips' share of the wins on turns", "turn_left0"):
        assert row in text


def test_selector_report(runs, capsys):
    assert bench_multiskill.main(["selector", "--run", str(runs / "selector"), "--episodes", "2", "--seconds", "1",
                                 "--switch-every", "0.5"]) == 0
    text = capsys.readouterr().out
    for row in ("| walk alone", "| run alone", "| jump alone", "| kick alone", "| switching every 0.5 s for 1 s"):
        assert row in text
    with pytest.raises(SystemExit, match="not a skill-selector run"):
        bench_multiskill.main(["selector", "--run", str(runs / "walk")])


def test_composite_report(runs, capsys):
    assert bench_multiskill.main(["composite", str(runs / "c.yaml"), "--root", str(runs), "--trials", "2",
                                 "--seconds", "1", "--push-at", "0.3", "--walk-window", "0.3"]) == 0
    text = capsys.readouterr().out
    assert "| got up and walked on (all trials) |" in text and "acting share after the push" in text


def test_replay_writes_the_requested_skill_on_screen(runs, tmp_path):
    out = tmp_path / "selector.mp4"
    result = replay([f"run={runs / 'selector'}", f"out={out}", "seconds=0.3", "switch_every=0.1",
                     "backend=matplotlib"])
    assert out.is_file() and result["frames"] == result["episode_length"] + 1
