"""The phases' strip: one picture per phase, drawn by MuJoCo or by the own renderer."""
import mujoco
import numpy as np
from PIL import Image

from grasp_planner_ros.core.picking import strip as strip_module
from grasp_planner_ros.core.picking.execution import execute
from grasp_planner_ros.core.picking.strip import HEIGHT, WIDTH, PhaseStrip
from grasp_planner_ros.core.picking.trials import grasp_postures


def _picture_a_pick(sah_mug, strip):
    chosen = sah_mug.selector.select(sah_mug.rest, sah_mug.env, 1).grasps[0]
    q, q_open, q_squeeze = grasp_postures(sah_mug.hand, chosen.grasp)
    return execute(sah_mug.scene, sah_mug.rest, chosen.palm_pose, sah_mug.selector.axis, 0.1,
                   q_open, q, q_squeeze, strip)


def test_without_opengl_the_own_renderer_draws_each_phase(sah_mug, monkeypatch, tmp_path):
    def no_context(*args, **kwargs):
        raise mujoco.FatalError('no OpenGL context')
    monkeypatch.setattr(strip_module.mujoco, 'Renderer', no_context)
    strip = PhaseStrip(sah_mug.scene, sah_mug.mesh)
    assert strip.renderer.startswith('own renderer')
    assert _picture_a_pick(sah_mug, strip).success
    phases = ['pre-grasp', 'approach', 'close', 'lift', 'hold']
    assert [name for name, _ in strip.frames] == phases
    images = [image for _, image in strip.frames]
    assert all(image.shape == (HEIGHT, WIDTH, 3) for image in images)
    # the hand moves between the phases: the pictures differ
    assert min(np.abs(a.astype(int) - b).mean() for a, b in zip(images, images[1:])) > 0.5
    strip.save(tmp_path / 'phases.png')
    with Image.open(tmp_path / 'phases.png') as image:
        assert image.size == (5 * WIDTH, HEIGHT)
