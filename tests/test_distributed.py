"""Data-parallel PPO (mimic.algos.distributed) with 2 gloo processes on the CPU.

One spawn of 2 ranks (env vars as torchrun sets them) runs every distributed scenario and saves what each rank
holds; the tests below compare those files with single-process computations over both ranks' data together:
normaliser merge, advantage standardisation, gradient averaging, a PPO update against the update on the union of
the data, and a 2-rank Trainer run (identical parameters after every iteration, files written by rank 0 only), then
resumed here with world size 1.
"""

import os
import socket
import sys
from pathlib import Path

import pytest
import torch
import torch.multiprocessing as mp
from tensordict import TensorDict

from mimic.algos.checkpoint import load_latest
from mimic.algos.distributed import SingleProcess, init_distributed, standardize, update_normalizer
from mimic.algos.logger import read_metrics
from mimic.algos.networks import build_actor_critic
from mimic.algos.normalizer import RunningNormalizer
from mimic.algos.ppo import PPOUpdater, make_loss, refresh_log_prob
from mimic.algos.trainer import Trainer
from mimic.envs.toy_env import make_toy_env
from tests.test_ppo import small_cfg, toy_cfg

WORLD = 2
OBS_DIM, ACT_DIM, PPO_BATCH = 4, 2, 32
TRAIN_ITERATIONS = 3


# ------------------------------------------------------------------------------- data both sides can rebuild
def normalizer_batches(rank):
    g = torch.Generator().manual_seed(100 + rank)
    # different batch sizes and distributions per rank, two updates each
    return [torch.randn(37 + 11 * rank, 5, generator=g) * (1 + rank) * 3 + 2 * rank - 1 for _ in range(2)]


def advantage_batch(rank):
    g = torch.Generator().manual_seed(200 + rank)
    return torch.randn(20 + 7 * rank, 1, generator=g) * (2 + rank) + rank


def grad_input(rank):
    g = torch.Generator().manual_seed(300 + rank)
    return torch.randn(6, 3, generator=g)


def linear_model():
    torch.manual_seed(0)
    return torch.nn.Linear(3, 2)


def grad_loss(model, x):
    return (model(x) ** 2).sum() + model(x).sum()


def ppo_cfg():
    return small_cfg(num_epochs=2, num_minibatches=1, desired_kl=0.01, max_grad_norm=0.5, action_std=0.3)


def ppo_setup(cfg):
    torch.manual_seed(0)
    actor, critic, norm = build_actor_critic(OBS_DIM, ACT_DIM, cfg.algo)
    norm.update(torch.randn(64, OBS_DIM) * 2 + 1)
    loss = make_loss(actor, critic, cfg.algo)
    # SGD: unlike Adam's first steps, its step is proportional to the gradient, so sums vs means would show.
    optimizer = torch.optim.SGD([{"params": list(actor.parameters()), "lr": 0.05},
                                 {"params": list(critic.parameters()), "lr": 0.05}])
    return actor, critic, loss, optimizer


def ppo_data(actor, loss, rank):
    g = torch.Generator().manual_seed(400 + rank)
    n = PPO_BATCH
    data = TensorDict(observation=torch.randn(n, OBS_DIM, generator=g) * 2 + 1,
                      action=torch.randn(n, ACT_DIM, generator=g) * 0.3,
                      advantage=torch.randn(n, 1, generator=g) * 3 + rank,
                      value_target=torch.randn(n, 1, generator=g),
                      state_value=torch.randn(n, 1, generator=g), batch_size=[n])
    refresh_log_prob(actor, loss, data)
    key = loss.tensor_keys.sample_log_prob
    # Behaviour policy != current, by a KL well below desired_kl / 2 on rank 0 and well above 2 desired_kl on
    # rank 1: the ranks would take opposite lr decisions from their own KLs.
    data.set(key, data.get(key) + (0.05 if rank == 0 else 0.5) * torch.randn(n, generator=g))
    return data


def flat_state(*modules):
    return torch.cat([v.detach().reshape(-1).double() for m in modules for v in m.state_dict().values()])


# ------------------------------------------------------------------------------------------- the 2-rank side
def _record_writes_under(folder):
    """Audit hook collecting every write-like file operation under ``folder`` done by this process."""
    root = os.path.realpath(folder)
    writes = []
    write_flags = os.O_WRONLY | os.O_RDWR | os.O_CREAT | os.O_APPEND

    def under(path):
        return isinstance(path, (str, bytes, os.PathLike)) and os.path.realpath(os.fsdecode(path)).startswith(root)

    def hook(event, args):
        if event == "open":
            path, mode, flags = args
            writing = any(c in mode for c in "wax+") if isinstance(mode, str) else bool(flags & write_flags)
            if writing and under(path):
                writes.append(("open", os.fsdecode(path)))
        elif event in ("os.mkdir", "os.remove", "os.rename", "tempfile.mkstemp") and under(args[0]):
            writes.append((event, os.fsdecode(args[0])))

    sys.addaudithook(hook)
    return writes


