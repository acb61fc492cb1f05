"""A URDF read once per command: the model (Pinocchio from the document's text), the checks, the
package folders and the collision bodies all take the robot's one :class:`UrdfDocument`."""

import os

import numpy as np
import pinocchio as pin
from helpers import example_robot_data

from kinetime.cell.geometry import robot_bodies
from kinetime.robot.model import Robot
from kinetime.robot.urdf import read_urdf

TIAGO = "tiago_description/robots/tiago.urdf"


def test_the_model_from_the_text_is_the_files():
    """TIAGo (50 configuration entries, continuous wheels): the model built from the document's
    text has the file's joints, frames and limits, exactly."""
    path = example_robot_data(TIAGO)
    robot = Robot(path, package_dirs=(path.parents[2],))
    ref = pin.buildModelFromUrdf(str(path))
    got = robot.model
    assert (got.nq, got.nv, got.njoints, got.nframes) == (ref.nq, ref.nv, ref.njoints, ref.nframes)
    assert list(got.names) == list(ref.names) and got.nq == 50
    assert [f.name for f in got.frames] == [f.name for f in ref.frames]
    for limit in ("lowerPositionLimit", "upperPositionLimit", "velocityLimit"):
        assert np.array_equal(getattr(got, limit), getattr(ref, limit))
    assert robot.document.text == path.read_text()


def test_readings_of_one_file_version_share_the_bodies_and_a_new_version_does_not(tmp_path):
    """Two readings of one file are equal documents (the bodies made once serve both); after the
    file changes, a reading is another version, with its own bodies."""
    urdf = tmp_path / "r.urdf"
    box = '<link name="a"><collision><geometry><box size="{} 1 1"/></geometry></collision></link>'
    urdf.write_text(f'<robot name="r">{box.format(1)}</robot>')
    first, again = read_urdf(urdf), read_urdf(urdf)
    assert first == again and first.root is not again.root
    (a,) = robot_bodies(first)
    (b,) = robot_bodies(again)
    assert a is b and a.size.tolist() == [1.0, 1.0, 1.0]
    urdf.write_text(f'<robot name="r">{box.format(2)}</robot>')
    stat = urdf.stat()
    os.utime(urdf, ns=(stat.st_atime_ns, stat.st_mtime_ns + 10**9))  # a later version
    (c,) = robot_bodies(read_urdf(urdf))
    assert read_urdf(urdf) != first and c.size.tolist() == [2.0, 1.0, 1.0]
