"""scripts/plot.py on a run, a sweep directory, a folder of runs as bench_skills.py packs them, and chosen runs."""

import pytest

from mimic.commands import plot as plot_program


def load_plot():
    return plot_program


def write_run(path, nr_scale, overrides=None):
    path.mkdir(parents=True)
    rows = ["iteration,samples,wall_s,reward_mean,episode_length_mean,eval_nr,eval_episode_length"]
    for i in range(1, 5):
        nr, length = ("", "") if i % 2 else (f"{nr_scale * i / 4:.3f}", f"{30 * i}")
        rows.append(f"{i},{i * 100},{i * 1.5},{0.1 * i},{10 * i},{nr},{length}")
    (path / "metrics.csv").write_text("\n".join(rows) + "\n")
    if overrides:
        (path / ".hydra").mkdir()
        (path / ".hydra" / "overrides.yaml").write_text("".join(f"- {o}\n" for o in overrides))


def test_plot_run_and_sweep(tmp_path):
    plot = load_plot()
    write_run(tmp_path / "single", 1.0)
    out = plot.plot(tmp_path / "single")
    assert out.name == "curves_samples.png" and out.stat().st_size > 1000
    for k, (rsi, et) in enumerate([(True, True), (True, False), (False, True), (False, False)]):
        overrides = [f"env.rsi={str(rsi).lower()}", f"env.et={str(et).lower()}"]
        write_run(tmp_path / "sweep" / str(k), 0.5 + 0.1 * k, overrides)
    sweep = tmp_path / "sweep"
    assert len(plot.find_runs(sweep)) == 4
    assert plot.run_label(sweep / "1", sweep) == "env.rsi=true env.et=false"
    out = plot.plot(sweep, x="wall", out=tmp_path / "ablation.png")
    assert out.exists() and out.stat().st_size > 1000
    with pytest.raises(SystemExit, match="no metrics.csv"):
        plot.plot(tmp_path / "empty_dir_that_has_nothing")


def plotted_lines(plot, monkeypatch) -> dict[str, list]:
    """Title of each panel -> the (label, x, y) of each line drawn in it, taken as the figure is saved."""
    drawn = {}

    def record(fig, *args, **kwargs):
        for ax in fig.axes:
            drawn[ax.get_title()] = [(line.get_label(), list(line.get_xdata()), list(line.get_ydata()))
                                     for line in ax.get_lines()]

    monkeypatch.setattr(plot.Figure, "savefig", record)
    return drawn


def test_plot_a_packed_folder_of_runs_one_line_each(tmp_path, monkeypatch):
    plot = load_plot()
    packed = tmp_path / "h100"  # as bench_skills.py unpacks: runs as subfolders, their logs beside them
    for k, name in enumerate(("walk", "walk_release", "backflip")):
        write_run(packed / name, 0.4 + 0.2 * k)
        (packed / f"{name}.log").write_text("done\n")
    drawn = plotted_lines(plot, monkeypatch)
    plot.main([str(packed), "--out", str(tmp_path / "ablation.png")])
    nr, length = drawn["eval NR"], drawn["eval episode length [steps]"]
    assert [label for label, _, _ in nr] == ["backflip", "walk", "walk_release"]
    assert nr[1][1:] == ([200.0, 400.0], [0.2, 0.4])  # walk: NR against samples, evaluated iterations only
    assert length[1][1:] == ([200.0, 400.0], [60.0, 120.0])


def test_plot_chosen_runs_from_several_folders(tmp_path, monkeypatch):
    plot = load_plot()
    write_run(tmp_path / "gpu" / "walk", 1.0)
    write_run(tmp_path / "gpu" / "backflip", 0.5)
    write_run(tmp_path / "cpu" / "walk", 0.8)
    drawn = plotted_lines(plot, monkeypatch)
    plot.plot([tmp_path / "gpu" / "walk", tmp_path / "cpu"], out=tmp_path / "walk.png")
    assert [label for label, _, _ in drawn["eval NR"]] == ["gpu/walk", "cpu/walk"]


def test_plot_writes_a_png_of_a_packed_folder(tmp_path):
    plot = load_plot()
    for name in ("walk", "walk_release"):
        write_run(tmp_path / "runs" / name, 1.0)
    out = plot.plot(tmp_path / "runs", out=tmp_path / "ablation.png")
    assert out.stat().st_size > 1000 and out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
