"""scripts/plot.py on a run and on a sweep directory."""

import importlib.util

import pytest

from mimic import PROJECT_ROOT


def load_plot():
    spec = importlib.util.spec_from_file_location("plot_script", PROJECT_ROOT / "scripts" / "plot.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def write_run(path, nr_scale, overrides=None):
    path.mkdir(parents=True)
    rows = ["iteration,samples,wall_s,reward_mean,episode_length_mean,eval_nr"]
    for i in range(1, 5):
        nr = "" if i % 2 else f"{nr_scale * i / 4:.3f}"
        rows.append(f"{i},{i * 100},{i * 1.5},{0.1 * i},{10 * i},{nr}")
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
        write_run(tmp_path / "sweep" / str(k), 0.5 + 0.1 * k, [f"env.rsi={str(rsi).lower()}", f"env.et={str(et).lower()}"])
    sweep = tmp_path / "sweep"
    assert len(plot.find_runs(sweep)) == 4
    assert plot.run_label(sweep / "1", sweep) == "env.rsi=true env.et=false"
    out = plot.plot(sweep, x="wall", out=tmp_path / "ablation.png")
    assert out.exists() and out.stat().st_size > 1000
    with pytest.raises(SystemExit, match="no metrics.csv"):
        plot.plot(tmp_path / "empty_dir_that_has_nothing")
