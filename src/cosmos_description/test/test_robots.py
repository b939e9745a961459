"""The three robots (PUMA 560, Franka Panda, UR5): each loads, its home pose, its plant."""

import dataclasses
from pathlib import Path
import xml.etree.ElementTree as ElementTree

import cosmos_description
from cosmos_description import generate
from cosmos_description import load_robot, plant_urdf
import numpy as np
import pinocchio as pin
import pybullet as pb
import pytest

#: robot -> (arm joints, root link)
ROBOTS = {'puma560': (6, 'base_link'), 'panda': (7, 'panda_link0'), 'ur5': (6, 'base_link')}
GENERATED = ('panda', 'ur5')
TABLE_TOP = 0.25                                 # m, puma_sim's table (config.py)


def home_point(name):
    """Return the home contact point of robot ``name``, m in R0 (generate.Source)."""
    source = generate.SOURCES.get(name)
    return np.asarray(generate.PUMA_HOME_POSITION if source is None else source.home_position)


def _urdf_limits(path, joints):
    """Return the (lower, upper) position limits of ``joints`` as the URDF file states them."""
    found = {j.get('name'): j.find('limit')
             for j in ElementTree.parse(path).getroot().iter('joint')}
    return (np.array([float(found[j].get('lower')) for j in joints]),
            np.array([float(found[j].get('upper')) for j in joints]))


def _contact(robot):
    from cosmos_control import load_model
    model = load_model(robot.urdf_path, robot.load_cell_joints)
    data = model.createData()
    frame = model.getFrameId(robot.contact_frame)
    pin.framesForwardKinematics(model, data, robot.home_q)
    jacobian = pin.computeFrameJacobian(model, data, robot.home_q, frame,
                                        pin.LOCAL_WORLD_ALIGNED)
    return model, data.oMf[frame], jacobian


@pytest.fixture
def bullet():
    client = pb.connect(pb.DIRECT)
    yield client
    pb.disconnect(client)


def _load_plant(robot, client, q=None):
    body = pb.loadURDF(plant_urdf(robot), useFixedBase=True,
                       flags=pb.URDF_USE_INERTIA_FROM_FILE, physicsClientId=client)
    infos = [pb.getJointInfo(body, j, physicsClientId=client)
             for j in range(pb.getNumJoints(body, physicsClientId=client))]
    movable = [i[0] for i in infos if i[2] != pb.JOINT_FIXED]
    if q is not None:
        for j, value in zip(movable, q):
            pb.resetJointState(body, j, value, physicsClientId=client)
    return body, infos, movable


def test_unknown_robot_lists_the_robots():
    with pytest.raises(ValueError, match=r"robot 'nope'.*\['panda', 'puma560', 'ur5'\]"):
        load_robot('nope')


@pytest.mark.parametrize('name', ROBOTS)
def test_each_robot_loads_with_the_same_tool_and_configuration(name):
    n, root = ROBOTS[name]
    robot = load_robot(name)
    puma = load_robot('puma560')
    assert robot.name == name and len(robot.arm_joints) == n and robot.root_frame == root
    assert robot.load_cell_joints == puma.load_cell_joints
    assert robot.contact_frame == puma.contact_frame == 'finger_contact'
    assert robot.sensor_frames == puma.sensor_frames
    assert robot.sensor_range == puma.sensor_range
    assert robot.finger_stiffness == puma.finger_stiffness == 5.0e4
    assert robot.home_q.shape == robot.rotor_inertia.shape == (n,)
    assert set(robot.friction) == set(puma.friction)
    if name in GENERATED:    # no friction model, no rotor inertia shipped: none invented
        assert all((v == 0.0).all() and v.shape == (n,) for v in robot.friction.values())
        assert (robot.rotor_inertia == 0.0).all()


@pytest.mark.parametrize('name', ROBOTS)
def test_home_is_inside_the_urdf_limits(name):
    robot = load_robot(name)
    lower, upper = _urdf_limits(robot.urdf_path, robot.arm_joints)
    assert np.all(lower < robot.home_q) and np.all(robot.home_q < upper)
    margin = np.minimum(robot.home_q - lower, upper - robot.home_q)
    print(f'{name}: home_q {robot.home_q.tolist()}, joint-limit margins {margin.round(3)} rad')
    if name in GENERATED:    # well inside: at least 0.3 rad from every limit
        assert margin.min() >= 0.3, margin


