"""Reference motion: clips, skeletons and the batched motion library.

Conventions used everywhere inside mimic (and converted only at the boundaries):

* Units SI; **z-up** world. DeepMimic clips are y-up and are converted once, on load, in ``clip.py``
  by the rotation that takes +y to +z: (x, y, z) -> (x, -z, y).
* Quaternions are **xyzw** (scalar last), the convention of roma and of Newton, so no conversion is needed at
  the simulator boundary. DeepMimic files store wxyz; ``clip.py`` converts them.
* Tensors are batched first: ``[N, ...]``; bodies on dim 1 as ``[N, B, ...]``.
* Body positions are body-frame origins (the joint location); linear body velocities are those of the body's
  centre of mass (as Newton's ``body_qd``); angular velocities are world-frame.
"""
