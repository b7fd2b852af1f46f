"""The frames worth checking by hand: where some joint's confidence is below the threshold."""

import numpy as np

from core.evaluate.confidence import UNSURE_BELOW, unsure_frames


def test_unsure_frames_are_where_a_joint_is_below_the_threshold():
    conf = np.full((5, 15), 0.9)
    conf[1, 3] = UNSURE_BELOW - 0.01
    conf[3, :] = np.nan  # unknown: not unsure
    conf[4, 0] = 0.1
    result = _Result(np.array([10, 11, 12, 13, 14]), conf)
    assert unsure_frames(result).tolist() == [11, 14]
    assert unsure_frames(_Result(np.array([1, 2]), None)).tolist() == []  # a result without confidence


class _Result:
    def __init__(self, frames, confidence):
        self.frames, self.confidence = frames, confidence

    def __len__(self):
        return len(self.frames)
