"""The truth's poses solved in the background (core.app.document.ik) and the document's use of them."""

from __future__ import annotations

import threading

import numpy as np
import pytest

from core.app.document import Document
from core.app.document.ik import TruthPoses, solve_frame
from core.model.default import default_body


@pytest.fixture(scope="module")
def walk():
    from core.model.kinematics import forward_kinematics_batch
    from core.model.motion import synthetic_walk

    body = default_body()
    Q = synthetic_walk(body, 8)
    _, J = forward_kinematics_batch(body, Q)
    return body, Q, J


def _on_demand(body, J):
    """The document's IK as it was: frame by frame in order, warm-started from the previous frame."""
    states, prev = [], None
    for k in range(len(J)):
        prev = solve_frame(body, J[k], prev)
        states.append(prev)
    return np.array(states)


def test_background_poses_equal_on_demand_ik(walk):
    body, _, J = walk
    poses = TruthPoses(body, J, focus=3)
    assert poses.wait(120) and not poses.running
    assert poses.solved() == list(range(len(J)))
    _, P_bg = _points(body, np.array([poses.peek(k) for k in range(len(J))]))
    _, P_od = _points(body, _on_demand(body, J))
    np.testing.assert_allclose(P_bg, J, atol=0.02)  # every frame fits its truth
    np.testing.assert_allclose(P_bg, P_od, atol=0.01)  # and agrees with the on-demand solve


def _points(body, Q):
    from core.model.kinematics import forward_kinematics_batch

    return forward_kinematics_batch(body, Q)


def test_worker_goes_outwards_from_the_focus(walk, monkeypatch):
    import core.app.document.ik as ik_module

    body, _, J = walk
    order, starts = [], []
    real = ik_module.solve_frame

    def recording(b, joints, x0=None):
        order.append(int(np.flatnonzero([np.array_equal(joints, j) for j in J])[0]))
        starts.append(x0 is not None)
        return real(b, joints, x0)

    monkeypatch.setattr(ik_module, "solve_frame", recording)
    poses = TruthPoses(body, J, focus=4)
    assert poses.wait(120)
    assert order[0] == 4 and sorted(order) == list(range(len(J)))
    assert [abs(k - 4) for k in order] == sorted(abs(k - 4) for k in order)  # nearest first
    assert starts[0] is False and all(starts[1:])  # the first cold, every other warm from a neighbour


def test_get_solves_a_frame_not_reached_yet_and_reads_are_thread_safe(walk):
    body, _, J = walk
    poses = TruthPoses(body, J, start=False)  # no worker: on demand only
    assert len(poses) == 0 and poses.peek(2) is None and 2 not in poses
    s = poses.get(2)
    assert 2 in poses and np.array_equal(poses.peek(2), s)
    s[:] = 0  # a copy: the stored state is untouched
    assert not np.array_equal(poses.peek(2), s)
    poses.start()
    errors = []

    def reader():
        try:
            for _ in range(200):
                for k in range(len(J)):
                    poses.peek(k)
                poses.solved()
        except Exception as exc:  # noqa: BLE001 - reported below
            errors.append(exc)

    readers = [threading.Thread(target=reader) for _ in range(3)]
    for t in readers:
        t.start()
    for t in readers:
        t.join()
    assert poses.wait(120) and not errors
    assert poses.solved() == list(range(len(J)))


def test_stop_ends_the_worker(walk):
    body, _, J = walk
    poses = TruthPoses(body, J)
    poses.stop()
    assert poses.stopped and not poses.running
    assert len(poses.solved()) < len(J)  # it stopped after the frame it was solving, not at the end


def test_a_new_one_for_the_same_owner_stops_the_old(walk):
    body, _, J = walk

    class Owner:
        pass

    owner = Owner()
    first = TruthPoses(body, J, owner=owner)
    second = TruthPoses(body, J, owner=owner)
    assert first.stopped and not second.stopped
    assert first.wait(10)  # ends after the frame it was solving
    second.stop()


def test_document_fills_every_frame_in_the_background(project_file, walk_scene):
    _, _, J = walk_scene
    doc = Document()
    assert doc.open_project(project_file)
    poses = doc._ik_cache
    assert isinstance(poses, TruthPoses) and 0 in poses
    assert poses.wait(120) and poses.solved() == list(range(doc.n_frames))
    for k in range(doc.n_frames):  # each frame shown from the background's pose
        doc.set_frame(k)
        assert doc.pose_source == "truth (IK)"
        np.testing.assert_allclose(doc.state, poses.peek(k))
        np.testing.assert_allclose(doc.points, J[k], atol=0.02)
    doc.close_project()


def test_closing_or_replacing_the_project_stops_the_worker(project_file, walk_scene):
    doc = Document()
    assert doc.open_project(project_file)
    first = doc._ik_cache
    assert doc.open_project(project_file)  # replaced
    assert first.stopped and not first.running
    second = doc._ik_cache
    assert isinstance(second, TruthPoses) and second is not first
    doc.close_project()
    assert second.stopped and not second.running
    assert not any(t.name == "wombat-truth-ik" and t.is_alive() for t in threading.enumerate())


def test_switch_interval_lowered_while_a_worker_runs(walk):
    import sys

    from core.app.document.ik import SWITCH_INTERVAL

    body, _, J = walk
    before = sys.getswitchinterval()
    poses = TruthPoses(body, J)
    seen = sys.getswitchinterval()
    assert poses.wait(120)
    assert seen == pytest.approx(min(before, SWITCH_INTERVAL))  # the GUI thread gets the GIL back soon
    assert sys.getswitchinterval() == before  # and the interval is put back
