"""Evaluation (paper Sec. 7.3): FGD, Semantic Score, BeatAlign, L1 diversity, kinematics,
and the Table 2 analogue of whole-pipeline synthesis.

* :mod:`semgest.eval.metrics` -- BeatAlign (BEAT), L1 diversity, jerk/acceleration (numpy).
* :mod:`semgest.eval.fgd` -- the FGD motion autoencoder, its training, the Frechet distance.
* :mod:`semgest.eval.semantic` -- the contrastive gesture-text encoder and Semantic Score.
* :mod:`semgest.eval.synth_eval` / :mod:`semgest.eval.report` -- ``semgest eval synth``.
"""

from semgest.eval.metrics import (
    beat_align,
    beat_align_score,
    kinematic_stats,
    l1_diversity,
    motion_beats,
)

__all__ = ["beat_align", "beat_align_score", "kinematic_stats", "l1_diversity", "motion_beats"]
