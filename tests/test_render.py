"""Headless rendering: the MuJoCo scene is posed like our FK, videos decode with the right frames and size, the
picture follows the pose and the ghost, both backends frame the same shot, and goal markers are drawn where they
are (the camera backing off for far ones)."""

import imageio.v3 as iio
import imageio_ffmpeg
import numpy as np
import pytest
import torch

from mimic import ASSETS_DIR
from mimic.markers import Marker
from mimic.motion import rotations as rot
from mimic.motion.skeleton import BALL, FREE, HINGE, Skeleton
from mimic.render import (
    BACKENDS,
    CHARACTER_RGBA,
    MujocoPainter,
    MujocoScene,
    RenderBackendUnavailable,
    TrackingCamera,
    character_height,
    render_frames,
    render_video,
    tracking_camera,
    zero_pose,
)

HUMANOID = ASSETS_DIR / "characters" / "humanoid.xml"
W, H = 160, 120


@pytest.fixture(scope="module")
def skeleton():
    return Skeleton.from_mjcf(HUMANOID)


@pytest.fixture(scope="module")
def mujoco_backend():
    """Skip unless MuJoCo can open a headless GL context here."""
    try:
        MujocoPainter(HUMANOID, W, H, ghost=False).close()
    except RenderBackendUnavailable as exc:
        pytest.skip(f"mujoco backend cannot initialise here: {exc}")
    return "mujoco"


def squat_frames(skeleton: Skeleton, num_frames: int, travel: float = 0.0) -> torch.Tensor:
    """Standing pose, knees bending from 0 to 1.2 rad and the root sliding ``travel`` m along +x."""
    q = zero_pose(skeleton).repeat(num_frames, 1)
    s = torch.linspace(0.0, 1.0, num_frames)
    q[:, 0] = travel * s
    q[:, 2] = 0.9
    for knee in ("right_knee", "left_knee"):
        q[:, skeleton.coord_start[skeleton.body_index(knee)]] = -1.2 * s
    return q


def random_joint_q(skeleton: Skeleton, n: int, gen: torch.Generator) -> torch.Tensor:
    q = torch.zeros(n, skeleton.num_coords)
    for b, t in enumerate(skeleton.joint_types):
        s = skeleton.coord_start[b]
        if t == FREE:
            q[:, 0:3] = torch.randn(n, 3, generator=gen)
            q[:, 3:7] = rot.quat_normalize(torch.randn(n, 4, generator=gen))
        elif t == BALL:
            q[:, s : s + 4] = rot.quat_normalize(torch.randn(n, 4, generator=gen))
        elif t == HINGE:
            q[:, s] = torch.rand(n, generator=gen) * 4 - 2
    return q


def decode(path) -> tuple[list[np.ndarray], tuple[int, int]]:
    reader = imageio_ffmpeg.read_frames(str(path))
    meta = reader.__next__()
    w, h = meta["size"]
    frames = [np.frombuffer(buf, np.uint8).reshape(h, w, 3) for buf in reader]
    return frames, (w, h)


def character_pixels(img: np.ndarray) -> np.ndarray:
    """Mask of the character's orange (red high, blue low): nothing else in the shot has that hue."""
    r, g, b = (img[..., i].astype(int) for i in range(3))
    return (r > 150) & (b < 110) & (r - b > 80)


def ghost_pixels(img: np.ndarray) -> np.ndarray:
    """Mask of bluish pixels (the ghost's colour, also the MuJoCo sky's: compare counts between pictures)."""
    r, b = img[..., 0].astype(int), img[..., 2].astype(int)
    return (b - r > 40) & (b > 120)


# ------------------------------------------------------------------ scene and camera (no OpenGL needed)


def test_scene_pose_matches_skeleton_fk(skeleton):
    """qpos written from xyzw joint_q (MuJoCo wants wxyz) puts both copies' bodies where our FK does."""
    gen = torch.Generator().manual_seed(3)
    q = random_joint_q(skeleton, 3, gen)
    ghost = random_joint_q(skeleton, 3, gen)
    scene = MujocoScene(HUMANOID, ghost=True, width=W, height=H)
    want_pos, want_rot = skeleton.forward_kinematics(q.double())
    ghost_pos, _ = skeleton.forward_kinematics(ghost.double())
    for i in range(3):
        scene.set_pose(q[i].double().numpy(), ghost[i].double().numpy())
        np.testing.assert_allclose(scene.body_xpos("character/"), want_pos[i].numpy(), atol=1e-6)
        np.testing.assert_allclose(scene.body_xpos("ghost/"), ghost_pos[i].numpy(), atol=1e-6)
        ids = [scene.model.body("character/" + n).id for n in skeleton.body_names]
        xquat = torch.from_numpy(scene.data.xquat[ids][:, [1, 2, 3, 0]].copy())
        assert torch.allclose(rot.quat_diff_angle(xquat, want_rot[i]), torch.zeros(()).double(), atol=1e-6)


