"""The robot description: one source for the PUMA's facts, checked against its URDF."""

import shutil

import cosmos_description
from cosmos_description import load_robot
import numpy as np
import pinocchio as pin
import pytest


def test_the_puma_from_its_urdf_and_configuration():
    robot = load_robot()
    assert robot.name == 'puma560'
    assert robot.arm_joints == tuple(f'joint{i}' for i in range(1, 7))
    assert robot.load_cell_joints == ('finger_load_cell_x', 'finger_load_cell_y',
                                      'finger_load_cell_z')
    assert robot.home_q.shape == (6,) and not robot.home_q.flags.writeable
    # the names the graph's JointStates carry are the controller model's joints
    full = pin.buildModelFromUrdf(robot.urdf_path)
    locked = [full.getJointId(j) for j in robot.load_cell_joints]
    model = pin.buildReducedModel(full, locked, pin.neutral(full))
    assert tuple(model.names[1:]) == robot.arm_joints
    for frame in (robot.contact_frame, *robot.sensor_frames.values()):
        assert model.existFrame(frame), frame
    # the home pose is inside the URDF's joint limits, and the limits are the URDF's
    assert np.all(model.lowerPositionLimit <= robot.home_q)
    assert np.all(robot.home_q <= model.upperPositionLimit)
    assert model.effortLimit.tolist() == [97.6, 186.4, 89.4, 24.2, 20.1, 21.3]
    assert set(robot.friction) == {'breakaway', 'coulomb_positive', 'coulomb_negative',
                                   'viscous'}
    assert robot.finger_stiffness > 0.0
    # every sensor has a range; the finger's is within what its load cells can read
    assert set(robot.sensor_range) == set(robot.sensor_frames)
    travel = full.upperPositionLimit[full.joints[full.getJointId(robot.load_cell_joints[0])].idx_q]
    assert robot.sensor_range['finger'][0] <= robot.finger_stiffness * travel
    # the motors' reflected inertias: on the real arm they outweigh the wrist links' own
    assert robot.rotor_inertia.shape == (6,) and not robot.rotor_inertia.flags.writeable
    link_inertia = [full.inertias[full.getJointId(j)].inertia[2, 2] for j in robot.arm_joints]
    assert (robot.rotor_inertia[3:] > 50.0 * np.asarray(link_inertia[3:])).all()


def test_bad_robot_files_are_refused_naming_the_field(tmp_path, monkeypatch):
    for f in ('puma560.urdf', 'puma560.yaml'):
        shutil.copy(cosmos_description.urdf_dir() / f, tmp_path / f)
    monkeypatch.setattr(cosmos_description, 'urdf_dir', lambda: tmp_path)
    with pytest.raises(ValueError, match="robot 'ur5'.*puma560"):
        load_robot('ur5')
    text = (tmp_path / 'puma560.yaml').read_text()
    cases = {
        'home_q': text.replace('home_q: [0.0,', 'home_q: ['),
        'load_cell_joints': text.replace('finger_load_cell_z]', 'finger_load_cell_w]'),
        'friction.viscous': text.replace('viscous: [5.80,', 'viscous: [.nan,'),
        'urdf': text.replace('urdf: puma560.urdf', 'urdf: puma.urdf'),
        'sensor_range.wrist': text.replace('wrist: {force: 200.0, moment: 20.0}',
                                           'wrist: {force: -1.0, moment: 20.0}'),
        'sensor_range': text.replace('  finger: {force: 200.0, moment: 0.0}\n', ''),
        'rotor_inertia': text.replace('rotor_inertia: [0.784,', 'rotor_inertia: [-0.784,'),
    }
    for field, broken in cases.items():
        (tmp_path / 'puma560.yaml').write_text(broken)
        with pytest.raises(ValueError) as err:
            load_robot()
        assert f'puma560.yaml: {field}' in str(err.value), str(err.value)
    (tmp_path / 'puma560.yaml').write_text(text.replace('contact_frame:', 'contact:'))
    with pytest.raises(ValueError, match='contact_frame: missing'):
        load_robot()
