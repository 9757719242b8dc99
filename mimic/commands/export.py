"""Export a trained policy to ONNX for deployment: the raw observation in (the observation normaliser and its
clipping are inside the graph), the deterministic action out, batch axis dynamic; beside it a JSON file with the
layout of the observation and the action (which slice is what, and what the env adds to the action).

    python scripts/export.py run=outputs/2026-12-13/12-00-00 | policy=humanoid/walk [checkpoint=FILE]
                             [out=policy.onnx] [opset=17] [--debug]

``out`` defaults to ``<run>/policy.onnx`` (a shipped policy: ``<character>_<skill>.onnx`` here); the layout goes
to the same name with ``.json``. The model is checked with onnxruntime against the PyTorch policy before the script
says it is done. A missing or damaged run or
checkpoint is one line on stderr and exit status 1 (``--debug``: the traceback).
"""

from __future__ import annotations

from pathlib import Path

from mimic.cli import run_program
from mimic.commands.arguments import run_arguments

USAGE = __doc__.split("\n\n")[1]
KEYS = ("run", "checkpoint", "policy", "out", "opset")
CHECK_OBSERVATIONS = 256
# onnxruntime against PyTorch, both float32 on the CPU: they differ only by summation order (~1e-6).
CHECK_TOLERANCE = 1e-4


def parse(argv: list[str]) -> dict[str, str]:
    args = run_arguments(argv, KEYS, USAGE, "export", __doc__)
    if "opset" in args and not args["opset"].isdigit():
        raise SystemExit(f"opset must be an ONNX opset number, got {args['opset']!r}\nusage:\n{USAGE}")
    return args


def export(argv: list[str]) -> dict:
    """The program without its exit status: ``path``, ``layout_path`` and the check's ``max_abs_diff`` (against
    the run's policy) and ``max_abs_diff_fp32`` (against it in float32); errors raise."""
    args = parse(argv)
    from mimic.algos.policy_io import run_source

    source = Path(run_source(args))
    if not source.exists():  # before torch loads: a typo costs no wait
        raise FileNotFoundError(f"no run directory or checkpoint at {source}")
    import json

    from mimic.algos.export import (
        INPUT_NAME,
        OUTPUT_NAME,
        computes_in_bf16,
        deterministic_actions,
        deterministic_policy,
        export_onnx,
        onnx_actions,
        probe_observations,
    )
    from mimic.algos.networks import actor_normalizer
    from mimic.algos.policy_layout import policy_layout
    from mimic.trained_run import load_trained_run

    env, policy = load_trained_run(source, "cpu")
    cfg = policy.cfg
    try:
        obs_dim = env.observation_spec["observation"].shape[-1]
        if "run" in args or "checkpoint" in args:
            run_dir = Path(args["run"]) if "run" in args else Path(args["checkpoint"]).parent.parent
            default_out = run_dir / "policy.onnx"
        else:  # a shipped policy: not into the repository's assets
            default_out = Path(f"{args['policy'].replace('/', '_')}.onnx")
        out = Path(args.get("out") or default_out)
        export_onnx(policy.actor, obs_dim, out, **({"opset": int(args["opset"])} if "opset" in args else {}))

        probes = probe_observations(actor_normalizer(policy.actor), CHECK_OBSERVATIONS)
        exported = onnx_actions(out, probes)
        bf16 = computes_in_bf16(policy.actor)
        with_run = float((exported - deterministic_actions(policy.actor, probes)).abs().max())
        with_fp32 = float((exported - deterministic_policy(policy.actor)(probes).detach()).abs().max())
        if with_fp32 > CHECK_TOLERANCE or (not bf16 and with_run > CHECK_TOLERANCE):
            raise RuntimeError(f"{out}: onnxruntime and PyTorch differ by {max(with_fp32, with_run):.3g} on "
                               f"{CHECK_OBSERVATIONS} observations (more than {CHECK_TOLERANCE})")

        layout = policy_layout(env, cfg)
        layout = {
            "model": out.name,
            "input": {"name": INPUT_NAME, "shape": ["batch", obs_dim], "dtype": "float32",
                      "note": "raw observation: the model normalises (and clips) it itself"},
            "output": {"name": OUTPUT_NAME, "shape": ["batch", layout["action"]["dim"]], "dtype": "float32",
                       "note": "the policy's deterministic action (its Gaussian's mean) as the env receives it; "
                               "see action.env_applies for what the env does with it"},
            "source": {"checkpoint": str(policy.checkpoint), "iteration": policy.iteration,
                       "samples": policy.samples, "hidden_precision": "bfloat16" if bf16 else "float32"},
            "check": {"observations": CHECK_OBSERVATIONS, "max_abs_diff_vs_pytorch_float32": with_fp32,
                      "max_abs_diff_vs_run_policy": with_run},
            **layout,
        }
        layout_path = out.with_suffix(".json")
        layout_path.write_text(json.dumps(layout, indent=2) + "\n")
    finally:
        env.close()
    print(f"checkpoint {policy.checkpoint} (iteration {policy.iteration}, {policy.samples} samples)")
    print(f"wrote {out} (observation [batch, {obs_dim}] -> action [batch, {layout['action']['dim']}]) and its "
          f"layout {layout_path}")
    note = " (the run computes its hidden layers in bfloat16, the model in float32)" if bf16 else ""
    print(f"onnxruntime vs PyTorch on {CHECK_OBSERVATIONS} observations: max |difference| {with_run:.2g}{note}")
    return {"path": out, "layout_path": layout_path, "max_abs_diff": with_run, "max_abs_diff_fp32": with_fp32}


def main(argv: list[str] | None = None) -> int:
    return run_program(export, argv)