def test_scene_without_ghost_has_one_copy(skeleton):
    scene = MujocoScene(HUMANOID, ghost=False, width=W, height=H)
    assert scene.model.nq == skeleton.num_coords
    # floor + the character's own geoms
    assert scene.model.ngeom == 1 + MujocoScene(HUMANOID, ghost=True).model.ngeom // 2


def test_camera_basis_is_mujocos(skeleton):
    """The matplotlib view reuses our camera basis; it must be the one MuJoCo renders with."""
    import mujoco

    scene = MujocoScene(HUMANOID, width=W, height=H)
    scene.set_pose(squat_frames(skeleton, 1)[0].double().numpy())
    cam = tracking_camera(skeleton, np.array([[0.3, -0.2, 0.9]]))
    mjcam = mujoco.MjvCamera()
    mjcam.type = mujoco.mjtCamera.mjCAMERA_FREE
    mjcam.lookat[:], mjcam.distance = cam.lookat[0], cam.distance
    mjcam.azimuth, mjcam.elevation = cam.azimuth, cam.elevation
    vscene = mujoco.MjvScene(scene.model, maxgeom=100)
    mujoco.mjv_updateScene(scene.model, scene.data, mujoco.MjvOption(), mujoco.MjvPerturb(), mjcam,
                           mujoco.mjtCatBit.mjCAT_ALL, vscene)
    forward, right, up = cam.basis()
    np.testing.assert_allclose(vscene.camera[0].forward, forward, atol=1e-5)
    np.testing.assert_allclose(vscene.camera[0].up, up, atol=1e-5)
    # The scene holds a stereo pair of eyes either side of the camera centre.
    centre = 0.5 * (np.array(vscene.camera[0].pos) + np.array(vscene.camera[1].pos))
    np.testing.assert_allclose(centre, cam.lookat[0] - cam.distance * forward, atol=1e-4)
    assert np.dot(right, [0.0, 0.0, 1.0]) == pytest.approx(0.0, abs=1e-12)


def test_tracking_camera_follows_root_and_midpoint(skeleton):
    root = np.array([[0.0, 0.0, 0.9], [2.0, 1.0, 0.5]])
    cam = tracking_camera(skeleton, root)
    np.testing.assert_allclose(cam.lookat[:, :2], root[:, :2])
    assert cam.lookat[0, 2] == cam.lookat[1, 2]  # fixed height: a jump shows as motion in the picture
    with_ghost = tracking_camera(skeleton, root, root + np.array([0.0, 1.0, 0.0]))
    np.testing.assert_allclose(with_ghost.lookat[:, 1], root[:, 1] + 0.5)
    assert isinstance(cam, TrackingCamera) and cam.distance > 3.0  # the humanoid is ~1.5 m tall


# ------------------------------------------------------------------ matplotlib backend


def test_matplotlib_mp4_decodes_with_frame_count_and_size(skeleton, tmp_path, capsys):
    q = squat_frames(skeleton, 7)
    result = render_video(HUMANOID, q, tmp_path / "squat.mp4", fps=30, backend="matplotlib", width=W, height=H)
    assert result.backend == "matplotlib" and result.frames == 7 and result.gif_path is None
    assert "render backend: matplotlib" in capsys.readouterr().out
    frames, size = decode(result.path)
    assert size == (W, H)
    assert len(frames) == 7
    # H.264 is lossy, but a 1.2 rad knee bend moves whole limbs.
    assert np.abs(frames[0].astype(int) - frames[-1].astype(int)).max() > 100


def test_matplotlib_frames_follow_the_pose(skeleton):
    q = squat_frames(skeleton, 3)
    _, frames = render_frames(HUMANOID, torch.cat([q, q[:1]]), backend="matplotlib", width=W, height=H)
    assert frames[0].shape == (H, W, 3) and frames[0].dtype == np.uint8
    assert not np.array_equal(frames[0], frames[1])
    assert not np.array_equal(frames[1], frames[2])
    np.testing.assert_array_equal(frames[0], frames[3])  # same pose, same picture