def _worker(rank, port, out):
    os.environ.update(MASTER_ADDR="127.0.0.1", MASTER_PORT=str(port), RANK=str(rank), LOCAL_RANK=str(rank),
                      WORLD_SIZE=str(WORLD), OMP_NUM_THREADS="1")
    torch.set_num_threads(1)
    ctx = init_distributed("cpu", timeout_s=120)
    assert ctx.enabled and ctx.rank == rank and ctx.world_size == WORLD
    result = {}

    norm = RunningNormalizer(5)
    for batch in normalizer_batches(rank):
        update_normalizer(norm, batch, ctx)
    result["normalizer"] = {k: getattr(norm, k).clone() for k in ("count", "sum", "sumsq", "mean", "std")}

    result["standardized"] = standardize(advantage_batch(rank), ctx)

    model = linear_model()
    grad_loss(model, grad_input(rank)).backward()
    ctx.average_gradients_(model.parameters())
    result["grads"] = [p.grad.clone() for p in model.parameters()]

    cfg = ppo_cfg()
    actor, critic, loss, optimizer = ppo_setup(cfg)
    data = ppo_data(actor, loss, rank)
    result["ppo_metrics"] = PPOUpdater(actor, critic, loss, optimizer, cfg.algo, ctx=ctx).update(data)
    result["ppo_params"] = flat_state(actor, critic)
    result["ppo_lr"] = [g["lr"] for g in optimizer.param_groups]

    run_dir = os.path.join(out, "run")
    writes = _record_writes_under(out)
    trainer = Trainer(toy_cfg_for(out, max_iterations=TRAIN_ITERATIONS), make_toy_env, progress=False, ctx=ctx)
    params, step = [flat_state(trainer.actor, trainer.critic)], trainer.train_iteration

    def recording_iteration():
        metrics = step()
        params.append(flat_state(trainer.actor, trainer.critic))
        return metrics

    trainer.train_iteration = recording_iteration
    result["train"] = trainer.run()
    trainer.close()
    result["train_params"] = params
    result["writes"] = list(writes)
    result["run_dir"] = run_dir
    ctx.close()
    torch.save(result, os.path.join(out, f"rank{rank}.pt"))


def toy_cfg_for(out, **train):
    return toy_cfg(Path(out), **train)  # run_dir = out/run


def _free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def ranks(tmp_path_factory):
    out = tmp_path_factory.mktemp("ddp")
    mp.spawn(_worker, args=(_free_port(), str(out)), nprocs=WORLD, join=True)
    return out, [torch.load(out / f"rank{r}.pt", weights_only=False) for r in range(WORLD)]


# ----------------------------------------------------------------------------------------------------- tests
def test_single_process_context_is_the_identity():
    ctx = SingleProcess()
    x = torch.randn(7, 3) * 4 + 1
    assert not ctx.enabled and ctx.is_main and torch.equal(ctx.all_reduce(x, op="mean"), x)
    assert ctx.broadcast_object({"a": 1}) == {"a": 1}
    a, b = RunningNormalizer(3), RunningNormalizer(3)
    a.update(x)
    update_normalizer(b, x, ctx)
    assert torch.equal(a.sum, b.sum) and torch.equal(a.std, b.std)
    torch.testing.assert_close(standardize(x, ctx), (x - x.mean()) / x.std())


def test_merged_normalizer_equals_one_over_all_ranks_data(ranks):
    _, results = ranks
    together = RunningNormalizer(5)
    together.update(torch.cat([b for r in range(WORLD) for b in normalizer_batches(r)]))
    for res in results:
        got = res["normalizer"]
        assert float(got["count"]) == float(together.count) == sum(37 + 11 * r for r in range(WORLD)) * 2
        for name in ("sum", "sumsq"):
            torch.testing.assert_close(got[name], getattr(together, name), rtol=1e-13, atol=0.0)
        for name in ("mean", "std"):
            torch.testing.assert_close(got[name], getattr(together, name), rtol=1e-6, atol=0.0)
    assert all(torch.equal(results[0]["normalizer"][k], results[1]["normalizer"][k]) for k in results[0]["normalizer"])


