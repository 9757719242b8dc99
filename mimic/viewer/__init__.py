"""A web viewer of a trained policy (``scripts/view.py``): ``playback`` steps one character of the evaluation env
with the policy and keeps the episode's live NR, ``stepping`` paces it in a background thread, ``geometry`` turns
the character's MJCF into meshes and body poses, and ``page`` serves them with the controls through viser
(``.[viewer]``). Only ``page`` imports viser."""