def test_matplotlib_ghost_changes_the_picture(skeleton):
    q = squat_frames(skeleton, 2)
    _, plain = render_frames(HUMANOID, q, backend="matplotlib", width=W, height=H)
    _, ghosted = render_frames(HUMANOID, q, ghost_joint_q=q, backend="matplotlib", width=W, height=H)
    changed = np.abs(plain[0].astype(int) - ghosted[0].astype(int)).max(-1) > 30
    assert changed.sum() > 100
    # The ghost is another colour: the character's orange does not grow (the camera re-centres between the two,
    # so the orange moves, but its amount stays about the same).
    assert abs(int(character_pixels(ghosted[0]).sum()) - int(character_pixels(plain[0]).sum())) < 40
    assert ghost_pixels(ghosted[0]).sum() > ghost_pixels(plain[0]).sum() + 50


def test_matplotlib_camera_tracks_the_root(skeleton):
    q = squat_frames(skeleton, 2, travel=6.0)  # 6 m: off screen for a fixed camera
    _, frames = render_frames(HUMANOID, q, backend="matplotlib", width=W, height=H)
    for img in frames:
        ys, xs = np.nonzero(character_pixels(img))
        assert len(xs) > 50
        assert W / 3 < xs.mean() < 2 * W / 3


def test_gif_has_every_frame(skeleton, tmp_path):
    q = squat_frames(skeleton, 5)
    result = render_video(HUMANOID, q, tmp_path / "squat.mp4", backend="matplotlib", width=W, height=H, gif=True)
    assert result.gif_path == tmp_path / "squat.gif"
    gif = iio.imread(result.gif_path, index=None)
    assert gif.shape[:3] == (5, H, W)


def test_bad_inputs(skeleton, tmp_path):
    q = squat_frames(skeleton, 2)
    with pytest.raises(ValueError, match="joint coordinates"):
        render_video(HUMANOID, q[:, :-1], tmp_path / "a.mp4", backend="matplotlib")
    with pytest.raises(ValueError, match="ghost_joint_q"):
        render_video(HUMANOID, q, tmp_path / "a.mp4", ghost_joint_q=q[:1], backend="matplotlib")
    with pytest.raises(ValueError, match="even"):
        render_video(HUMANOID, q, tmp_path / "a.mp4", width=161, backend="matplotlib")
    with pytest.raises(ValueError, match=r"\.mp4"):
        render_video(HUMANOID, q, tmp_path / "a.avi", backend="matplotlib")
    with pytest.raises(ValueError, match="unknown render backend"):
        render_video(HUMANOID, q, tmp_path / "a.mp4", backend="vulkan")
    bad = q.clone()
    bad[1, 4] = float("nan")
    with pytest.raises(ValueError, match="frame 1"):
        render_video(HUMANOID, bad, tmp_path / "a.mp4", backend="matplotlib")


# ------------------------------------------------------------------ goal markers

RED, GREEN, MAGENTA = (0.9, 0.1, 0.1, 1.0), (0.1, 0.8, 0.2, 1.0), (0.8, 0.15, 0.85, 1.0)


def ortho_pixel(camera: TrackingCamera, point, t: int = 0) -> tuple[int, int]:
    """(row, column) of a world point in the matplotlib backend's orthographic view of frame t."""
    _, right, up = camera.basis()
    half_h = camera.distance * np.tan(np.radians(camera.fovy) / 2)
    rel = np.asarray(point, dtype=float) - camera.lookat[t]
    x, y = rel @ right / (half_h * W / H), rel @ up / half_h
    return int((1 - y) / 2 * H), int((x + 1) / 2 * W)


def perspective_pixel(camera: TrackingCamera, point, t: int = 0) -> tuple[int, int]:
    """(row, column) of a world point in MuJoCo's perspective view of frame t."""
    forward, right, up = camera.basis()
    rel = np.asarray(point, dtype=float) - (camera.lookat[t] - camera.distance * forward)
    tan = np.tan(np.radians(camera.fovy) / 2)
    x, y = rel @ right / (rel @ forward) / (tan * W / H), rel @ up / (rel @ forward) / tan
    return int((1 - y) / 2 * H), int((x + 1) / 2 * W)


def near(img: np.ndarray, pixel: tuple[int, int], rgba, tolerance: int = 40) -> bool:
    return bool(np.abs(img[pixel].astype(int) - np.array(rgba[:3]) * 255).max() < tolerance)


