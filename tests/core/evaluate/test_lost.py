"""Lost joints in seconds: more than 15 cm off for more than 1/3 s, the same at any frame rate."""

import numpy as np
import pytest

from core.evaluate.joints import error_table, lost_mask
from core.evaluate.lost import LOST_SECONDS, lost_min_frames, lost_summary


def test_min_frames_is_the_longest_run_not_lost():
    assert LOST_SECONDS == pytest.approx(1 / 3)
    assert lost_min_frames(30) == 10  # the frame rule used before: more than 10 frames
    assert lost_min_frames(120) == 40
    assert lost_min_frames(25) == 8  # 8 frames are 0.32 s, 9 frames 0.36 s
    assert lost_min_frames(60, seconds=0.5) == 30
    for bad in (0, -30, float("nan")):
        with pytest.raises(ValueError, match="fps"):
            lost_min_frames(bad)


def _motion(fps: float) -> np.ndarray:
    """Errors ``(T, 3)`` of one motion of 4 s sampled at ``fps``: episodes above 15 cm at set times."""
    t = np.arange(int(round(4 * fps))) / fps
    err = np.full((len(t), 3), 0.05)
    a = err[:, 0]
    a[(t >= 0.5) & (t < 0.9 - 1e-9)] = 0.3  # 0.4 s: lost
    a[(t >= 1.5) & (t < 1.8 - 1e-9)] = 0.3  # 0.3 s: not lost
    a[(t >= 2.0) & (t < 3.0 - 1e-9)] = 0.2  # 1 s: lost, the longest
    b = err[:, 1]
    b[(t >= 1.0) & (t < 1.0 + 1 / 3 - 1e-9)] = 0.4  # exactly 1/3 s: not lost
    err[(t >= 3.5) & (t < 3.9 - 1e-9), 2] = 0.25  # 0.4 s: lost
    return err


def test_lost_seconds_the_same_at_30_and_120_fps():
    names = ["a", "b", "c"]
    low, high = lost_summary(_motion(30), 30, names), lost_summary(_motion(120), 120, names)
    assert low["min_frames"] == 10 and high["min_frames"] == 40
    for n in names:
        lo, hi = low["per_joint"][n], high["per_joint"][n]
        for k in ("seconds", "longest_seconds", "episodes"):
            assert lo[k] == pytest.approx(hi[k], abs=1e-9), (n, k)
        assert hi["frames"] == 4 * lo["frames"] and hi["longest_frames"] == 4 * lo["longest_frames"]
    a = low["per_joint"]["a"]
    assert a == {"frames": 42, "seconds": 1.4, "longest_frames": 30, "longest_seconds": 1.0, "episodes": 2}
    assert low["per_joint"]["b"] == {
        "frames": 0,
        "seconds": 0.0,
        "longest_frames": 0,
        "longest_seconds": 0.0,
        "episodes": 0,
    }
    assert low["per_joint"]["c"]["seconds"] == pytest.approx(0.4) and low["per_joint"]["c"]["episodes"] == 1
    assert low["seconds_lost"] == pytest.approx(high["seconds_lost"]) == pytest.approx(1.8)
    assert low["frames_lost"] == 54 and len(low["frames"]) == 54
    assert low["threshold_cm"] == 15.0


def test_a_frame_rule_would_differ_between_frame_rates():
    """Ten frames are a third of a second at 30 fps but a twelfth at 120 fps: the old rule is not rate-free."""
    high = _motion(120)
    old = lost_mask(high)  # more than 10 frames
    assert old[:, 1].any()  # the 1/3 s episode counts as lost by frames
    assert not lost_mask(high, fps=120)[:, 1].any()
    np.testing.assert_array_equal(lost_mask(_motion(30), fps=30), lost_mask(_motion(30)))


def test_unknown_truth_ends_a_loss_and_frame_numbers_are_kept():
    err = np.full((30, 1), 0.3)
    err[12] = np.nan  # 12 frames, unknown, 17 frames: two losses at 30 fps
    s = lost_summary(err, 30, ["j"], frames=np.arange(100, 130))
    j = s["per_joint"]["j"]
    assert j["episodes"] == 2 and j["frames"] == 29 and j["longest_frames"] == 17
    assert s["frames"] == [f for f in range(100, 130) if f != 112]
    with pytest.raises(ValueError, match="one column per joint"):
        lost_summary(err, 30, ["j", "k"])


def test_error_table_with_a_frame_rate():
    err = np.full((50, 1), 0.05)
    err[0:20, 0] = 0.3  # 20 frames: lost by frames, not at 120 fps (1/6 s)
    est = np.zeros((50, 1, 3))
    est[..., 0] = err
    truth = np.zeros_like(est)
    assert error_table(est, truth, ["j"])["lost_joints"] == {"j": 20}
    assert error_table(est, truth, ["j"], fps=120)["lost_joints"] == {}
    assert error_table(est, truth, ["j"], fps=30)["lost_joints"] == {"j": 20}
