"""Offline tools that write clips and character assets: keyframed clip authoring (``keyframes``), retargeting
clips between characters (``retarget``), BVH files and their import onto a character (``bvh``, ``bvh_retarget``)
and MJCF generation from primitive shapes (``mjcf_builder``).

They run from ``scripts/`` (``author_creature_clips.py``, ``retarget_clips.py``, ``import_bvh.py``,
``make_*_mjcf.py``); what they write (``assets/motions/``, ``assets/characters/``) is what a run reads. Nothing a
run imports (``mimic.motion``, ``mimic.envs``, ``mimic.algos``) imports this package; tests/test_package_layout.py
checks it.
"""
