"""bench_skills report (mimic.bench.skills): every run scored under both imitation rewards (the run's task's reward
options, the root re-synced at each cycle), the released reward's terms, and Table 2's numbers for the humanoid
only."""

import re

import pytest
from omegaconf import OmegaConf

from mimic.bench import skills
from mimic.commands import bench_skills
from mimic.config import compose_config, run_config
from tests.bench_scripts import tiny_run


def saved(*overrides):
    return OmegaConf.to_container(compose_config(*overrides), resolve=True)


def plain(node):
    return OmegaConf.to_container(node, resolve=True)


def test_yardstick_takes_the_reward_file_and_the_tasks_reward_options():
    run = saved("character=dragon", "task=heading", "env.sync_root_position=false", "reward=paper")
    release = skills.yardstick_config(run, "deepmimic_release")
    assert release.reward.terms.root.weight == 0.2 and release.reward.include_root_rotation
    assert release.reward.terms.com.frame == "heading"  # conf/task/heading.yaml's, over the release's world
    assert release.env.sync_root_position and release.character.name == "dragon" and release.task.name == "heading"
    assert not run["env"]["sync_root_position"] and run["reward"]["terms"]["pose"]["weight"] == 0.65  # not changed
    paper = skills.yardstick_config(saved("reward=deepmimic_release"), "paper")
    assert "root" not in paper.reward.terms and paper.reward.terms.end_effector.frame == "world"
    with pytest.raises(SystemExit, match="no imitation reward 'nope'"):
        skills.yardstick_config(run, "nope")


def test_yardstick_of_the_runs_own_reward_changes_only_the_root_sync():
    run = saved("reward=deepmimic_release", "task=heading", "env.sync_root_position=false")
    own, scored = plain(run_config(run)), plain(skills.yardstick_config(run, "deepmimic_release"))
    assert scored["env"].pop("sync_root_position") and not own["env"].pop("sync_root_position")
    assert scored == own


@pytest.mark.parametrize("overrides, name", [((), "deepmimic_release"), (("task=heading",), "paper"),
                                             (("reward=paper",), "paper"),
                                             (("reward=deepmimic_release",), "deepmimic_release"),
                                             (("reward.terms.pose.weight=0.3",), "custom")])
def test_trained_reward_names_the_reward_file(overrides, name):
    assert skills.trained_reward(saved(*overrides)) == name


def test_paper_table_is_the_humanoids_pure_imitation_only(tmp_path):
    table = skills.load_paper_table()
    assert skills.paper_row(table, "humanoid", "walk") == {"nr": 0.985, "samples_m": 61}
    assert skills.paper_row(table, "dragon", "walk") == {}
    assert skills.paper_row(table, "humanoid", "walk", task="heading") == {}
    assert skills.paper_row(table, "humanoid", "glide") == {}
    flat = tmp_path / "flat.yaml"
    flat.write_text("walk: {nr: 0.985, samples_m: 61}\n")
    with pytest.raises(SystemExit, match="'walk' must map skill"):
        skills.load_paper_table(flat)


def test_terms_cell_is_in_the_headers_order():
    result = {"reward_pose": 0.981, "reward_velocity": 0.87, "reward_end_effector": 0.93, "reward_root": 0.214,
              "reward_com": 0.92}
    assert skills.terms_cell(result) == "0.98 / 0.87 / 0.93 / 0.21 / 0.92"
    assert skills.terms_cell({"reward_pose": 0.5}) == "0.50 / - / - / - / -"
    assert skills.terms_cell("does not fit") == "-"


@pytest.fixture(scope="module")
def table(tmp_path_factory):
    root = tmp_path_factory.mktemp("skills")
    tiny_run(root / "walk_release", "reward=deepmimic_release", "env.eval_horizon_s=0.2", nr=0.5, length=7)
    tiny_run(root / "dragon_heading", "character=dragon", "task=heading", "env.eval_horizon_s=0.2", nr=0.25,
             length=3)
    out = root / "SKILLS.md"
    assert bench_skills.main(["report", "--root", str(root), "--out", str(out), "--eval-episodes", "2",
                              "--card", "a CPU"]) == 0
    lines = out.read_text().splitlines()
    columns = [c.strip() for c in lines[2].strip("|").split("|")]
    rows = {cells[0]: dict(zip(columns, cells)) for cells in
            ([c.strip() for c in line.strip("|").split("|")] for line in lines[4:])}
    return lines[0], rows


NR_CELL = re.compile(r"^\**\d\.\d{3} \(\d+\)\**$")


def test_report_scores_every_run_under_both_rewards(table):
    header, rows = table
    assert "`env.sync_root_position=true`" in header and "pose / velocity / end_effector / root / com" in header
    walk = rows["walk_release"]
    assert walk["trained with"] == "deepmimic_release" and walk["task"] == "none"
    assert walk["NR, own reward"] == "0.500 (7) at 0.0M"  # the last evaluation in metrics.csv, at 200 samples
    assert NR_CELL.match(walk["NR, paper"]) and NR_CELL.match(walk["NR, deepmimic_release"])
    assert walk["NR, paper"] != walk["NR, deepmimic_release"].strip("*")
    assert re.fullmatch(r"(\d\.\d\d / ){4}\d\.\d\d", walk["release terms: pose / velocity / end_effector / root / com"])
    assert walk["horizon (steps)"] == "6"


def test_report_leaves_the_papers_cells_empty_for_another_character(table):
    _, rows = table
    assert (rows["walk_release"]["paper NR"], rows["walk_release"]["paper samples"]) == ("0.985", "61M")
    dragon = rows["dragon_heading"]
    assert dragon["character"] == "dragon" and dragon["trained with"] == "paper"
    for column in ("paper NR", "paper samples", "samples to the paper's NR"):
        assert dragon[column] == "-"
    assert NR_CELL.match(dragon["NR, paper"])
    # The released reward takes its joint weights from the character: that yardstick fits the dragon too.
    assert NR_CELL.match(dragon["NR, deepmimic_release"])


def test_own_reward_nr_is_the_last_evaluation_else_the_checkpoint_evaluated(monkeypatch):
    rows = [{"eval_nr": 0.4, "eval_episode_length": 30.0}, {"eval_nr": float("nan")},
            {"eval_nr": 0.6, "eval_episode_length": 300.0}, {"eval_nr": float("nan")}]
    rows = [{**row, "samples": 100.0 * i} for i, row in enumerate(rows, start=1)]
    own = skills.own_reward_result("run", rows, "cpu", 8)
    assert own == {"nr": 0.6, "episode_length": 300.0, "samples": 300.0}
    assert skills.own_cell(own, 300.0) == "0.600 (300)" and skills.own_cell(own, 4e6) == "0.600 (300) at 0.0M"
    evaluated = {"nr": 0.1, "episode_length": 5.0, "samples": 400.0}
    monkeypatch.setattr(skills, "evaluate_run", lambda run, device, episodes: evaluated)
    assert skills.own_reward_result("run", rows[1:2], "cpu", 8) == evaluated
