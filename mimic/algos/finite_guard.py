"""Training never goes on from NaN or infinity: a batch that holds them is not learned from, parameters that turn
non-finite in an update stop the run (``NonFiniteError``; the trainer keeps the last good checkpoint)."""

from __future__ import annotations

import torch
from tensordict import TensorDictBase

from mimic.errors import NonFiniteError


def check_batch(data: TensorDictBase, keys) -> None:
    """Raise when one of ``keys`` that ``data`` holds has a non-finite value."""
    keys = [k for k in keys if k in data.keys(include_nested=True)]
    ok = torch.stack([torch.isfinite(data[k]).all() for k in keys])
    if not bool(ok.all()):
        bad = [str(k) for k, good in zip(keys, ok.tolist()) if not good]
        raise NonFiniteError(f"the collected batch holds non-finite {', '.join(bad)}")


def check_parameters(modules: dict[str, torch.nn.Module]) -> None:
    """Raise when a parameter of the named ``modules`` is non-finite after a PPO update. The sums screen them
    (~0.3 ms at 1024-512 on a CPU); only a failed screen looks at every element."""
    named = [(f"{name}.{k}", v) for name, module in modules.items() for k, v in module.named_parameters()]
    if bool(torch.isfinite(torch.stack([v.detach().sum() for _, v in named])).all()):
        return
    bad = [k for k, v in named if not bool(torch.isfinite(v).all())]
    if bad:
        raise NonFiniteError(f"parameters turned non-finite in the PPO update: {', '.join(bad[:4])}")
