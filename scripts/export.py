"""Export a trained policy to ONNX for deployment: the raw observation in (the observation normaliser and its
clipping are inside the graph), the deterministic action out, batch axis dynamic; beside it a JSON file with the
layout of the observation and the action (which slice is what, and what the env adds to the action).

    python scripts/export.py run=outputs/2026-12-13/12-00-00 | policy=humanoid/walk [checkpoint=FILE]
                             [out=policy.onnx] [opset=17] [--debug]

``out`` defaults to ``<run>/policy.onnx`` (a shipped policy: ``<character>_<skill>.onnx`` here); the layout goes
to the same name with ``.json``. The model is checked with onnxruntime against the PyTorch policy before the script
says it is done. A missing or damaged run or
checkpoint is one line on stderr and exit status 1 (``--debug``: the traceback).
"""

from mimic.commands.export import main

if __name__ == "__main__":
    raise SystemExit(main())
