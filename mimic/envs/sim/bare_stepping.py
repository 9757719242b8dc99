"""The ceiling a benchmark measures mimic against: the simulator's own physics model stepped bare."""

from __future__ import annotations

import time

import warp as wp

from mimic.envs.sim import Simulator


def bare_stepping_rate(sim: Simulator, steps: int) -> tuple[float, str]:
    """Policy steps/s (summed over envs) of the simulator's own physics model stepped bare, with none of mimic's
    work (targets held, no state read-back, no contacts), and a name for it.

    one_world: ``mujoco.mj_step(nstep=substeps)`` on each shard's MuJoCo model. worlds: Newton's
    ``SolverMuJoCo.step`` (MuJoCo-Warp) over the same replicated model, the substeps captured in one CUDA graph
    where the simulator captures its own. Advances the simulator's physics; reset its envs afterwards if you keep
    using it.
    """
    backend = sim.backend
    if sim.layout == "one_world":
        t = time.perf_counter()
        for _ in range(steps):
            for shard in backend.shards:
                shard.physics(sim.substeps, sim.sim_dt)
        return steps * sim.num_envs / (time.perf_counter() - t), "raw mujoco.mj_step"
    device = backend.model.device
    backend.physics()  # loads every kernel before timing or capture
    wp.synchronize_device(device)
    graph = None
    if backend.graph is not None:
        with wp.ScopedCapture(device=device) as capture:
            backend.physics()
        graph = capture.graph
    t = time.perf_counter()
    for _ in range(steps):
        if graph is not None:
            wp.capture_launch(graph)
        else:
            backend.physics()
    wp.synchronize_device(device)
    name = "bare Newton+MuJoCo-Warp" + (" (graph)" if graph is not None else " (eager)")
    return steps * sim.num_envs / (time.perf_counter() - t), name


def raw_mj_step_seconds(sim: Simulator, steps: int) -> float:
    """Seconds per policy step of mj_step on copies of the CPU simulator's MjData (same models, same ctrl), substeps
    steps each: the C library's own rate, without anything of mimic."""
    import mujoco

    copies = []
    for shard in sim.backend.shards:
        data = mujoco.MjData(shard.mj_model)
        data.qpos[:], data.qvel[:], data.ctrl[:] = shard.mj_data.qpos, shard.mj_data.qvel, shard.mj_data.ctrl
        copies.append((shard.mj_model, data))
    t0 = time.perf_counter()
    for _ in range(steps):
        for model, data in copies:
            mujoco.mj_step(model, data, nstep=sim.substeps)
    return (time.perf_counter() - t0) / steps