def test_advantages_standardized_over_the_union(ranks):
    _, results = ranks
    union = torch.cat([advantage_batch(r) for r in range(WORLD)])
    expected = (union - union.mean()) / union.std()  # torchrl's normalisation of one big minibatch
    torch.testing.assert_close(torch.cat([res["standardized"] for res in results]), expected, rtol=1e-5, atol=1e-6)


def test_gradients_are_averaged(ranks):
    _, results = ranks
    expected = None
    for r in range(WORLD):
        model = linear_model()
        grad_loss(model, grad_input(r)).backward()
        grads = [p.grad / WORLD for p in model.parameters()]
        expected = grads if expected is None else [e + g for e, g in zip(expected, grads)]
    for res in results:
        for got, want in zip(res["grads"], expected):
            torch.testing.assert_close(got, want)


def test_ppo_update_equals_single_process_update_on_the_union(ranks):
    """Equal minibatch sizes: the mean of the ranks' gradients is the gradient over the union, with advantages
    normalised over the union and the lr adapted from the union's KL."""
    _, results = ranks
    cfg = ppo_cfg()
    actor, critic, loss, optimizer = ppo_setup(cfg)
    union = torch.cat([ppo_data(actor, loss, r) for r in range(WORLD)])
    metrics = PPOUpdater(actor, critic, loss, optimizer, cfg.algo).update(union)
    assert torch.equal(results[0]["ppo_params"], results[1]["ppo_params"])
    assert results[0]["ppo_lr"] == results[1]["ppo_lr"]
    assert results[0]["ppo_lr"][0] == pytest.approx(optimizer.param_groups[0]["lr"])
    assert optimizer.param_groups[0]["lr"] != 0.05  # the KL schedule acted, so the KLs were compared
    initial = flat_state(*ppo_setup(cfg)[:2])
    moved = (flat_state(actor, critic) - initial).abs().max()
    assert moved > 1e-3
    torch.testing.assert_close(results[0]["ppo_params"], flat_state(actor, critic), rtol=0, atol=1e-5 * moved)
    assert results[0]["ppo_metrics"]["kl"] == pytest.approx(metrics["kl"], rel=1e-4)


def test_ranks_hold_identical_parameters_after_every_iteration(ranks):
    _, results = ranks
    p0, p1 = results[0]["train_params"], results[1]["train_params"]
    assert len(p0) == len(p1) == TRAIN_ITERATIONS + 1
    for it, (a, b) in enumerate(zip(p0, p1)):
        assert torch.equal(a, b), f"ranks differ after iteration {it}"
    assert all(not torch.equal(p0[i], p0[i + 1]) for i in range(TRAIN_ITERATIONS))
    assert results[0]["train"]["stop_reason"] == results[1]["train"]["stop_reason"] == "max_iterations"


def test_only_rank_zero_writes_the_run_dir(ranks):
    out, results = ranks
    run = out / "run"
    assert results[1]["writes"] == []
    assert any(path.endswith("metrics.csv") for _, path in results[0]["writes"])  # the hook does see writes
    assert sorted(p.name for p in run.iterdir()) == ["checkpoints", "config.yaml", "metrics.csv", "tb"]
    rows = read_metrics(run / "metrics.csv")
    per_iteration = WORLD * 8 * 16
    assert [r["iteration"] for r in rows] == list(range(1, TRAIN_ITERATIONS + 1))
    # + the batch that filled the empty normaliser before iteration 1
    assert [r["samples"] for r in rows] == [per_iteration * (i + 1) for i in range(1, TRAIN_ITERATIONS + 1)]
    assert 0.0 <= rows[1]["eval_nr"] <= 1.0  # rank 0 evaluated


def test_resume_with_one_process_from_a_two_rank_checkpoint(ranks):
    out, results = ranks
    run = out / "run"
    _, state = load_latest(run)
    assert state["world_size"] == WORLD and state["iteration"] == TRAIN_ITERATIONS
    cfg = toy_cfg_for(str(out), max_iterations=TRAIN_ITERATIONS + 2)
    cfg.resume, cfg.run_dir = str(run), None
    trainer = Trainer(cfg, make_toy_env, progress=False)
    assert torch.equal(flat_state(trainer.actor, trainer.critic), results[0]["train_params"][-1])
    result = trainer.run()
    trainer.close()
    assert result["iteration"] == TRAIN_ITERATIONS + 2
    # warm-up batch and iterations of two ranks, then two of one process (128 samples each)
    assert result["samples"] == WORLD * 8 * 16 * (TRAIN_ITERATIONS + 1) + 2 * 8 * 16
    assert [r["iteration"] for r in read_metrics(run / "metrics.csv")] == list(range(1, TRAIN_ITERATIONS + 3))
