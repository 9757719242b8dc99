"""MotionLibrary: many clips resident on one device, sampled for a batch of (clip, time) pairs at once.

The reference at any time is one pose: the joints interpolated between mocap frames (lerp of the root position and
hinge angles, slerp of the root and ball rotations) and the forward kinematics of exactly that pose. Lerping the
per-frame body positions instead cuts chords through fast motion: 16 cm off mid-interval on backflip (16 frames/s),
1 cm on spinkick.

FK runs at construction, not per sample: batched FK with velocity propagation is ~1,600 elementwise operations
per sample, several times the 5 ms budget for 4,096 samples on one CPU thread (a first cut measured 26 ms), where
a weighted gather of table rows costs ~2 ms. Each frame interval is split into equal steps at nodes, as few as
keep every body's rotation between two nodes under ``NODE_ARC``. At every node the exact pose and its FK are
evaluated in float64, with their time derivatives: velocities by propagation down the tree with the interval's
constant joint rates, accelerations by a second-order one-sided finite difference of those inside the interval.
``sample`` evaluates, per node interval, the cubic that matches value and derivative at both nodes, for every
body position, the COM, every body rotation (as a 4-vector, on quaternions sign-aligned along the clip), every
body velocity and the COM velocity: one weighted gather of four rows. The joints come from the same nodes by
slerp and lerp, which is exact (the nodes lie on the frames' arcs), so joint_q is the interpolated pose itself and
only the bodies carry the cubic's error, which shrinks as the fourth power of the arc. Measured on every shipped
clip (tests/test_library.py checks 1 mm / 1e-3 rad on all of them): body positions within 0.007 mm of FK of the
sampled joint_q, rotations within 1.5e-6 rad, COM within 0.002 mm; quaternion norms within 2e-6 of 1.

Velocities: joint rates (joint_qd) are constant within a frame interval, the exact derivative of the slerps and
lerps; the root's linear entry is the root COM's velocity (Newton's free-joint convention), equal to
body_lin_vel[:, 0]. Body and COM velocities are those of the interpolated pose: they vary inside a frame interval
and jump at frames, where the joint rates do. Nodes at frames hold one-sided values and derivatives for the
interval that ends there and the one that starts there, so a sample never blends two frame intervals. Away from
frames they agree with a 1 ms central difference of the sampled positions and rotations to 0.003 m/s, rad/s.

Looping clips repeat, their root carried forward by the per-cycle ground-plane displacement (last frame minus
first) once per completed cycle; the bodies and the COM move with it. Non-looping clips hold their last frame.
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

# Largest rotation [rad] of any body between two nodes (bounded by the sum of the joint angles swept along its
# path from the root). The cubic's error grows as its fourth power: 0.5 measured 0.05 mm, 1e-5 rad and quaternion
# norms 7.5e-6 off 1 on the shipped clips; 0.3 measures 0.007 mm and 1.5e-6 rad, for 2,574 nodes in place of
# 2,057 on the humanoid's 1,810 frames and a few % more sample time (backflip sweeps up to 2.4 rad per frame).
NODE_ARC = 0.3


class MotionLibraryError(ValueError):
    """Clips that do not fit the skeleton they are meant to drive."""


def frames_joint_q(clip: MotionClip, skeleton: Skeleton, joint_map: Mapping[str, str]) -> np.ndarray:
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
    most one frame boundary (unless the grid would exceed 4 cells per frame). Cell c stores the interval holding
    time (c - 1e-6) h, clip-local and clamped to [0, frames - 2] (the last frame starts none): it can only
    undershoot, even when the cell index of a query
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




def _slerp_arcs(q0: torch.Tensor, q1: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """(theta, u): slerp from q0 to q1 is cos(a theta) q0 + sin(a theta) u, theta the arc to the sign-aligned q1
    and u the unit tangent towards it (0 where theta = 0).

    2 atan2(|q1 - q0|, |q1 + q0|) is accurate at any angle; acos of the dot product is not, near 0.
    """
    q1 = torch.where((q0 * q1).sum(-1, keepdim=True) < 0, -q1, q1)
    theta = 2.0 * torch.atan2((q1 - q0).norm(dim=-1), (q1 + q0).norm(dim=-1))
    sin_theta = torch.sin(theta)[..., None]
    tangent = (q1 - torch.cos(theta)[..., None] * q0) / torch.where(sin_theta > 0, sin_theta, 1.0)
    return theta, torch.where(sin_theta > 0, tangent, 0.0)


class InterpolatedPose:
    """The interpolated pose of a library's frames, its FK and the exact velocities of both, in float64.

    Interval f runs from frame f to frame ``i1[f]``; ``__call__(f, alpha)`` evaluates it at fraction alpha.
    Used at construction only: clear rather than fast.
    """

    def __init__(self, skeleton: Skeleton, q: torch.Tensor, i1: torch.Tensor, dt: torch.Tensor):
        sk = self.sk = skeleton
        self.q = q
        self.rot_cols = [3] + [sk.coord_start[b] for b, t in enumerate(sk.joint_types) if t == BALL]
        self.hinge_cols = [sk.coord_start[b] for b, t in enumerate(sk.joint_types) if t == HINGE]
        cols = torch.tensor([c + i for c in self.rot_cols for i in range(4)])
        q0 = q[:, cols].view(len(q), -1, 4)
        self.rot0 = q0
        self.theta, self.tangent = _slerp_arcs(q0, q0[i1])
        rate = 1.0 / dt
        self.root_step = q[i1, 0:3] - q[:, 0:3]
        self.hinge_step = q[i1][:, self.hinge_cols] - q[:, self.hinge_cols]
        self.root_lin_vel = self.root_step * rate[:, None]
        self.root_ang_vel = _rotvec_rate(q[:, 3:7], q[i1, 3:7], dt)
        # Each joint's angular velocity in its parent body's frame (rest rotation applied): constant per interval.
        rest = sk.local_rot.to(q)
        axis = F.normalize(sk.hinge_axis.to(q), dim=-1)
        self.joint_ang_vel = torch.zeros(len(q), sk.num_bodies, 3, dtype=q.dtype)
        for b, t in enumerate(sk.joint_types):
            s = sk.coord_start[b]
            if t == BALL:
                w = _rotvec_rate(q[:, s : s + 4], q[i1, s : s + 4], dt)
            elif t == HINGE:
                w = axis[b] * ((q[i1, s] - q[:, s]) * rate)[:, None]
            else:
                continue
            self.joint_ang_vel[:, b] = rot.quat_rotate(rest[b], w)

    def __call__(self, f: torch.Tensor, alpha: torch.Tensor) -> dict[str, torch.Tensor]:
        sk, a = self.sk, alpha[:, None]
        q = self.q[f].clone()
        q[:, 0:3] += a * self.root_step[f]
        arc = a * self.theta[f]
        quats = torch.cos(arc)[..., None] * self.rot0[f] + torch.sin(arc)[..., None] * self.tangent[f]
        for j, c in enumerate(self.rot_cols):
            q[:, c : c + 4] = quats[:, j]
        q[:, self.hinge_cols] += a * self.hinge_step[f]
        pos, wrot = sk.forward_kinematics_local(q[:, 0:3], sk.local_rotations(q))
        com_arm = sk.body_com_world(pos, wrot) - pos
        # Velocity propagation: w_b = w_parent + W_parent w_joint, v_b = v_parent + w_parent x (p_b - p_parent).
        ang, lin = [], []
        for b, p in enumerate(sk.parents):
            if p < 0:
                ang.append(self.root_ang_vel[f])
                lin.append(self.root_lin_vel[f])
            else:
                ang.append(ang[p] + rot.quat_rotate(wrot[:, p], self.joint_ang_vel[f, b]))
                lin.append(lin[p] + torch.linalg.cross(ang[p], pos[:, b] - pos[:, p]))
        ang, lin = torch.stack(ang, 1), torch.stack(lin, 1)
        body_lin_vel = lin + torch.linalg.cross(ang, com_arm)
        m = sk.body_mass.to(q)
        m = m / m.sum()
        return {
            "joint_q": q,
            "body_pos": pos,
            "body_rot": wrot,
            "com": ((pos + com_arm) * m[:, None]).sum(1),
            "origin_vel": lin,
            "body_lin_vel": body_lin_vel,
            "com_vel": (body_lin_vel * m[:, None]).sum(1),
            "body_ang_vel": ang,
        }


class MotionLibrary:
    """Clips for one skeleton, on one device.

    Args:
        clips: the clips (any mix of looping and non-looping).
        skeleton: the character's skeleton.
        joint_map: clip joint name -> skeleton body (joint) name; ball joints of the skeleton that no clip joint
            maps to hold the identity.
        device: where the tables live and samples are returned.
        node_arc: the largest rotation of any body between two nodes on which FK is evaluated exactly (see
            ``NODE_ARC`` and the module docstring).
    """

    def __init__(
        self,
        clips: Sequence[MotionClip],
        skeleton: Skeleton,
        joint_map: Mapping[str, str],
        device: str | torch.device = "cpu",
        node_arc: float = NODE_ARC,
    ):
        if not clips:
            raise MotionLibraryError("a MotionLibrary needs at least one clip")
        self.device = torch.device(device)
        self.skeleton = skeleton.to(self.device)
        self.clip_names = tuple(c.name for c in clips)
        # Tables are built on the CPU in float64 and stored on the device in float32 (times in float64).
        sk = skeleton.to("cpu")
        self._ball_bodies = [b for b, t in enumerate(sk.joint_types) if t == BALL]
        f64 = dict(dtype=torch.float64)
        frame_q, offsets, counts = [], [], []
        n = 0
        for clip in clips:
            frame_q.append(torch.tensor(frames_joint_q(clip, sk, joint_map), **f64))
            offsets.append(n)
            counts.append(clip.num_frames)
            n += clip.num_frames
        q = torch.cat(frame_q)
        ft = torch.cat([torch.tensor(c.frame_times, **f64) for c in clips])

        self.frame_offset = torch.tensor(offsets, dtype=torch.long, device=self.device)
        self.frame_count = torch.tensor(counts, dtype=torch.long, device=self.device)
        self.durations = torch.tensor([c.duration for c in clips], **f64).to(self.device)
        self.loop = torch.tensor([c.loop for c in clips], dtype=torch.bool, device=self.device)

        # Frame interval f runs from frame f to frame f + 1; the last frame of a clip starts none (nxt is itself).
        first = torch.tensor(offsets)
        last = first + torch.tensor(counts) - 1
        is_last = torch.zeros(n, dtype=torch.bool)
        is_last[last] = True
        nxt = torch.where(is_last, torch.arange(n), torch.arange(n) + 1)
        dt = ft[nxt] - ft
        dt = torch.where(is_last, 1.0, dt)  # a clip's last frame starts no interval; keeps its rates finite
        pose = InterpolatedPose(sk, q, nxt, dt)

        # Nodes: every frame interval in equal steps that turn no body by more than node_arc, then each clip's last
        # frame. Each node is evaluated from the interval it starts (f, a) and from the one it ends (f_end, a_end):
        # they differ at frames, where the joint rates jump.
        swept = torch.zeros(n, sk.num_bodies, **f64)
        for b, (t, p) in enumerate(zip(sk.joint_types, sk.parents)):
            s = 3 if t == FREE else sk.coord_start[b]
            if t in (FREE, BALL):
                swept[:, b] = rot.quat_diff_angle(q[:, s : s + 4], q[nxt, s : s + 4])
            elif t == HINGE:
                swept[:, b] = (q[nxt, s] - q[:, s]).abs()
            if p >= 0:
                swept[:, b] += swept[:, p]
        steps_all = np.maximum(1, np.ceil(swept.max(1).values.numpy() / node_arc - 1e-9)).astype(np.int64)
        node_f, node_a, end_f, end_a, node_t, node_counts = [], [], [], [], [], []
        for o, clip in zip(offsets, clips):
            t = clip.frame_times
            steps = steps_all[o : o + len(t) - 1]
            f = np.append(np.repeat(np.arange(len(t) - 1), steps), len(t) - 2)
            a = np.append(np.concatenate([np.arange(k) / k for k in steps]), 1.0)
            tn = t[f] + a * (t[f + 1] - t[f])
            tn[-1] = t[-1]
            fe, ae = f.copy(), a.copy()
            at_frame = (a == 0.0) & (f > 0)
            fe[at_frame] -= 1
            ae[at_frame] = 1.0
            for lst, v in ((node_f, f + o), (node_a, a), (end_f, fe + o), (end_a, ae), (node_t, tn)):
                lst.append(v)
            node_counts.append(len(f))
        node_f, end_f = (torch.tensor(np.concatenate(v)) for v in (node_f, end_f))
        node_a, end_a = (torch.tensor(np.concatenate(v), **f64) for v in (node_a, end_a))
        node_times = [torch.tensor(v, **f64) for v in node_t]
        nn_ = len(node_f)
        start, finish = pose(node_f, node_a), pose(end_f, end_a)

        grid, first_cell, rate, self._lookup_steps = _interval_grid([t.numpy() for t in node_times])
        self._grid = torch.tensor(grid, dtype=torch.int32, device=self.device)
        self._grid_first = torch.tensor(first_cell, **f64).to(self.device)
        self._grid_rate = torch.tensor(rate, **f64).to(self.device)
        self._node_times = torch.cat(node_times).to(self.device)
        node_first = torch.tensor(np.cumsum([0] + node_counts[:-1]))
        node_last = node_first + torch.tensor(node_counts) - 1
        node_is_last = torch.zeros(nn_, dtype=torch.bool)
        node_is_last[node_last] = True
        node_nxt = torch.where(node_is_last, torch.arange(nn_), torch.arange(nn_) + 1)
        # Time of the node after i, +inf where i + 1 starts no interval: the grid's forward steps stop there.
        next_time = torch.where(node_is_last[node_nxt] | node_is_last, torch.inf, torch.cat(node_times)[node_nxt])
        self._next_time = next_time.to(self.device)

        # Joint rates of each node's frame interval: constant over the interval, the derivative of the slerps and
        # lerps. The root's linear entry is replaced in sample() by the root COM's velocity (Newton's convention).
        qd = torch.zeros(n, sk.num_dofs, **f64)
        for b, t in enumerate(sk.joint_types):
            d, s = sk.dof_start[b], sk.coord_start[b]
            if t == FREE:
                qd[:, 3:6] = pose.root_ang_vel
            elif t == BALL:
                # Newton's ball joint_qd is the angular velocity in the parent frame: log(q1 q0^-1) / dt.
                qd[:, d : d + 3] = _rotvec_rate(q[:, s : s + 4], q[nxt, s : s + 4], dt)
            elif t == HINGE:
                qd[:, d] = pose.hinge_step[:, pose.hinge_cols.index(s)] / dt
        self._qd_table = qd[node_f].float().to(self.device).contiguous()

        # The cubic's columns: body positions, COM, body rotations (sign-aligned along the clip, so that no cubic
        # runs from q to -q), then body velocities, COM velocity, body angular velocities. The derivatives of the
        # positions are the exact velocities; those of the velocities one-sided second-order finite differences of
        # the exact velocities, inside the frame interval (float64, so the step can be tiny).
        nb = sk.num_bodies
        wrot = start["body_rot"]
        flips = torch.where((wrot[1:] * wrot[:-1]).sum(-1) < 0, -1.0, 1.0).to(wrot)
        flips[node_first[1:] - 1] = 1.0  # no relation across clips
        wrot = wrot * torch.cat([torch.ones_like(flips[:1]), flips]).cumprod(0)[..., None]

        def velocities(e):
            return torch.cat([e["body_lin_vel"].flatten(1), e["com_vel"], e["body_ang_vel"].flatten(1)], 1)

        def acceleration(f, a, v0, backward):
            h = 1e-4
            step = torch.where((backward & (a >= 2 * h)) | (a + 2 * h > 1.0), -h, h)
            v1, v2 = (velocities(pose(f, a + k * step)) for k in (1, 2))
            return (4.0 * v1 - 3.0 * v0 - v2) / (2.0 * step * dt[f])[:, None]

        def quat_rate(w):  # dq/dt = 1/2 (w, 0) q for world angular velocity w
            return 0.5 * rot.quat_mul(F.pad(w, (0, 1)), wrot)

        positions = torch.cat([start["body_pos"].flatten(1), start["com"], wrot.flatten(1)], 1)
        vel_start, vel_end = velocities(start), velocities(finish)
        value_start = torch.cat([positions, vel_start], 1)
        value_end = torch.cat([positions, vel_end], 1)
        rate_start = torch.cat([start["origin_vel"].flatten(1), start["com_vel"],
                                quat_rate(start["body_ang_vel"]).flatten(1),
                                acceleration(node_f, node_a, vel_start, torch.zeros(nn_, dtype=torch.bool))], 1)
        rate_end = torch.cat([finish["origin_vel"].flatten(1), finish["com_vel"],
                              quat_rate(finish["body_ang_vel"]).flatten(1),
                              acceleration(end_f, end_a, vel_end, torch.ones(nn_, dtype=torch.bool))], 1)
        # The cubic of interval i (node i to i + 1) in powers of s: four rows per interval, read together.
        h = (self._node_times.cpu()[node_nxt] - self._node_times.cpu())[:, None]
        p0, m0, p1, m1 = value_start, h * rate_start, value_end[node_nxt], h * rate_end[node_nxt]
        cubic = torch.stack([p0, m0, 3.0 * (p1 - p0) - 2.0 * m0 - m1, 2.0 * (p0 - p1) + m0 + m1], 1)
        width = cubic.shape[-1]
        # One more row per clip: its per-cycle ground-plane shift under every position (weighted by cycles).
        # Only the translation is carried: mocap loops rarely end at exactly the first frame's heading (walk is
        # 0.12 rad off), and compounding that yaw would curve a straight walk.
        cycle_shift = q[last, 0:2] - q[first, 0:2]
        # [C] m/s: how far the root gets over the ground per second of the clip (a heading task's natural speed).
        self.mean_planar_speed = (cycle_shift.norm(dim=-1) / self.durations.cpu()).to(self.device)
        shift = torch.zeros(len(clips), nb + 1, 3, **f64)
        shift[:, :, 0:2] = cycle_shift[:, None]
        shift = F.pad(shift.flatten(1), (0, width - 3 * (nb + 1)))
        self._cubic_table = torch.cat([cubic.reshape(4 * nn_, width), shift]).float().to(self.device)
        self._cubic_rows = torch.tensor([0, 1, 2, 3, 4 * nn_], dtype=torch.int32, device=self.device)
        self._cubic_split = (3 * nb, 3, 4 * nb, 3 * nb, 3, 3 * nb)

        # Joints: slerp (root and ball rotations) and lerp (hinge angles) between nodes, from one weighted two-row
        # sum (embedding_bag). Slerp from node i to i + 1 is q(s) = cos(s theta) q_i + sin(s theta) u_i, both
        # fixed per node, so a sample costs one sine per weight instead of a dot product, an acos and three sines.
        # Hinge angles ride along in chunks of 4: rows (h_i, h_i+1 - h_i), weights (1, s), so that joint_q is a
        # single column gather. theta = 0 keeps q_i (u = 0); so does a clip's last node, which starts no interval.
        jq = start["joint_q"]
        rot_cols = torch.tensor([c + i for c in pose.rot_cols for i in range(4)])
        quats = jq[:, rot_cols].view(nn_, -1, 4)
        n_rot = quats.shape[1]
        theta, tangent = _slerp_arcs(quats, quats[node_nxt])
        n_hinge_slots = -(-len(pose.hinge_cols) // 4)
        hinges = torch.zeros(nn_, n_hinge_slots * 4, **f64)
        hinges[:, : len(pose.hinge_cols)] = jq[:, pose.hinge_cols]
        hinge_step = hinges[node_nxt] - hinges
        # Rows of node i, 4 floats each: q_i of every rotation, the hinge chunks, u_i, the hinge steps.
        slots = n_rot + n_hinge_slots
        self._pose_table = torch.cat(
            [quats, hinges.view(nn_, n_hinge_slots, 4), tangent, hinge_step.view(nn_, n_hinge_slots, 4)], 1
        ).float().reshape(nn_ * 2 * slots, 4).to(self.device)
        self._pose_stride = 2 * slots
        self._n_slots = slots
        # The rotation weights are sin(s theta + (pi/2, 0)) = (cos, sin), from one addcmul and one sine over all
        # slots; the hinge slots' (1, s) are written after.
        self._n_sin = 2 * n_rot
        self._pose_rows = torch.tensor(
            [r for k in range(slots) for r in (k, slots + k)], dtype=torch.int32, device=self.device
        )
        angle = torch.zeros(nn_, slots, 2)
        angle[:, :n_rot] = theta[:, :, None].float()
        self._pose_angle = angle.view(nn_, -1).to(self.device)
        phase = torch.zeros(slots, 2)
        phase[:n_rot, 0] = 0.5 * np.pi
        self._pose_phase = phase.view(-1).to(self.device)
        # joint_q gathers its columns from the flattened slots; the root position is body 0's.
        jq_cols = [0] * 3 + [0, 1, 2, 3]
        for b, t in enumerate(sk.joint_types[1:], start=1):
            if t == BALL:
                j = 1 + self._ball_bodies.index(b)
                jq_cols += [4 * j + i for i in range(4)]
            elif t == HINGE:
                jq_cols.append(4 * n_rot + pose.hinge_cols.index(sk.coord_start[b]))
        assert len(jq_cols) == sk.num_coords
        self._joint_q_cols = torch.tensor(jq_cols, dtype=torch.int32, device=self.device)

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
        """[N] int32 global index of the node starting the interval that holds clip time tau (see _interval_grid)."""
        cell = torch.addcmul(self._grid_first.index_select(0, clip_ids), tau, self._grid_rate.index_select(0, clip_ids))
        # The clamp only matters for a NaN time, whose pose is NaN anyway, but must not index out of the grid.
        cell = cell.floor_().to(torch.int32).clamp_(0, self._grid.shape[0] - 1)
        i = self._grid.index_select(0, cell)
        for _ in range(self._lookup_steps):
            i += self._next_time.index_select(0, i) <= tau
        return i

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
        i = self._interval(clip_ids, tau)
        t0, t1 = self._node_times.index_select(0, i), self._node_times.index_select(0, i + 1)
        s = ((tau - t0) / (t1 - t0)).clamp(0.0, 1.0).float()
        n, nb = i.shape[0], self.skeleton.num_bodies

        weights = torch.addcmul(self._pose_phase, s[:, None], self._pose_angle.index_select(0, i)).sin_()
        # The hinge slots' weights (1, s) are written back after: sin_ over the whole contiguous tensor is about
        # twice as fast as over its rotation columns alone.
        weights[:, self._n_sin :: 2] = 1.0
        weights[:, self._n_sin + 1 :: 2] = s[:, None]
        rows = torch.add(self._pose_rows, i[:, None], alpha=self._pose_stride)
        pose = F.embedding_bag(rows.view(-1, 2), self._pose_table, per_sample_weights=weights.view(-1, 2), mode="sum")
        joint_q = pose.view(n, 4 * self._n_slots).index_select(1, self._joint_q_cols)

        # The cubic in powers of s, then the cycle shift.
        s2 = s * s
        cubic_weights = torch.stack([torch.ones_like(s), s, s2, s2 * s, cycles.float()], 1)
        cubic_rows = torch.add(self._cubic_rows, i[:, None], alpha=4)
        cubic_rows[:, 4] = self._cubic_rows[4] + clip_ids
        out = F.embedding_bag(cubic_rows, self._cubic_table, per_sample_weights=cubic_weights, mode="sum")
        body_pos, com, body_rot, body_lin_vel, com_vel, body_ang_vel = out.split(self._cubic_split, 1)
        joint_q[:, 0:3] = body_pos[:, 0:3]
        qd = self._qd_table.index_select(0, i)
        qd[:, 0:3] = body_lin_vel[:, 0:3]
        return CharacterState(
            root_pos=joint_q[:, 0:3],
            root_rot=joint_q[:, 3:7],
            root_lin_vel=qd[:, 0:3],
            root_ang_vel=qd[:, 3:6],
            joint_q=joint_q,
            joint_qd=qd,
            body_pos=body_pos.view(n, nb, 3),
            body_rot=body_rot.view(n, nb, 4),
            body_lin_vel=body_lin_vel.view(n, nb, 3),
            body_ang_vel=body_ang_vel.view(n, nb, 3),
            com_pos=com,
            com_vel=com_vel,
        )