@pytest.mark.parametrize('name', ROBOTS)
def test_the_controller_model_has_the_home_pose(name):
    robot = load_robot(name)
    model, contact, jacobian = _contact(robot)
    assert tuple(model.names[1:]) == robot.arm_joints and model.nq == len(robot.arm_joints)
    for frame in (robot.contact_frame, *robot.sensor_frames.values(), robot.root_frame):
        assert model.existFrame(frame), frame
    assert np.all(model.lowerPositionLimit <= robot.home_q)
    assert np.all(robot.home_q <= model.upperPositionLimit)
    # the finger straight down, its contact point at its home point (1 mm, 1 degree)
    error = np.linalg.norm(contact.translation - home_point(name))
    down = np.degrees(np.arccos(np.clip(-contact.rotation[2, 2], -1.0, 1.0)))
    turn = np.degrees(np.linalg.norm(pin.log3(np.asarray(generate.HOME_ROTATION)
                                              @ contact.rotation.T)))
    sigma = np.linalg.svd(jacobian, compute_uv=False)
    print(f'{name}: contact point {contact.translation.round(5).tolist()} m '
          f'({1e3 * error:.3f} mm off), z axis {down:.4f} deg from -z0, {turn:.4f} deg from '
          f"the PUMA's home orientation; smallest singular value of the 6 x {jacobian.shape[1]} "
          f'Jacobian {sigma[-1]:.4f} (largest {sigma[0]:.4f})')
    assert error < 1e-3 and down < 1.0 and turn < 1.0
    if name in GENERATED:
        assert sigma[-1] > 0.1      # away from singularities


@pytest.mark.parametrize('name', GENERATED)
def test_the_committed_home_is_the_generators_solution(name):
    robot = load_robot(name)
    source = generate.SOURCES[name]
    home = generate.solve_home(Path(robot.urdf_path), source.ik_start, source.home_position)
    assert np.abs(home.q - robot.home_q).max() <= 0.5e-4 + 1e-9   # 4 decimals


@pytest.mark.parametrize('name', ROBOTS)
def test_pybullet_loads_the_plant_with_its_meshes(name, bullet):
    robot = load_robot(name)
    path = plant_urdf(robot)
    assert plant_urdf(robot) == path    # once per process, the same file
    if name == 'puma560':
        assert path == robot.urdf_path  # no package:// URI: the file itself
    else:
        assert path != robot.urdf_path
        files = [e.get('filename') for e in ElementTree.parse(path).getroot().iter()
                 if e.get('filename') is not None]
        assert files and all(Path(f).is_absolute() and Path(f).is_file() for f in files)
    body, infos, movable = _load_plant(robot, bullet)
    root = ElementTree.parse(robot.urdf_path).getroot()
    assert len(infos) == len(root.findall('joint'))
    assert [infos[j][1].decode() for j in movable] == list(
        robot.arm_joints + robot.load_cell_joints)
    # every mesh of the file found: a mesh shape of PyBullet's per mesh of the URDF
    links = {i[12].decode(): i[0] for i in infos}
    links[pb.getBodyInfo(body, physicsClientId=bullet)[0].decode()] = -1
    meshes = 0
    for link in root.findall('link'):
        expected = len(link.findall('collision/geometry/mesh'))
        shapes = pb.getCollisionShapeData(body, links[link.get('name')], physicsClientId=bullet)
        found = [s[4].decode() for s in shapes if s[2] == pb.GEOM_MESH]
        assert len(found) == expected, link.get('name')
        assert all(Path(f).is_file() for f in found), found
        meshes += expected
    visuals = [v[4].decode() for v in pb.getVisualShapeData(body, physicsClientId=bullet)
               if v[2] == pb.GEOM_MESH]
    assert len(visuals) == len(root.findall('link/visual/geometry/mesh'))
    assert all(Path(f).is_file() for f in visuals), visuals
    assert meshes == (0 if name == 'puma560' else len(robot.arm_joints) + 1)


@pytest.mark.parametrize('name', GENERATED)
def test_the_plant_is_the_urdfs_rigid_body_model(name, bullet):
    """The plant's M(q), g(q) and joint damping (PyBullet) are Pinocchio's (the controller's)."""
    robot = load_robot(name)
    q = np.concatenate([robot.home_q, np.zeros(3)])
    body, infos, _ = _load_plant(robot, bullet, q)
    for info in infos:
        if info[2] != pb.JOINT_FIXED:
            assert info[6] == 0.0 and info[7] == 0.0, info[1]   # damping, friction
        if info[12].decode() == robot.contact_frame:
            # no <inertial>: PyBullet's 1 kg default, which puma_sim sets to 0 as well
            pb.changeDynamics(body, info[0], mass=0.0, localInertiaDiagonal=[0.0] * 3,
                              physicsClientId=bullet)
    full = pin.buildModelFromUrdf(robot.urdf_path)
    data = full.createData()
    mass = pin.crba(full, data, q)
    mass = np.triu(mass) + np.triu(mass, 1).T
    pb.setGravity(0.0, 0.0, -9.81, physicsClientId=bullet)
    plant_mass = np.array(pb.calculateMassMatrix(body, q.tolist(), physicsClientId=bullet))
    plant_gravity = pb.calculateInverseDynamics(body, q.tolist(), [0.0] * len(q),
                                                [0.0] * len(q), physicsClientId=bullet)
    np.testing.assert_allclose(plant_mass, mass, atol=1e-8)
    np.testing.assert_allclose(plant_gravity, pin.computeGeneralizedGravity(full, data, q),
                               atol=1e-8)


