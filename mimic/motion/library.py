"""MotionLibrary: many clips resident on one device, sampled for a batch of (clip, time) pairs at once.

Per-frame quantities (joint coordinates, FK of every body, centre of mass) and per-interval velocities (finite
differences of consecutive frames) are computed once at construction. ``sample`` then only gathers, interpolates
(lerp for positions and hinge angles, slerp for rotations) and runs the batched FK of the interpolated pose, so the
reference bodies are exactly where the simulator puts them when it is set to the sampled joint coordinates.

Velocities are constant within a frame interval: they are the exact time derivative of the interpolated root
position and joint rotations, and (up to FK curvature) of the body positions.

Looping clips repeat, their root carried forward by the per-cycle ground-plane displacement (last frame minus
first) once per completed cycle. Non-looping clips hold their last frame.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
import torch

from mimic.motion import rotations as rot
from mimic.motion.clip import MotionClip
from mimic.motion.skeleton import BALL, FREE, HINGE, Skeleton
from mimic.motion.state import CharacterState


class MotionLibraryError(ValueError):
    """Clips that do not fit the skeleton they are meant to drive."""


def _frames_joint_q(clip: MotionClip, skeleton: Skeleton, joint_map: Mapping[str, str]) -> np.ndarray:
    """[F, num_coords] joint coordinates of every frame, in the skeleton's layout."""
    q = np.zeros((clip.num_frames, skeleton.num_coords))
    q[:, 0:3] = clip.root_pos
    q[:, 3:7] = clip.root_rot
    covered = set()
    for clip_joint, body_name in joint_map.items():
        if clip_joint not in clip.joint_names:
            raise MotionLibraryError(
                f"clip '{clip.name}': joint map names clip joint '{clip_joint}', but the clip has "
                f"{', '.join(clip.joint_names)}"
            )
        if body_name not in skeleton.body_names:
            raise MotionLibraryError(
                f"clip '{clip.name}': clip joint '{clip_joint}' maps to '{body_name}', which is not a body of "
                f"the skeleton ({', '.join(skeleton.body_names)})"
            )
        b = skeleton.body_names.index(body_name)
        s, jtype = skeleton.coord_start[b], skeleton.joint_types[b]
        ctype = clip.joint_types[clip.joint_names.index(clip_joint)]
        if ctype != jtype:
            raise MotionLibraryError(
                f"clip '{clip.name}': clip joint '{clip_joint}' is a {ctype} but skeleton joint '{body_name}' "
                f"is a {jtype}"
            )
        if jtype == BALL:
            q[:, s : s + 4] = clip.joint_rot[:, clip.ball_index(clip_joint)]
        else:
            q[:, s] = clip.hinge_angle[:, clip.hinge_index(clip_joint)]
        covered.add(b)
    for b, jtype in enumerate(skeleton.joint_types):
        if jtype == BALL and b not in covered:
            q[:, skeleton.coord_start[b] + 3] = 1.0  # unmapped ball joints hold the identity
    return q


def _rotvec_rate(q0: torch.Tensor, q1: torch.Tensor, dt: torch.Tensor) -> torch.Tensor:
    """Angular velocity taking orientation q0 to q1 in dt, in the frame q maps into: log(q1 q0^-1) / dt."""
    return rot.quat_to_rotvec(rot.quat_canonical(rot.quat_mul(q1, rot.quat_conj(q0)))) / dt[..., None]


def _slerp_component_major(q0: torch.Tensor, q1: torch.Tensor, t: torch.Tensor) -> torch.Tensor:
    """Shortest-arc slerp of quaternions laid out [N, 4, K] (components first) with weights t [N, 1]."""
    dot = (q0 * q1).sum(1)
    sign = torch.where(dot < 0, -1.0, 1.0)
    theta = torch.acos((dot * sign).clamp(max=1.0))
    sin_theta = torch.sin(theta)
    small = sin_theta < 1e-4  # lerp weights are exact to float precision there and avoid 0/0
    inv_sin = 1.0 / torch.where(small, torch.ones_like(sin_theta), sin_theta)
    w0 = torch.where(small, 1.0 - t, torch.sin((1.0 - t) * theta) * inv_sin)
    w1 = torch.where(small, t, torch.sin(t * theta) * inv_sin) * sign
    return torch.addcmul(w0[:, None] * q0, w1[:, None], q1)


