"""Why a heading policy may ignore d*: what the clips and the task reward make worth doing (no training).

    python scripts/probe_heading.py [--characters humanoid trex dragon atlas] [--seconds 4]

Prints, per character's walk clip: its mean ground speed (what ``task.speed_reference=clip`` scales v* by) and how
far its instantaneous root and COM velocities point off the walking direction (the gait's sway, which a heading
metric on the instantaneous velocity counts as error); then r_G of both reward forms for a character that walks
at v* with a heading error of 0-45 deg, and one that walks 30% faster than v* straight along d*.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import torch  # noqa: E402

from mimic.config import compose_config  # noqa: E402
from mimic.envs.character import load_character  # noqa: E402
from mimic.envs.factory import build_library, skill_clips  # noqa: E402
from mimic.envs.tasks.heading import heading_reward  # noqa: E402


def clip_sway(character_name: str, seconds: float, samples: int = 400) -> dict[str, float]:
    cfg = compose_config(f"character={character_name}", "skill=walk")
    character = load_character(cfg.character)
    library = build_library(character, skill_clips(character, cfg.skill), "cpu")
    times = torch.linspace(0.0, seconds, samples, dtype=torch.float64)
    ref = library.sample(torch.zeros(samples, dtype=torch.long), times)
    out = {"clip_speed": float(library.mean_planar_speed[0])}
    for name, velocity in (("root", ref.root_lin_vel), ("com", ref.com_vel)):
        v = velocity[:, :2].double()
        path = v.mean(0) / v.mean(0).norm()
        along = v @ path
        across = v[:, 0] * path[1] - v[:, 1] * path[0]
        out[f"{name}_sway_deg"] = float(torch.rad2deg(torch.atan2(across.abs(), along)).mean())
        out[f"{name}_lateral_rms"] = float(across.square().mean().sqrt())
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--characters", nargs="+", default=["humanoid", "trex", "dragon", "atlas"])
    parser.add_argument("--seconds", type=float, default=4.0, help="clip time sampled for the sway")
    args = parser.parse_args()
    for name in args.characters:
        s = clip_sway(name, args.seconds)
        print(f"{name:>9} walk: mean ground speed {s['clip_speed']:.3f} m/s | instantaneous velocity off the path: "
              f"root {s['root_sway_deg']:.1f} deg (lateral rms {s['root_lateral_rms']:.3f} m/s), "
              f"COM {s['com_sway_deg']:.1f} deg ({s['com_lateral_rms']:.3f} m/s)")
    v_star = torch.ones(1)
    print("r_G at v = v* (1 m/s) with a heading error (scale 2.5):")
    for error_deg in (0, 5, 10, 20, 30, 45, 90):
        e = math.radians(error_deg)
        v = torch.tensor([[math.cos(e), math.sin(e), 0.0]])
        paper = float(heading_reward(v, torch.zeros(1), v_star, 2.5, "paper"))
        vector = float(heading_reward(v, torch.zeros(1), v_star, 2.5, "vector"))
        print(f"  {error_deg:>3} deg: paper {paper:.4f}   vector {vector:.4f}")
    fast = torch.tensor([[1.3, 0.0, 0.0]])
    print(f"  30% faster than v*, straight: paper {float(heading_reward(fast, torch.zeros(1), v_star, 2.5, 'paper')):.4f}"
          f"   vector {float(heading_reward(fast, torch.zeros(1), v_star, 2.5, 'vector')):.4f}")


if __name__ == "__main__":
    main()
