"""The env math gives the same numbers on CUDA as on the CPU (run with -m gpu on a GPU machine)."""

import pytest
import torch
from omegaconf import OmegaConf

from mimic.envs.actions import ActionMap
from mimic.envs.observations import mimic_observation
from mimic.envs.rewards import ImitationReward
from tests.character_states import HUMANOID_EE, humanoid_joint_weights, humanoid_layout, random_state
from tests.test_rewards import CONF

pytestmark = [pytest.mark.gpu, pytest.mark.skipif(not torch.cuda.is_available(), reason="needs CUDA")]


@pytest.mark.parametrize("name", ["paper", "deepmimic_release"])
def test_cuda_matches_cpu(name):
    layout = humanoid_layout()
    sim, ref = random_state(layout, n=256, seed=0), random_state(layout, n=256, seed=1)
    cfg = OmegaConf.load(CONF / f"{name}.yaml")
    weights = humanoid_joint_weights()
    cpu = ImitationReward.from_config(cfg, layout, torch.tensor(HUMANOID_EE), character_weights=weights)(sim, ref)
    gpu = ImitationReward.from_config(cfg, layout, torch.tensor(HUMANOID_EE), device="cuda",
                                      character_weights=weights)(sim.to("cuda"), ref.to("cuda"))
    torch.testing.assert_close(gpu[0].cpu(), cpu[0], atol=1e-5, rtol=1e-4)
    phase = torch.rand(256)
    torch.testing.assert_close(
        mimic_observation(sim.to("cuda"), phase.cuda()).cpu(), mimic_observation(sim, phase), atol=1e-5, rtol=1e-4
    )
    limits = [(-1.0, 1.0)] * layout.num_joints
    a = torch.randn(256, 36)
    cpu_t = ActionMap(layout, limits)(a)
    gpu_map = ActionMap(layout, limits, device="cuda")
    torch.testing.assert_close(gpu_map(a.cuda()).cpu(), cpu_t, atol=1e-5, rtol=1e-4)
    back = gpu_map.targets_to_action(gpu_map(a.cuda())).cpu()
    torch.testing.assert_close(back, ActionMap(layout, limits).targets_to_action(cpu_t), atol=1e-4, rtol=1e-4)
