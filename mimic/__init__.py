"""mimic: DeepMimic (Peng et al. 2018) on Newton and TorchRL.

Packages: ``mimic.motion`` (clips, skeletons, the motion library), ``mimic.envs`` (Newton simulation wrapped as
a TorchRL ``EnvBase``), ``mimic.algos`` (PPO learner, checkpoints, evaluation), ``mimic.viewer`` (a trained policy
played in the browser), ``mimic.bench`` (benchmark machinery) and ``mimic.commands`` (the command-line programs that
scripts/ runs); ``mimic.authoring`` holds the offline tools that write clips and character MJCFs (nothing at run time
imports it).
"""

from pathlib import Path

PACKAGE_ROOT = Path(__file__).resolve().parent
# assets/ and conf/ sit beside the package in the source tree (editable install).
PROJECT_ROOT = PACKAGE_ROOT.parent
ASSETS_DIR = PROJECT_ROOT / "assets"
CONF_DIR = PROJECT_ROOT / "conf"

__all__ = ["PACKAGE_ROOT", "PROJECT_ROOT", "ASSETS_DIR", "CONF_DIR"]