@pytest.mark.parametrize('name', ROBOTS)
def test_at_home_only_the_finger_is_near_the_table(name, bullet):
    robot = load_robot(name)
    body, infos, _ = _load_plant(robot, bullet, np.concatenate([robot.home_q, np.zeros(3)]))
    shape = pb.createCollisionShape(pb.GEOM_BOX, halfExtents=[0.2, 0.2, TABLE_TOP / 2],
                                    physicsClientId=bullet)
    table = pb.createMultiBody(0.0, shape, basePosition=[0.55, -0.15, TABLE_TOP / 2],
                               physicsClientId=bullet)
    names = {i[0]: i[12].decode() for i in infos}
    names[-1] = 'root'
    gaps = {}
    for point in pb.getClosestPoints(body, table, 1.0, physicsClientId=bullet):
        gaps[names[point[3]]] = min(gaps.get(names[point[3]], np.inf), point[8])
    assert gaps.pop('finger_tip') == pytest.approx(0.05, abs=1e-3)
    assert min(gaps.values(), default=np.inf) > 0.1, gaps


def test_plant_urdf_names_a_mesh_it_cannot_find(tmp_path):
    robot = load_robot('ur5')
    text = Path(robot.urdf_path).read_text().replace(
        'ur5/collision/base.stl', 'ur5/collision/nope.stl')
    (tmp_path / 'ur5.urdf').write_text(text)
    broken = dataclasses.replace(robot, urdf_path=str(tmp_path / 'ur5.urdf'))
    uri = 'package://example-robot-data/robots/ur_description/meshes/ur5/collision/nope.stl'
    with pytest.raises(ValueError, match=f'mesh {uri!r} not found'):
        plant_urdf(broken)
    with pytest.raises(ValueError, match="mesh 'package://nope/a.stl' not found"):
        cosmos_description.resolve_package_uri('package://nope/a.stl')


def _source_or_skip():
    share = generate.source_dir()
    if share is None:
        pytest.skip('example-robot-data is not installed (pip install example-robot-data): '
                    'cannot regenerate urdf/panda.urdf and urdf/ur5.urdf to compare')
    return share


@pytest.mark.parametrize('name', GENERATED)
def test_the_generated_files_are_up_to_date(name):
    share = _source_or_skip()
    text = generate.generate_urdf(name, share)
    assert text == generate.generate_urdf(name, share)    # deterministic
    path = Path(load_robot(name).urdf_path)
    assert path.read_text() == text, (
        f'{path} is not what the generator writes now: run python -m '
        'cosmos_description.generate')


def _canonical(element):
    """Return an element as nested tuples (tag, attributes, children), whitespace ignored."""
    return (element.tag, dict(element.attrib), [_canonical(c) for c in element
                                                if isinstance(c.tag, str)])


@pytest.mark.parametrize('name', GENERATED)
def test_the_tool_is_the_pumas(name):
    puma = ElementTree.parse(load_robot('puma560').urdf_path).getroot()
    robot = ElementTree.parse(load_robot(name).urdf_path).getroot()
    for tag, names in (('link', generate.TOOL_LINKS), ('joint', generate.TOOL_JOINTS)):
        for element in names:
            ours = _canonical(robot.find(f"{tag}[@name='{element}']"))
            theirs = _canonical(puma.find(f"{tag}[@name='{element}']"))
            if element == 'wrist_ft_sensor_joint':   # mounted at the flange instead of link6
                flange = generate.SOURCES[name].flange
                assert ours[2][0] == ('parent', {'link': flange}, [])
                assert ours[2][2] == ('origin', {'xyz': '0 0 0', 'rpy': '0 0 0'}, [])
                ours, theirs = ours[2][1], theirs[2][1]
            assert ours == theirs, element
    # and nothing of the packaged hand or dynamics model is left
    names = [e.get('name') for e in robot if e.tag in ('link', 'joint')]
    assert not [n for n in names if n.startswith(('panda_hand', 'panda_finger', 'world'))
                or n.endswith(('leftfinger', 'rightfinger'))]
    for dynamics in robot.iter('dynamics'):
        assert dynamics.attrib == {'damping': '0.0', 'friction': '0.0'}
