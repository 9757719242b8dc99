"""N simulated characters on Newton: the only package of mimic that imports newton or warp, and the only place
that steps physics.

Both backends run the same MuJoCo physics, built through Newton's ``SolverMuJoCo`` from one MJCF, behind one
small interface (:class:`~mimic.envs.sim.backend.SimBackend`: build N characters, set PD targets and external
wrenches, step, read the state, write the state of a subset, ground contacts):

* ``mujoco_cpu.py`` (layout ``"one_world"``, CPU): MuJoCo C shards, each one world of many characters, stepped
  with ``mujoco.mj_step`` from threads.
* ``mujoco_warp.py`` (layout ``"worlds"``, GPU; also runs on CPU): replicated MuJoCo-Warp worlds, the substep
  loop captured once in a CUDA graph.

``scene.py`` builds the Newton models both use; ``ball.py`` adds a ball to every env for tasks that throw one
(a free sphere that collides with the ground only; each copy's coordinates are the character's, then the
ball's); ``newton_adapter.py`` holds every call into Newton's private API
(checked by tests/test_newton_contract.py); ``native_log.py`` routes Warp's and MuJoCo's output to the
``mimic.native`` logger; ``simulator.py`` is the :class:`Simulator` the env uses. Elsewhere in mimic, ``mujoco``
is only a model reader (``motion/skeleton.py`` parses the MJCF, the clip tools read it) and a renderer
(``render.py``); none of them steps physics.

Conventions at this boundary (checked in tests/test_sim.py): quaternions xyzw; free-joint ``joint_qd`` and
``body_qd`` are ``[v_com_world, w_world]``; ball ``joint_qd`` is the angular velocity in the parent joint frame;
a ball PD target is the child-frame-in-parent-frame quaternion, a hinge target its angle.
"""

import warp as wp

# Nothing differentiates through the simulation, yet Warp compiles every kernel's backward (adjoint) pass unless
# told otherwise, and each module takes the setting when it is created: when the Python module defining its kernels
# is imported, which Newton and MuJoCo-Warp do lazily, some at the first step. So it is off for the process from
# here on: Warp's first compile on a cold kernel cache takes about a third less (tests/test_ball.py on a 2-core CPU:
# 80-83 s with adjoints, 58.5 s without); the forward code, and so every result, is the same. Code of one's own
# that needs Warp's autodiff sets ``warp.config.enable_backward = True`` after importing mimic (mimic's kernels
# then compile as before).
wp.config.enable_backward = False

from mimic.envs.sim.native_log import NATIVE_LOG, init_warp  # noqa: E402
from mimic.envs.sim.simulator import Simulator  # noqa: E402

__all__ = ["Simulator", "NATIVE_LOG", "init_warp"]
