"""MotionLibrary: many clips resident on one device, sampled for a batch of (clip, time) pairs at once.

Per-frame quantities (joint coordinates, FK of every body, centre of mass) and per-interval velocities (finite
differences of consecutive frames) are computed once at construction, and so is the arc of every rotation over
every frame interval. ``sample`` then only gathers and interpolates (lerp for positions and hinge angles, slerp for
rotations); body poses interpolate the per-frame FK, within the slerp's chord error (sub-millimetre at mocap frame
rates) of where the simulator puts the bodies when it is set to the sampled joint coordinates.

Velocities are constant within a frame interval: they are the exact time derivative of the interpolated root
position and joint rotations, and (up to FK curvature) of the body positions.

Looping clips repeat, their root carried forward by the per-cycle ground-plane displacement (last frame minus
first) once per completed cycle. Non-looping clips hold their last frame.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
import torch
import torch.nn.functional as F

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


def _interval_grid(frame_times: Sequence[np.ndarray]) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
    """Constant-time frame-interval lookup: (grid, each clip's first cell, each clip's cells per second, steps).

    Each clip gets a uniform grid whose cell width h is below its shortest frame interval, so a cell holds at
    most one frame boundary (unless the grid would exceed 4 cells per frame). Cell c stores the interval holding time (c - 1e-6) h, clip-local and clamped to
    [0, frames - 2] (the last frame starts none): it can only undershoot, even when the cell index of a query
    rounds up, and ``steps`` forward checks against the next frame's time then land on the exact interval.
    Grid indices are global (clip offsets added).
    """
    grid, first_cell, rate, steps = [], [], [], 1
    n_frames = n_cells = 0
    for t in frame_times:
        m = len(t)
        # At most 4 cells per frame, so one very short interval costs extra steps instead of a huge grid.
        h = max(0.75 * float(np.diff(t).min()), float(t[-1]) / (4 * m))
        cells = np.arange(int(np.floor(t[-1] / h)) + 2)  # the last one catches tau = duration rounding up
        lo = np.clip(np.searchsorted(t, (cells - 1e-6) * h, side="right") - 1, 0, m - 2)
        hi = np.clip(np.searchsorted(t, (cells + 1 + 1e-6) * h, side="right") - 1, 0, m - 2)
        steps = max(steps, int((hi - lo).max()))
        grid.append(lo + n_frames)
        first_cell.append(n_cells)
        rate.append(1.0 / h)
        n_frames += m
        n_cells += len(cells)
    return np.concatenate(grid), np.array(first_cell, dtype=np.float64), np.array(rate), steps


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
        # float64 keeps frame times exact. Frame indices are int32 in sample() (half the index traffic).
        self._frame_times = torch.cat(frame_times).to(self.device)
        grid, first_cell, rate, self._lookup_steps = _interval_grid([c.frame_times for c in clips])
        self._grid = torch.tensor(grid, dtype=torch.int32, device=self.device)
        self._grid_first = torch.tensor(first_cell, **f64).to(self.device)
        self._grid_rate = torch.tensor(rate, **f64).to(self.device)

        # Per-interval velocities by finite differences (interval i = frames i -> i+1); the last frame of each
        # clip repeats its clip's last interval so any frame index is valid.
        idx = torch.arange(n, device=self.device)
        last = self.frame_offset + self.frame_count - 1
        is_last = torch.zeros(n, dtype=torch.bool, device=self.device)
        is_last[last] = True
        i0 = torch.where(is_last, idx - 1, idx)
        i1 = torch.where(is_last, idx, (idx + 1).clamp(max=n - 1))
        # Time of the frame after f, +inf where f + 1 starts no interval: the grid's forward steps stop there.
        self._next_time = torch.where(is_last[i1] | is_last, torch.inf, self._frame_times[i1])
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

        # sample() reads three tables, one row gather each: a weighted two-row sum (embedding_bag) for the
        # rotations and hinge angles, a weighted three-row sum for the positions, and the interval velocities.
        # Every output is a view of these but joint_q, one column gather. Indices are int32 and the weights of the
        # rotations are sines of precomputed angles, so no op beyond these runs over the big per-sample arrays.
        nb, nbq = sk.num_bodies, len(self._ball_bodies)
        ball_cols = [sk.coord_start[b] + i for b in self._ball_bodies for i in range(4)]
        hinge_cols = [sk.coord_start[b] for b, t in enumerate(sk.joint_types) if t == HINGE]
        # Distinct per-frame rotations: the root joint's, the ball joints', then the world rotations of bodies
        # not already among them (the root's is the root joint's, and a welded body with an identity rest frame
        # has its parent's).
        own, src = [], []
        for b in range(nb):
            p = sk.parents[b]
            rest_identity = bool(torch.allclose(sk.local_rot[b], sk.local_rot.new_tensor([0.0, 0.0, 0.0, 1.0])))
            if p < 0:
                src.append(0)
            elif sk.joint_types[b] == "fixed" and rest_identity:
                src.append(src[p])
            else:
                src.append(1 + nbq + len(own))
                own.append(b)
        quats = torch.cat([q[:, 3:7], q[:, ball_cols], body_rot[:, own].reshape(n, -1)], 1).view(n, -1, 4)
        n_rot = quats.shape[1]
        # Slerp from frame f to f + 1 is q(a) = cos(a theta) q_f + sin(a theta) u_f, with theta the arc to the
        # sign-aligned q_f+1 and u_f the unit tangent towards it: both are fixed per interval, so they are computed
        # here, in float64, and a sample costs one sine per weight instead of a dot product, an acos and three
        # sines. 2 atan2(|q1 - q0|, |q1 + q0|) is accurate at any angle; acos of the dot product is not, near 0.
        # theta = 0 keeps q_f (u = 0); so does the last frame of a clip (i1 is itself), which starts no interval.
        q0 = quats.to(torch.float64)
        q1 = q0[i1]
        q1 = torch.where((q0 * q1).sum(-1, keepdim=True) < 0, -q1, q1)
        theta = 2.0 * torch.atan2((q1 - q0).norm(dim=-1), (q1 + q0).norm(dim=-1))
        sin_theta = torch.sin(theta)[..., None]
        tangent = (q1 - torch.cos(theta)[..., None] * q0) / torch.where(sin_theta > 0, sin_theta, 1.0)
        tangent = torch.where(sin_theta > 0, tangent, 0.0)
        # Hinge angles ride along in chunks of 4: rows (h_f, h_f+1 - h_f), weights (1, a). Having them in the
        # same output as the rotations lets joint_q be a single column gather.
        n_hinge_slots = -(-len(hinge_cols) // 4)
        hinges = torch.zeros(n, n_hinge_slots * 4, device=self.device, **f64)
        hinges[:, : len(hinge_cols)] = q[:, hinge_cols].double()
        hinge_step = hinges[i1] - hinges
        # Rows of frame f, 4 floats each: q_f of every rotation, the hinge chunks, u_f, the hinge steps.
        width = n_rot + n_hinge_slots
        self._pose_table = torch.cat(
            [q0, hinges.view(n, n_hinge_slots, 4), tangent, hinge_step.view(n, n_hinge_slots, 4)], 1
        ).float().reshape(n * 2 * width, 4)
        self._pose_stride = 2 * width
        # Output slots: the world rotation of every body, the local rotation of every ball joint, then the hinge
        # chunks; each sums two rows of frame f's block. The rotation weights are sin(a theta + (pi/2, 0)) =
        # (cos, sin), from one addcmul and one sine over all slots; the hinge slots' (1, a) are written after.
        slot_src = src + [1 + j for j in range(nbq)] + [n_rot + j for j in range(n_hinge_slots)]
        n_rot_slots = nb + nbq
        self._n_slots = len(slot_src)
        self._n_sin = 2 * n_rot_slots
        self._pose_rows = torch.tensor(
            [r for k in slot_src for r in (k, width + k)], dtype=torch.int32, device=self.device
        )
        angle = torch.zeros(n, self._n_slots, 2, device=self.device)
        angle[:, :n_rot_slots] = theta[:, slot_src[:n_rot_slots], None].float()
        self._pose_angle = angle.view(n, -1)
        phase = torch.zeros(self._n_slots, 2)
        phase[:n_rot_slots, 0] = 0.5 * np.pi
        self._pose_phase = phase.view(-1).to(self.device)
        # joint_q gathers its columns from the flattened slots; the root position comes from the positions.
        jq_cols = [0] * 3 + [0, 1, 2, 3]  # the root joint's rotation is body 0's slot
        for b, t in enumerate(sk.joint_types[1:], start=1):
            if t == BALL:
                j = self._ball_bodies.index(b)
                jq_cols += [4 * (nb + j) + i for i in range(4)]
            elif t == HINGE:
                jq_cols.append(4 * n_rot_slots + hinge_cols.index(sk.coord_start[b]))
        assert len(jq_cols) == sk.num_coords
        self._joint_q_cols = torch.tensor(jq_cols, dtype=torch.int32, device=self.device)

        # Positions (root, bodies, centre of mass): rows f and f + 1 weighted (1 - a, a), plus the row of f's
        # clip per-cycle ground-plane shift weighted by the completed cycles.
        lin = torch.cat([q[:, 0:3], body_pos.reshape(n, -1), com], 1)
        clip_of_frame = torch.repeat_interleave(torch.arange(self.num_clips, device=self.device), self.frame_count)
        shift = torch.zeros_like(lin)
        for start in range(0, lin.shape[1], 3):
            shift[:, start : start + 2] = self._cycle_shift[clip_of_frame]
        self._lin_table = torch.cat([lin, shift]).contiguous()
        self._lin_rows = torch.tensor([0, 1, n], dtype=torch.int32, device=self.device)
        self._lin_split = (3, 3 * nb, 3)

        self._vel_table = torch.cat(
            [qd, body_lin_vel.reshape(n, -1), body_ang_vel.reshape(n, -1), com_vel], 1
        ).contiguous()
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
        """(time inside the cycle, completed cycles) in float64."""
        t = times.to(device=self.device, dtype=torch.float64)
        dur = self.durations.index_select(0, clip_ids)
        loop = self.loop.index_select(0, clip_ids)
        cycles = torch.where(loop, torch.floor(t / dur), torch.zeros_like(t))
        tau = torch.where(loop, t - cycles * dur, t.clamp(min=0.0))
        tau = torch.minimum(tau.clamp(min=0.0), dur)
        return tau, cycles

    def _interval(self, clip_ids: torch.Tensor, tau: torch.Tensor) -> torch.Tensor:
        """[N] int32 global index of the frame starting the interval that holds clip time tau (see _interval_grid)."""
        cell = torch.addcmul(self._grid_first.index_select(0, clip_ids), tau, self._grid_rate.index_select(0, clip_ids))
        # The clamp only matters for a NaN time, whose pose is NaN anyway, but must not index out of the grid.
        cell = cell.floor_().to(torch.int32).clamp_(0, self._grid.shape[0] - 1)
        f = self._grid.index_select(0, cell)
        for _ in range(self._lookup_steps):
            f += self._next_time.index_select(0, f) <= tau
        return f

    def phase(self, clip_ids: torch.Tensor, times: torch.Tensor) -> torch.Tensor:
        """[N] phase in [0, 1): position inside the cycle (non-looping clips: 1 - eps at and past the end)."""
        clip_ids = clip_ids.to(self.device, torch.long)
        tau, _ = self._cycle_time(clip_ids, times)
        ph = (tau / self.durations.index_select(0, clip_ids)).float()
        return ph.clamp(max=float(np.nextafter(np.float32(1.0), np.float32(0.0))))

    def sample(self, clip_ids: torch.Tensor, times: torch.Tensor) -> CharacterState:
        """Reference state of clip ``clip_ids[i]`` at time ``times[i]`` (seconds from the clip start)."""
        clip_ids = clip_ids.to(self.device, torch.long)
        tau, cycles = self._cycle_time(clip_ids, times)
        f = self._interval(clip_ids, tau)
        t0, t1 = self._frame_times.index_select(0, f), self._frame_times.index_select(0, f + 1)
        alpha = ((tau - t0) / (t1 - t0)).clamp(0.0, 1.0).float()

        n, nb = f.shape[0], self.skeleton.num_bodies
        weights = torch.addcmul(self._pose_phase, alpha[:, None], self._pose_angle.index_select(0, f)).sin_()
        # The hinge slots' weights (1, a) are written back after: sin_ over the whole contiguous tensor is about
        # twice as fast as over its rotation columns alone.
        weights[:, self._n_sin :: 2] = 1.0
        weights[:, self._n_sin + 1 :: 2] = alpha[:, None]
        rows = torch.add(self._pose_rows, f[:, None], alpha=self._pose_stride)
        pose = F.embedding_bag(rows.view(-1, 2), self._pose_table, per_sample_weights=weights.view(-1, 2), mode="sum")
        pose = pose.view(n, 4 * self._n_slots)
        lin_weights = torch.stack([1.0 - alpha, alpha, cycles.float()], 1)
        lin = F.embedding_bag(
            torch.add(self._lin_rows, f[:, None]), self._lin_table, per_sample_weights=lin_weights, mode="sum"
        )
        root_pos, body_pos, com = lin.split(self._lin_split, 1)
        joint_q = pose.index_select(1, self._joint_q_cols)
        joint_q[:, 0:3] = root_pos
        # Body poses interpolate the per-frame FK; between frames this differs from FK of the interpolated joints
        # by the chord error of the slerp (sub-millimetre at mocap frame rates) and costs a fraction of FK.
        body_pos = body_pos.reshape(n, nb, 3)
        body_rot = pose[:, : 4 * nb].view(n, nb, 4)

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