def test_matplotlib_draws_markers_where_they_are(skeleton):
    q = squat_frames(skeleton, 2)
    sphere, disc = (0.0, -1.2, 1.2), (-1.0, -1.0, 0.01)
    arrow = Marker("arrow", (0.5, 0.3, 0.01), 0.05, MAGENTA, tip=(1.5, 0.3, 0.01))
    markers = [[Marker("sphere", sphere, 0.2, RED), Marker("disc", disc, 0.3, GREEN), arrow], []]
    _, plain = render_frames(HUMANOID, q, backend="matplotlib", width=W, height=H)
    _, marked = render_frames(HUMANOID, q, backend="matplotlib", width=W, height=H, markers=markers)
    camera = tracking_camera(skeleton, q[:, :3].numpy())  # markers this near leave the shot as it is
    for point, rgba in ((sphere, RED), (disc, GREEN), ((1.0, 0.3, 0.01), MAGENTA)):
        pixel = ortho_pixel(camera, point)
        assert near(marked[0], pixel, rgba) and not near(plain[0], pixel, rgba)
    np.testing.assert_array_equal(marked[1], plain[1])  # a frame without markers is drawn as before


def test_matplotlib_spheres_go_behind_or_before_the_character_by_depth(skeleton):
    q = squat_frames(skeleton, 1)
    camera = tracking_camera(skeleton, q[:, :3].numpy())
    forward = camera.basis()[0]
    chest = np.array([0.0, 0.0, 1.1])
    pixel = ortho_pixel(camera, chest)
    for depth, character_shows in ((0.6, True), (-0.6, False)):  # + farther from the camera than the root
        marker = Marker("sphere", tuple(chest + depth * forward), 0.1, RED)
        _, (img,) = render_frames(HUMANOID, q, backend="matplotlib", width=W, height=H, markers=[[marker]])
        assert near(img, pixel, CHARACTER_RGBA) == character_shows and near(img, pixel, RED) != character_shows


def test_an_arrow_of_zero_length_draws_nothing_and_marker_lists_match_frames(skeleton):
    q = squat_frames(skeleton, 1)
    still = Marker("arrow", (0.5, 0.0, 0.01), 0.05, MAGENTA, tip=(0.5, 0.0, 0.01))
    _, (plain,) = render_frames(HUMANOID, q, backend="matplotlib", width=W, height=H)
    _, (marked,) = render_frames(HUMANOID, q, backend="matplotlib", width=W, height=H, markers=[[still]])
    np.testing.assert_array_equal(marked, plain)
    with pytest.raises(ValueError, match="2 marker lists for 1 frames"):
        render_frames(HUMANOID, q, backend="matplotlib", markers=[[], []])


def test_camera_backs_off_until_far_markers_are_in_the_shot(skeleton):
    root = np.array([[0.0, 0.0, 0.9], [0.5, 0.0, 0.9], [1.0, 0.0, 0.9]])
    plain = tracking_camera(skeleton, root)
    near_markers = [[Marker("sphere", (r[0] + 0.5, 0.3, 1.0), 0.2, RED)] for r in root]
    unchanged = tracking_camera(skeleton, root, markers=near_markers)
    assert unchanged.distance == plain.distance and np.array_equal(unchanged.lookat, plain.lookat)
    target = (11.0, 2.0, 0.01)  # a throw's target, 10 m ahead
    far = [[Marker("disc", target, 0.5, RED), Marker("sphere", (r[0], 0.2, 1.5), 0.05, RED)] for r in root]
    camera = tracking_camera(skeleton, root, markers=far, aspect=W / H)
    assert camera.distance > 2 * plain.distance
    shift = camera.lookat - plain.lookat
    np.testing.assert_allclose(shift, np.repeat(shift[:1], 3, 0))  # one shift: the shot still follows the root
    assert shift[0, 2] == 0.0 and shift[0, 0] > 4.0  # toward the target
    for t in range(3):
        for point in (target, root[t], (root[t][0], 0.2, 1.5)):
            for row, col in (ortho_pixel(camera, point, t), perspective_pixel(camera, point, t)):
                assert 0 <= row < H and 0 <= col < W
    assert camera.distance < 10 * character_height(skeleton)


# ------------------------------------------------------------------ mujoco backend and auto