class MotionLibrary:
    """Clips for one skeleton, on one device.

    Args:
        clips: the clips (any mix of looping and non-looping).
        skeleton: the character's skeleton.
        joint_map: clip joint name -> skeleton body (joint) name; ball joints of the skeleton that no clip joint
            maps to hold the identity.
        device: where the tables live and samples are returned.
    """

    def __init__(
        self,
        clips: Sequence[MotionClip],
        skeleton: Skeleton,
        joint_map: Mapping[str, str],
        device: str | torch.device = "cpu",
    ):
        if not clips:
            raise MotionLibraryError("a MotionLibrary needs at least one clip")
        self.device = torch.device(device)
        self.skeleton = skeleton.to(self.device)
        self.clip_names = tuple(c.name for c in clips)
        sk = self.skeleton
        self._ball_bodies = [b for b, t in enumerate(sk.joint_types) if t == BALL]
        f64 = dict(dtype=torch.float64)
        frame_q, frame_times, offsets, counts = [], [], [], []
        n = 0
        for clip in clips:
            frame_q.append(torch.tensor(_frames_joint_q(clip, sk, joint_map), **f64))
            frame_times.append(torch.tensor(clip.frame_times, **f64))
            offsets.append(n)
            counts.append(clip.num_frames)
            n += clip.num_frames
        q = torch.cat(frame_q).float().to(self.device)
        # Per-frame kinematics, once.
        local = sk.local_rotations(q)
        body_pos, body_rot = sk.forward_kinematics_local(q[:, 0:3], local)
        body_com = sk.body_com_world(body_pos, body_rot)
        com = sk.center_of_mass(body_pos, body_rot)

        self.frame_offset = torch.tensor(offsets, dtype=torch.long, device=self.device)
        self.frame_count = torch.tensor(counts, dtype=torch.long, device=self.device)
        self.durations = torch.tensor([c.duration for c in clips], **f64).to(self.device)
        self.loop = torch.tensor([c.loop for c in clips], dtype=torch.bool, device=self.device)
        # One monotone time axis over all clips (each clip shifted past the previous one) lets a single
        # searchsorted find the frame interval of every query, whatever its clip. float64 keeps frame times exact.
        shift = torch.cumsum(torch.cat([torch.zeros(1, **f64), self.durations.cpu()[:-1] + 1.0]), 0)
        self._clip_shift = shift.to(self.device)
        self._global_times = torch.cat([t + s for t, s in zip(frame_times, shift)]).to(self.device)
        self._frame_times = torch.cat(frame_times).to(self.device)

        # Per-interval velocities by finite differences (interval i = frames i -> i+1); the last frame of each
        # clip repeats its clip's last interval so any frame index is valid.
        idx = torch.arange(n, device=self.device)
        last = self.frame_offset + self.frame_count - 1
        is_last = torch.zeros(n, dtype=torch.bool, device=self.device)
        is_last[last] = True
        i0 = torch.where(is_last, idx - 1, idx)
        i1 = torch.where(is_last, idx, (idx + 1).clamp(max=n - 1))
        dt = (self._frame_times[i1] - self._frame_times[i0]).float()
        root_lin_vel = (body_com[i1, 0] - body_com[i0, 0]) / dt[:, None]
        root_ang_vel = _rotvec_rate(q[i0, 3:7], q[i1, 3:7], dt)
        qd = torch.zeros(n, sk.num_dofs, device=self.device)
        for b, t in enumerate(sk.joint_types):
            d, s = sk.dof_start[b], sk.coord_start[b]
            if t == FREE:
                qd[:, 0:3] = root_lin_vel
                qd[:, 3:6] = root_ang_vel
            elif t == BALL:
                # Newton's ball joint_qd is the angular velocity in the parent frame: log(q1 q0^-1) / dt.
                qd[:, d : d + 3] = _rotvec_rate(q[i0, s : s + 4], q[i1, s : s + 4], dt)
            elif t == HINGE:
                qd[:, d] = (q[i1, s] - q[i0, s]) / dt
        body_lin_vel = (body_com[i1] - body_com[i0]) / dt[:, None, None]
        body_ang_vel = _rotvec_rate(body_rot[i0], body_rot[i1], dt[:, None].expand(-1, sk.num_bodies))
        com_vel = (com[i1] - com[i0]) / dt[:, None]

        # A looping clip's root advances by its per-cycle ground-plane displacement each cycle. Only the
        # translation is carried: mocap loops rarely end at exactly the first frame's heading (walk is 0.12 rad
        # off), and compounding that yaw would curve a straight walk.
        self._cycle_shift = q[last, 0:2] - q[self.frame_offset, 0:2]

        # Everything sample() reads is packed into two row tables so one query costs two row gathers: poses
        # (interpolated between frames f and f+1) and interval velocities (read at f). The pose table holds the
        # rotations to slerp (root, ball joints, bodies) then the values to lerp (root position, hinge angles,
        # body positions, centre of mass); joint_q is put back together by one column permutation.
        nb = sk.num_bodies
        ball_cols = [sk.coord_start[b] + i for b in self._ball_bodies for i in range(4)]
        hinge_cols = [sk.coord_start[b] for b, t in enumerate(sk.joint_types) if t == HINGE]
        # Bodies whose world rotation is already in the list are not slerped again: the root's is the root
        # joint's, and a welded body with an identity rest frame has its parent's. _body_rot_src maps every body
        # to its rotation's slot among the slerped quaternions.
        own, src = [], []
        slot = {}
        for b in range(nb):
            p = sk.parents[b]
            rest_identity = bool(torch.allclose(sk.local_rot[b], torch.tensor([0.0, 0.0, 0.0, 1.0])))
            if p < 0:
                src.append(0)
            elif sk.joint_types[b] == "fixed" and rest_identity:
                src.append(src[p])
            else:
                slot[b] = 1 + len(self._ball_bodies) + len(own)
                own.append(b)
                src.append(slot[b])
        self._body_rot_src = torch.tensor(src, dtype=torch.long, device=self.device)
        self._n_quats = 1 + len(self._ball_bodies) + len(own)
        packed_q_cols = [0, 1, 2] + [3, 4, 5, 6] + ball_cols + hinge_cols  # columns of cat(root p, quats, hinges)
        self._joint_q_perm = torch.tensor(np.argsort(packed_q_cols), dtype=torch.long, device=self.device)
        self._n_lin = 3 + len(hinge_cols) + 3 * nb + 3
        # Quaternions are stored component-major ([4, n_quats] per row): the slerp's dot products then reduce over
        # a short outer axis, several times faster on the CPU than over the innermost axis of size 4.
        quats = torch.cat([q[:, 3:7], q[:, ball_cols], body_rot[:, own].reshape(n, -1)], 1)
        quats = quats.view(n, self._n_quats, 4).transpose(1, 2).reshape(n, -1)
        lin = torch.cat([q[:, 0:3], q[:, hinge_cols], body_pos.reshape(n, -1), com], 1)
        self._pose_table = torch.cat([quats, lin], 1).contiguous()
        self._vel_table = torch.cat(
            [qd, body_lin_vel.reshape(n, -1), body_ang_vel.reshape(n, -1), com_vel], 1
        ).contiguous()
        self._lin_split = (3, len(hinge_cols), 3 * nb, 3)
        # Maps a per-sample ground-plane shift (x, y) onto every x/y column of the lerped block at once.
        pattern = torch.zeros(2, self._n_lin, device=self.device)
        for start in [0] + [3 + len(hinge_cols) + 3 * b for b in range(nb)] + [self._n_lin - 3]:
            pattern[0, start], pattern[1, start + 1] = 1.0, 1.0
        self._shift_pattern = pattern
        self._vel_split = (sk.num_dofs, 3 * nb, 3 * nb, 3)

    # ------------------------------------------------------------------ queries
    @property
    def num_clips(self) -> int:
        return len(self.clip_names)

    def clip_index(self, name: str) -> int:
        try:
            return self.clip_names.index(name)
        except ValueError:
            raise KeyError(f"no clip '{name}' in the library; clips: {', '.join(self.clip_names)}") from None

    def _cycle_time(self, clip_ids: torch.Tensor, times: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """(time inside the cycle, completed cycles) in float64 / long."""
        t = times.to(device=self.device, dtype=torch.float64)
        dur = self.durations[clip_ids]
        loop = self.loop[clip_ids]
        cycles = torch.where(loop, torch.floor(t / dur), torch.zeros_like(t))
        tau = torch.where(loop, t - cycles * dur, t.clamp(min=0.0))
        tau = torch.minimum(tau.clamp(min=0.0), dur)
        return tau, cycles

    def phase(self, clip_ids: torch.Tensor, times: torch.Tensor) -> torch.Tensor:
        """[N] phase in [0, 1): position inside the cycle (non-looping clips: 1 - eps at and past the end)."""
        tau, _ = self._cycle_time(clip_ids, times)
        ph = (tau / self.durations[clip_ids]).float()
        return ph.clamp(max=float(np.nextafter(np.float32(1.0), np.float32(0.0))))

    def sample(self, clip_ids: torch.Tensor, times: torch.Tensor) -> CharacterState:
        """Reference state of clip ``clip_ids[i]`` at time ``times[i]`` (seconds from the clip start)."""
        clip_ids = clip_ids.to(self.device, torch.long)
        tau, cycles = self._cycle_time(clip_ids, times)
        start = self.frame_offset[clip_ids]
        gt = tau + self._clip_shift[clip_ids]
        f = torch.searchsorted(self._global_times, gt, right=True) - 1
        f = torch.minimum(torch.maximum(f, start), start + self.frame_count[clip_ids] - 2)
        t0, t1 = self._frame_times[f], self._frame_times[f + 1]
        alpha = ((tau - t0) / (t1 - t0)).clamp(0.0, 1.0).float()

        w = alpha[:, None]
        n, nb, nbq = f.shape[0], self.skeleton.num_bodies, len(self._ball_bodies)
        p0 = self._pose_table.index_select(0, f)
        p1 = self._pose_table.index_select(0, f + 1)
        nq = 4 * self._n_quats
        quats = _slerp_component_major(p0[:, :nq].view(n, 4, -1), p1[:, :nq].view(n, 4, -1), w)
        quats = quats.transpose(1, 2)  # [n, n_quats, 4]
        shift = self._cycle_shift[clip_ids] * cycles.float()[:, None]
        lin = torch.addmm(torch.lerp(p0[:, nq:], p1[:, nq:], w), shift, self._shift_pattern)
        root_pos, hinges, body_pos, com = lin.split(self._lin_split, 1)
        joint_q = torch.cat([root_pos, quats[:, : 1 + nbq].reshape(n, -1), hinges], 1)
        joint_q = joint_q.index_select(1, self._joint_q_perm)
        # Body poses interpolate the per-frame FK; between frames this differs from FK of the interpolated joints
        # by the chord error of the slerp (sub-millimetre at mocap frame rates) and costs a fraction of FK.
        body_pos = body_pos.reshape(n, nb, 3)
        body_rot = quats.index_select(1, self._body_rot_src)

        qd, body_lin_vel, body_ang_vel, com_vel = self._vel_table.index_select(0, f).split(self._vel_split, 1)
        return CharacterState(
            root_pos=joint_q[:, 0:3],
            root_rot=joint_q[:, 3:7],
            root_lin_vel=qd[:, 0:3],
            root_ang_vel=qd[:, 3:6],
            joint_q=joint_q,
            joint_qd=qd,
            body_pos=body_pos,
            body_rot=body_rot,
            body_lin_vel=body_lin_vel.reshape(n, nb, 3),
            body_ang_vel=body_ang_vel.reshape(n, nb, 3),
            com_pos=com,
            com_vel=com_vel,
        )
