"""Retarget clips of one character onto another (mimic.authoring.retarget), as the target's YAML `retarget:` section
says, and write them to assets/motions/ (or --out-dir) in the target's clip layout.

    python scripts/retarget_clips.py atlas            # assets/motions/atlas_walk.txt, atlas_run.txt, ...
    python scripts/retarget_clips.py atlas --out-dir /tmp/clips

The section names the source character, the clips (output name -> the source's skill), the feet and hips and
the contact / smoothing settings. Ball joints are capped at the largest angle a bounded action can command
(2 x the span of the YAML `limits`, see mimic.envs.actions), hinges at the MJCF ranges.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from omegaconf import OmegaConf

from mimic import ASSETS_DIR, CONF_DIR
from mimic.authoring.retarget import (
    RetargetResult,
    RetargetSettings,
    load_kinematics,
    retarget_clip,
    write_clip,
)
from mimic.authoring.retarget import clip_joint_bodies as body_joint_map
from mimic.cli import run_program
from mimic.envs.character import Character, load_character
from mimic.motion.clip import CLIP_LAYOUTS, load_clip
from mimic.motion.rotations import quat_angle

DEFAULT_OUT_DIR = ASSETS_DIR / "motions"


def retarget_section(name: str) -> dict:
    cfg = OmegaConf.to_container(OmegaConf.load(CONF_DIR / "character" / f"{name}.yaml"), resolve=True)
    if "retarget" not in cfg:
        raise SystemExit(f"conf/character/{name}.yaml has no `retarget:` section")
    return cfg["retarget"]


def action_angle_caps(character: Character) -> dict[str, float]:
    """Ball body -> the largest rotation angle a normalized action in [-1, 1] commands: 2 x (hi - lo)."""
    caps = {}
    for j, kind in enumerate(character.joint_types):
        if kind == "ball":
            lo, hi = character.joint_limits[j].tolist()
            caps[character.body_names[character.layout.body_ids[j]]] = 2.0 * (hi - lo)
    return caps


def retarget_all(target_name: str, out_dir: Path) -> list[tuple[Path, RetargetResult]]:
    section = retarget_section(target_name)
    source, target = load_character(section["source"]), load_character(target_name)
    settings = RetargetSettings(
        feet=section["feet"],
        hips=section["hips"],
        contact_height=float(section["contact_height"]),
        contact_speed=float(section["contact_speed"]),
        smooth_time=float(section["smooth_time"]),
        ball_max_angle=action_angle_caps(target),
    )
    src_kin = load_kinematics(source.mjcf_path, settings.feet)
    dst_kin = load_kinematics(target.mjcf_path, settings.feet)
    src_layout, dst_layout = CLIP_LAYOUTS[source.clip_layout], CLIP_LAYOUTS[target.clip_layout]
    written = []
    for out_name, skill in section["clips"].items():
        clip = load_clip(source.skill_clip_path(skill), layout=src_layout)
        result = retarget_clip(clip, src_kin, dst_kin, body_joint_map(source), body_joint_map(target), dst_layout,
                               settings, name=out_name)
        written.append((write_clip(result.clip, dst_layout, out_dir / f"{out_name}.txt"), result))
    return written


def summary(result: RetargetResult, target: Character) -> str:
    contacts = result.contacts
    sole = result.sole_height
    at_contact = sole[contacts]
    lines = [
        f"  leg ratio {result.leg_ratio:.4f}; frames {result.joint_q.shape[0]}, contact frames per foot "
        f"{contacts.sum(0).tolist()}",
        f"  root shift {result.height_offset.min():+.3f} .. {result.height_offset.max():+.3f} m; lowest sole "
        f"{sole.min():+.4f} m; contacting soles {at_contact.min():+.4f} .. {at_contact.max():+.4f} m"
        if at_contact.numel() else f"  lowest sole {sole.min():+.4f} m, no contacts",
    ]
    if result.sole_height_between.numel():
        lines.append(f"  lowest sole between frames (as the library interpolates them) "
                     f"{result.sole_height_between.min():+.4f} m")
    sk_q = result.joint_q
    for j, kind in enumerate(target.joint_types):
        s = target.layout.coord_start[j]
        lo, hi = target.joint_limits[j].tolist()
        if kind == "ball":
            peak = float(quat_angle(sk_q[:, s : s + 4]).max())
            note = " (above the YAML range)" if peak > max(abs(lo), abs(hi)) else ""
            lines.append(f"  {target.joint_names[j]:15s} max angle {peak:.2f} rad, YAML limits [{lo:g}, {hi:g}]{note}")
    return "\n".join(lines)


def _run(argv: list[str]) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("target", nargs="?", default="atlas", help="character whose YAML has a `retarget:` section")
    ap.add_argument("--out-dir", type=Path, default=DEFAULT_OUT_DIR)
    args = ap.parse_args(argv)
    target = load_character(args.target)
    for path, result in retarget_all(args.target, args.out_dir):
        print(f"wrote {path}")
        print(summary(result, target))


def main(argv: list[str] | None = None) -> int:
    return run_program(_run, argv)