def test_mujoco_mp4_decodes_and_follows_pose_and_ghost(skeleton, tmp_path, mujoco_backend):
    q = squat_frames(skeleton, 4)
    result = render_video(HUMANOID, q, tmp_path / "mj.mp4", backend=mujoco_backend, width=W, height=H)
    assert result.backend == "mujoco" and result.frames == 4
    frames, size = decode(result.path)
    assert size == (W, H) and len(frames) == 4
    assert np.abs(frames[0].astype(int) - frames[-1].astype(int)).max() > 100
    _, plain = render_frames(HUMANOID, q[:1], backend=mujoco_backend, width=W, height=H)
    _, ghosted = render_frames(HUMANOID, q[:1], ghost_joint_q=q[:1], backend=mujoco_backend, width=W, height=H)
    assert character_pixels(plain[0]).sum() > 50  # the geoms got the character colour
    changed = np.abs(plain[0].astype(int) - ghosted[0].astype(int)).max(-1) > 30
    assert changed.sum() > 100
    assert ghost_pixels(ghosted[0]).sum() > ghost_pixels(plain[0]).sum() + 50


def test_mujoco_draws_markers_where_they_are(skeleton, mujoco_backend):
    q = squat_frames(skeleton, 1)
    sphere = (0.0, -1.2, 1.2)
    markers = [[Marker("sphere", sphere, 0.2, RED), Marker("arrow", (0.5, 0.3, 0.01), 0.05, MAGENTA,
                                                          tip=(1.5, 0.3, 0.01))]]
    _, (plain,) = render_frames(HUMANOID, q, backend=mujoco_backend, width=W, height=H)
    _, (marked,) = render_frames(HUMANOID, q, backend=mujoco_backend, width=W, height=H, markers=markers)
    camera = tracking_camera(skeleton, q[:, :3].numpy())
    row, col = perspective_pixel(camera, sphere)
    r, g, b = (marked[row - 1 : row + 2, col - 1 : col + 2, i].astype(int) for i in range(3))
    assert ((r > 120) & (r - g > 60) & (r - b > 60)).all()  # lit red, whatever the shading
    magenta = [((im[..., 0] > 120) & (im[..., 2] > 120) & (im[..., 1] < 90)).sum() for im in (marked, plain)]
    assert magenta[0] > 20 and magenta[1] == 0


def test_scene_colours():
    scene = MujocoScene(HUMANOID, ghost=True)
    char_geoms = [g for g in range(scene.model.ngeom) if scene.model.geom(g).name.startswith("character/")]
    np.testing.assert_allclose(scene.model.geom_rgba[char_geoms], np.tile(CHARACTER_RGBA, (len(char_geoms), 1)),
                               atol=1e-6)
    ghost_geoms = [g for g in range(scene.model.ngeom) if scene.model.geom(g).name.startswith("ghost/")]
    assert len(ghost_geoms) == len(char_geoms)
    assert (scene.model.geom_rgba[ghost_geoms, 3] < 0.5).all()  # translucent


def test_auto_reports_the_backend_it_used(skeleton, tmp_path, capsys):
    result = render_video(HUMANOID, squat_frames(skeleton, 2), tmp_path / "auto.mp4", width=W, height=H)
    assert result.backend in BACKENDS
    assert f"render backend: {result.backend}" in capsys.readouterr().out
    try:
        MujocoPainter(HUMANOID, W, H, ghost=False).close()
        expected = "mujoco"
    except RenderBackendUnavailable:
        expected = "matplotlib"
    assert result.backend == expected


# ------------------------------------------------------------------ scripts/render_clip.py


def test_render_clip_replays_the_walk_with_cycles_carried_forward(tmp_path, capsys, monkeypatch):
    import sys

    from mimic.commands import render_clip as script

    character, joint_q = script.clip_joint_q("humanoid", None, "walk", seconds=3.0, fps=30)
    assert joint_q.shape == (90, character.num_coords)
    # The walk clip lasts ~1.3 s: past it the root keeps going instead of jumping back to the start.
    x = joint_q[:, 0]
    first_cycle_speed = (x[38] - x[0]) / (38 / 30)
    assert float((x[-1] - x[0]) / (89 / 30)) == pytest.approx(float(first_cycle_speed), rel=0.1)
    assert (x[1:] - x[:-1]).min() > -0.02  # no snap back at a cycle boundary

    out = tmp_path / "walk.mp4"
    monkeypatch.setattr(sys, "argv", ["render_clip.py", "--seconds", "0.2", "--out", str(out),
                                      "--backend", "matplotlib", "--width", "96", "--height", "64"])
    script.main()
    printed = capsys.readouterr().out
    assert "render backend: matplotlib" in printed and str(out) in printed
    frames, size = decode(out)
    assert len(frames) == 6 and size == (96, 64)
